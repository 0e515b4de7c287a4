"""The whole stratification of Conf_n(R^2) for one n: strata, certified adjacencies, states.

``build_stratification(n, "exact")`` takes as adjacent exactly the pairs of strata whose wall a
configuration realises (every one carries that configuration); a flip between two strata whose
wall breaks a 4- or 5-point relation is refused, and a flip neither refuted nor certified stops
the build. ``"paper"`` takes the adjacencies of Algorithms 1-3 instead (``service.core.strata.paper``),
each still carrying its witness. The exact build also lists what the paper's test misses.

>>> s = build_stratification(4)
>>> s.n_strata, s.n_edges, s.degree_set()
(14, 24, [3, 4])
"""

from __future__ import annotations

import time
from typing import Callable

import numpy as np

from ..errors import InvalidInput, WitnessError
from ..geometry.cells import grow_pool
from ..geometry.chirotope import valid_mask
from ..geometry.signs import decode_many, to_string, triples
from ..graph.distances import distance_table
from ..strata.enumerate import enumerate_strata, flip_candidates, relations_hold
from ..strata.model import Stratification, Transported
from ..strata.paper import paper_cspace, paper_reachable
from ..strata.states import compute_states, orbit_labels, sn_generators
from ..strata.witness import WitnessPool, check_strata, check_walls, find_wall, middle_point, sample_representatives

__all__ = [
    "build_stratification", "certified_edges", "verify_stratification", "PAPER_TABLE1", "PAPER_TABLE2", "N_MAX", "PAPER_N_MAX", "COMPACT_N",
]

N_MAX = 7
#: the paper stops at n = 6 (no n = 7 row in its tables, no Algorithm run beyond)
PAPER_N_MAX = 6
#: from this n on, witnesses are held per orbit by default
COMPACT_N = 7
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


def certified_edges(codes, n: int, A, B, P, rep, perm, walls: dict, refuted: set):
    """(A, B, P, middle, edge_witness, refuted): the flips among the candidates (A[e], B[e] one
    sign apart at P[e]) whose wall is certified, sorted by (A, B), with the middle point of each
    wall and its witness transported from the orbit representative's (a
    :class:`~service.core.strata.model.Transported`); ``refuted`` counts the flips a 4/5-point relation
    forbids. ``walls``/``refuted`` are :func:`_rep_walls`'s, for the representatives ``rep``
    (code of each stratum's, as ``rep[A]`` is indexed) with the group elements ``perm``. A flip
    neither certified nor refuted is a WitnessError."""
    T = triples(n)
    wall_keys = np.asarray(sorted(r * len(T) + q for r, q in walls), dtype=np.int64)
    wall_w = np.stack([walls[divmod(int(k), len(T))] for k in wall_keys]) if len(wall_keys) else np.zeros((0, n, 2), np.int64)
    wall_mid = np.asarray([middle_point(w, T[int(k) % len(T)]) for w, k in zip(wall_w, wall_keys)], dtype=np.int64)
    refuted_keys = np.asarray(sorted(r * len(T) + q for r, q in refuted), dtype=np.int64)
    # stratum A[e] is act(perm[A[e]], rep); its wall at P[e] is the rep's wall at src[P[e]]
    key = rep[A] * len(T) + _source_positions(perm[A], P, n)
    have, which = _lookup(wall_keys, key)
    gone = _lookup(refuted_keys, key)[0]
    unsure = ~have & ~gone
    if unsure.any():
        e = int(np.nonzero(unsure)[0][0])
        raise WitnessError(
            f"n={n}: the wall between {to_string(decode_many(codes[[A[e]]], n)[0])} and "
            f"{to_string(decode_many(codes[[B[e]]], n)[0])} is neither certified nor refuted"
        )
    A, B, P, which = A[have], B[have], P[have], which[have]
    order = np.lexsort((B, A))
    A, B, P, which = A[order], B[order], P[order], which[order]
    edge_perm = perm[A]
    # the wall witness of edge e is wall_w[which[e]][edge_perm[e]]: its middle is the point
    # that edge_perm[e] sends to the representative wall's middle
    middle = np.argsort(edge_perm, axis=1)[np.arange(len(A)), wall_mid[which]].astype(np.int64)
    return A, B, P, middle, Transported(wall_w, which, edge_perm.astype(np.int8)), int(gone.sum())


