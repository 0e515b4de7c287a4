"""The whole stratification of Conf_n(R^2) for one n: strata, certified adjacencies, states.

``build_stratification(n, "exact")`` takes as adjacent exactly the pairs of strata whose wall a
configuration realises (every one carries that configuration); a flip between two strata whose
wall breaks a 4- or 5-point relation is refused, and a flip neither refuted nor certified stops
the build. ``"paper"`` takes the adjacencies of Algorithms 1-3 instead (``service.core.paper``),
each still carrying its witness. The exact build also lists what the paper's test misses.

>>> s = build_stratification(4)
>>> s.n_strata, s.n_edges, s.degree_set()
(14, 24, [3, 4])
"""

from __future__ import annotations

import time
from typing import Callable

import numpy as np

from .chirotope import valid_mask
from .enumerate import enumerate_strata, flip_candidates
from .errors import InvalidInput, WitnessError
from .model import Stratification
from .paper import paper_cspace, paper_reachable
from .signs import decode_many, to_string, triples
from .states import compute_states, orbit_labels, sn_generators
from .symmetry import action_table
from .witness import check_strata, check_walls, find_wall, middle_point, sample_representatives

__all__ = ["build_stratification", "verify_stratification", "PAPER_TABLE1", "PAPER_TABLE2", "N_MAX"]

N_MAX = 6
#: Table 1 of the paper: n -> (strata, adjacencies, degree set)
PAPER_TABLE1 = {
    3: (2, 1, [1]),
    4: (14, 24, [3, 4]),
    5: (264, 600, [4, 5]),
    6: (11904, 30240, [2, 3, 4, 5, 6, 7, 9, 10]),
}
#: Table 2 of the paper: n -> (S_n-states, sigma*-states)
PAPER_TABLE2 = {3: (1, 2), 4: (2, 5), 5: (3, 23), 6: (20, 150)}

Progress = Callable[[str, int, int], None]


def build_stratification(n: int, mode: str = "exact", progress: Progress | None = None, seed: int = 0) -> Stratification:
    """Enumerate, certify and group every stratum of n points (3 <= n <= 6)."""
    if not 3 <= n <= N_MAX:
        raise InvalidInput(f"the store covers 3 <= n <= {N_MAX}; got n={n}")
    if mode not in ("exact", "paper"):
        raise InvalidInput(f"adjacency mode is 'exact' or 'paper'; got {mode!r}")
    timings: dict[str, float] = {}
    tick = time.perf_counter()

    def lap(name: str) -> None:
        nonlocal tick
        now = time.perf_counter()
        timings[name] = round(now - tick, 4)
        tick = now

    codes = enumerate_strata(n)
    lap("enumerate")
    sn_lab, rep, perm = orbit_labels(codes, n, sn_generators(n))
    lap("orbits")
    pool = sample_representatives(codes, n, rep, perm, seed=seed, progress=progress)
    witnesses = np.stack([pool.pool[int(r)][0] for r in rep])  # representative's witness ...
    witnesses = np.take_along_axis(witnesses, perm[:, :, None], axis=1)  # ... relabelled
    lap("stratum witnesses")

    A, B, P = flip_candidates(codes, n)  # every pair of strata one sign apart
    if mode == "paper":
        pcodes, pa, pb, pp = paper_cspace(n)
        if not np.array_equal(pcodes, codes):
            raise WitnessError(f"n={n}: the paper's Algorithm 3 finds strata no configuration has")
        keep = _member(np.stack([codes[pa], codes[pb], pp], 1), np.stack([codes[A], codes[B], P], 1))
        A, B, P = pa, pb, pp
        if not keep.all():
            raise WitnessError(f"n={n}: the paper claims adjacencies between strata more than one sign apart")
    lap("adjacency candidates")

    walls, refuted = _rep_walls(codes, n, rep, perm, pool, progress)
    lap("wall witnesses")
    # stratum A[e] is act(perm[A[e]], rep); its wall at P[e] is the rep's wall at src[P[e]]
    src_pos = np.asarray([action_table(tuple(perm[a]))[0][p] for a, p in zip(A.tolist(), P.tolist())], dtype=np.int64)
    R = rep[A]
    have = np.asarray([(int(r), int(q)) in walls for r, q in zip(R.tolist(), src_pos.tolist())], dtype=bool)
    gone = np.asarray([(int(r), int(q)) in refuted for r, q in zip(R.tolist(), src_pos.tolist())], dtype=bool)
    unsure = ~have & ~gone
    if unsure.any():
        e = int(np.nonzero(unsure)[0][0])
        raise WitnessError(
            f"n={n}: the wall between {to_string(decode_many(codes[[A[e]]], n)[0])} and "
            f"{to_string(decode_many(codes[[B[e]]], n)[0])} is neither certified nor refuted"
        )
    if mode == "paper" and gone.any():
        raise WitnessError(f"n={n}: the paper accepts {int(gone.sum())} walls that break a 4/5-point relation")
    A, B, P, R, src_pos = A[have], B[have], P[have], R[have], src_pos[have]
    E = len(A)
    edge_witness = np.empty((E, n, 2), dtype=np.int64)
    for e in range(E):
        edge_witness[e] = walls[(int(R[e]), int(src_pos[e]))][perm[A[e]]]
    T = triples(n)
    middle = np.asarray([middle_point(edge_witness[e], T[int(P[e])]) for e in range(E)], dtype=np.int64)
    order = np.lexsort((B, A))
    A, B, P, middle, edge_witness = A[order], B[order], P[order], middle[order], edge_witness[order]
    lap("edges")

    states = compute_states(codes, n, (sn_lab, rep, perm))
    lap("states")
    s = Stratification(n, mode, codes, witnesses, A, B, P, middle, edge_witness, states, timings)
    s.extra["refuted_flips"] = int(gone.sum())
    if mode == "exact":
        s.extra["paper_missed"] = _paper_missed(s)
        s.extra["paper_adjacencies"] = E - len(s.extra["paper_missed"])
        lap("paper comparison")
    verify_stratification(s)
    lap("verify")
    return s