def build_stratification(
    n: int, mode: str = "exact", progress: Progress | None = None, seed: int = 0, compact: bool | None = None
) -> Stratification:
    """Enumerate, certify and group every stratum of n points (3 <= n <= 7; paper mode n <= 6).

    ``compact`` (default: n >= ``COMPACT_N``) holds the witnesses once per S_n orbit (of
    strata, and of walls) as :class:`~service.core.strata.model.Transported`; otherwise they are
    plain arrays. The store keeps a compact stratification compactly too."""
    if not 3 <= n <= N_MAX:
        raise InvalidInput(f"the store covers 3 <= n <= {N_MAX}; got n={n}")
    if mode not in ("exact", "paper"):
        raise InvalidInput(f"adjacency mode is 'exact' or 'paper'; got {mode!r}")
    if mode == "paper" and n > PAPER_N_MAX:
        raise InvalidInput(f"the paper's algorithms stop at n = {PAPER_N_MAX}; build n = {n} in exact mode")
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
    pool = _pool(codes, n, rep, perm, seed, progress)
    reps = pool.reps
    slot = np.searchsorted(reps, rep)  # orbit number of each stratum
    witnesses = Transported(np.stack([pool.pool[int(r)][0] for r in reps]), slot, perm.astype(np.int8))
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
    A, B, P, middle, edge_witness, gone = certified_edges(codes, n, A, B, P, rep, perm, walls, refuted)
    wall_orbits = len(edge_witness.base)
    if mode == "paper" and gone:
        raise WitnessError(f"n={n}: the paper accepts {gone} walls that break a 4/5-point relation")
    per_orbit = n >= COMPACT_N if compact is None else compact
    if not per_orbit:  # plain arrays, as they always were
        witnesses, edge_witness = np.asarray(witnesses), np.asarray(edge_witness)
    lap("edges")

    states = compute_states(codes, n, (sn_lab, rep, perm))
    lap("states")
    s = Stratification(n, mode, codes, witnesses, A, B, P, middle, edge_witness, states, timings)
    s.extra["refuted_flips"] = gone
    s.extra["orbits"] = int(len(reps))
    s.extra["wall_orbit_witnesses"] = wall_orbits
    if mode == "exact" and n <= PAPER_N_MAX:
        s.extra["paper_missed"] = _paper_missed(s)
        s.extra["paper_adjacencies"] = len(A) - len(s.extra["paper_missed"])
        lap("paper comparison")
    verify_stratification(s)
    lap("verify")
    if per_orbit:  # one search per orbit gives every distance (service.core.graph.distances)
        s.distances = distance_table(s)
        lap("orbit distances")
    return s


def _pool(codes, n, rep, perm, seed, progress) -> WitnessPool:
    """Realisations of every orbit representative: sampled for n <= 6, grown from n - 1's
    realisations (the new point in every cell of their line arrangement) beyond."""
    if n <= PAPER_N_MAX:
        return sample_representatives(codes, n, rep, perm, seed=seed, progress=progress)
    prev = enumerate_strata(n - 1)
    _, prep, pperm = orbit_labels(prev, n - 1, sn_generators(n - 1))
    base = _pool(prev, n - 1, prep, pperm, seed, progress)
    grown = grow_pool(codes, n, rep, perm, np.concatenate([base.pool[int(r)] for r in base.reps]))
    if progress:
        progress("grow strata", len(grown), len(grown))
    return WitnessPool(n, np.asarray(sorted(grown), dtype=np.int64), grown)


def _source_positions(perms: np.ndarray, pos: np.ndarray, n: int) -> np.ndarray:
    """For each row: the position t' with act(perm, s)[pos] = +-s[t'] (vectorised action_table)."""
    tri = np.asarray(triples(n), dtype=np.int64)
    img = np.sort(np.take_along_axis(np.asarray(perms, dtype=np.int64), tri[pos], axis=1), axis=1)
    lookup = np.zeros((n, n, n), dtype=np.int64)
    lookup[tri[:, 0], tri[:, 1], tri[:, 2]] = np.arange(len(tri))
    return lookup[img[:, 0], img[:, 1], img[:, 2]]


def _lookup(keys: np.ndarray, query: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(found, index) of each query in the sorted ``keys``."""
    if keys.size == 0:
        return np.zeros(query.shape, dtype=bool), np.zeros(query.shape, dtype=np.int64)
    j = np.minimum(np.searchsorted(keys, query), keys.size - 1)
    return keys[j] == query, j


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
    if not relations_hold(s.codes, n).all():
        raise WitnessError(f"n={n}: a stratum breaks a 4- or 5-point relation")
    check_walls(s.codes, s.edge_a, s.edge_b, s.edge_triple, s.edge_middle, s.edge_witness, n)