def _member(rows: np.ndarray, table: np.ndarray) -> np.ndarray:
    t = {tuple(r) for r in table.tolist()}
    return np.asarray([tuple(r) in t for r in rows.tolist()], dtype=bool)


def _rep_walls(codes, n, rep, perm, pool, progress):
    """Witness or refute every one-sign flip of every orbit representative."""
    T = len(triples(n))
    walls: dict[tuple[int, int], np.ndarray] = {}
    refuted: set[tuple[int, int]] = set()
    reps = pool.reps.tolist()
    for done, r in enumerate(reps):
        base = decode_many(codes[[r]], n)[0]
        for pos in range(T):
            flipped = int(codes[r]) ^ (1 << (T - 1 - pos))
            j = int(np.searchsorted(codes, flipped))
            if j >= len(codes) or int(codes[j]) != flipped:
                continue  # the flip is no stratum: nothing to cross
            target = base.copy()
            target[pos] = 0
            if not valid_mask(target[None], n)[0]:
                refuted.add((r, pos))
                continue
            w = find_wall(pool.pool[r], target, pos, n)
            if w is None:
                # realisations of the neighbour may reach the same wall
                w = find_wall(_neighbour_pool(pool, rep, perm, j), target, pos, n)
            if w is not None:
                walls[(r, pos)] = w
        if progress:
            progress("wall witnesses", done + 1, len(reps))
    return walls, refuted


def _neighbour_pool(pool, rep, perm, j):
    """Realisations of stratum j: its orbit representative's, relabelled by perm[j]."""
    return np.take_along_axis(pool.pool[int(rep[j])], perm[j][None, :, None], axis=1)


def _paper_missed(s: Stratification) -> list[dict]:
    """Certified adjacencies that Algorithm 1 refuses, each with its witness (1-based triple)."""
    n = s.n
    reach = paper_reachable(decode_many(s.codes[s.edge_a], n), n)
    accepted = reach[np.arange(s.n_edges), s.edge_triple]
    T = triples(n)
    out = []
    for e in np.nonzero(~accepted)[0].tolist():
        out.append({
            "a": to_string(decode_many(s.codes[[s.edge_a[e]]], n)[0]),
            "b": to_string(decode_many(s.codes[[s.edge_b[e]]], n)[0]),
            "triple": [x + 1 for x in T[int(s.edge_triple[e])]],
            "witness": s.edge_witness[e].tolist(),
        })
    return out


def verify_stratification(s: Stratification) -> None:
    """Re-check every witness of ``s`` with exact integer arithmetic (WitnessError if one fails)."""
    n = s.n
    if s.n_strata == 0:
        raise WitnessError(f"n={n}: no strata")
    if not (np.diff(s.codes) > 0).all():
        raise WitnessError(f"n={n}: stratum codes are not strictly ascending")
    check_strata(s.codes, s.witnesses, n)
    if not valid_mask(decode_many(s.codes, n), n).all():
        raise WitnessError(f"n={n}: a stratum breaks a 4- or 5-point relation")
    check_walls(s.codes, s.edge_a, s.edge_b, s.edge_triple, s.edge_middle, s.edge_witness, n)
