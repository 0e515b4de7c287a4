"""Witnesses: integer configurations that prove a stratum or a wall exists, and their re-check.

A stratum's witness realises exactly its sign vector; a wall's witness (an adjacency between two
strata differing in the sign of triple t) has exactly t collinear and every other sign as in
both strata, so pushing one point of t off the line either way lands in each stratum.

Searching is done once per S_n-orbit: relabelling a witness of an orbit's representative by
the group element that carries it to a stratum (``service.core.strata.states.orbit_labels``) gives
that stratum's witness, and likewise for walls. Representatives are found by sampling random
integer configurations; walls of a representative by sliding one point of the triple along the
line through the other two, trying one position in every interval that the lines through the
remaining pairs cut on it (exhaustive for the other points held fixed), over many realisations.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations
from math import gcd

import numpy as np

from ..errors import WitnessError
from ..geometry.orientation import integer_signs
from ..geometry.signs import decode_many, encode_many, triples
from .model import blocks

__all__ = [
    "WitnessPool",
    "sample_representatives",
    "find_wall",
    "middle_point",
    "check_strata",
    "check_walls",
    "COORD_LIMIT",
]

#: every stored coordinate satisfies |x| < COORD_LIMIT
COORD_LIMIT = 2**31
_SAMPLE_RANGE = 64
_DENOM = 1 << 12
_LAMBDA_CLIP = 64.0


@dataclass
class WitnessPool:
    """Realisations of each orbit representative, in the representative's own labelling."""

    n: int
    reps: np.ndarray  # indices of representatives into codes
    pool: dict[int, np.ndarray]  # rep index -> (K, n, 2) int64


def _reduce(w: np.ndarray) -> np.ndarray:
    """Divide a configuration by the gcd of its coordinates (signs are unchanged)."""
    g = 0
    for v in np.abs(w).reshape(-1).tolist():
        g = gcd(g, int(v))
    return w // g if g > 1 else w


def sample_representatives(
    codes: np.ndarray, n: int, rep: np.ndarray, perm: np.ndarray, seed: int = 0,
    pool_size: int = 48, batch: int = 20000, max_rounds: int = 200, progress=None,
) -> WitnessPool:
    """Sample random integer configurations until every orbit has ``pool_size`` realisations
    (at least one after ``max_rounds``; WitnessError if some orbit is never hit)."""
    rng = np.random.default_rng(seed)
    reps = np.unique(rep)
    got: dict[int, list[np.ndarray]] = {int(r): [] for r in reps}
    inv = np.argsort(perm, axis=1)  # inverse permutations
    for rnd in range(max_rounds):
        P = rng.integers(-_SAMPLE_RANGE, _SAMPLE_RANGE + 1, size=(batch, n, 2), dtype=np.int64)
        s = integer_signs(P)
        ok = (s != 0).all(axis=1)
        P, s = P[ok], s[ok]
        idx = np.searchsorted(codes, encode_many(s))
        r = rep[idx]
        for o in np.unique(r).tolist():
            need = pool_size - len(got[o])
            if need <= 0:
                continue
            hits = np.nonzero(r == o)[0][:need]
            for h in hits.tolist():
                # codes[idx] = act(perm, rep)  =>  P[inv] realises the representative
                got[o].append(P[h][inv[idx[h]]])
        done = sum(min(len(v), pool_size) for v in got.values())
        if progress:
            progress("sample strata", done, pool_size * len(got))
        if all(len(v) >= pool_size for v in got.values()):
            break
    missing = [o for o, v in got.items() if not v]
    if missing:
        raise WitnessError(f"n={n}: no witness found for orbit representatives {missing}")
    return WitnessPool(n, reps, {o: np.stack(v) for o, v in got.items()})


def find_wall(realisations: np.ndarray, target: np.ndarray, pos: int, n: int) -> np.ndarray | None:
    """An integer configuration with exactly ``target`` signs (0 at ``pos``), or None.

    ``realisations`` (K, n, 2) all realise ``target`` with the zero replaced by either sign.
    """
    t = triples(n)[pos]
    Q = realisations.astype(np.int64)
    K = Q.shape[0]
    for m in t:
        u, w = [x for x in t if x != m]
        pairs = [(x, y) for x, y in combinations(range(n), 2) if m not in (x, y)]
        Pu, Pw = Q[:, u].astype(np.float64), Q[:, w].astype(np.float64)
        lam = []
        for x, y in pairs:
            Px, Py = Q[:, x].astype(np.float64), Q[:, y].astype(np.float64)
            d0 = (Py[:, 0] - Px[:, 0]) * (Pu[:, 1] - Px[:, 1]) - (Py[:, 1] - Px[:, 1]) * (Pu[:, 0] - Px[:, 0])
            d1 = (Py[:, 0] - Px[:, 0]) * (Pw[:, 1] - Px[:, 1]) - (Py[:, 1] - Px[:, 1]) * (Pw[:, 0] - Px[:, 0])
            with np.errstate(divide="ignore", invalid="ignore"):
                lam.append(np.where(d0 != d1, d0 / (d0 - d1), np.nan))
        br = np.sort(np.clip(np.stack(lam, axis=1), -_LAMBDA_CLIP, _LAMBDA_CLIP), axis=1)
        br = np.where(np.isnan(br), _LAMBDA_CLIP, br)
        lo = np.concatenate([br[:, :1] - 2.0, br], axis=1)  # open intervals (lo, hi)
        hi = np.concatenate([br, br[:, -1:] + 2.0], axis=1)  # (K, C)
        mids = (lo + hi) / 2.0
        # the simplest dyadic position inside each interval keeps the witness small
        L = np.rint(mids * _DENOM).astype(np.int64)
        for d in (1, 2, 4, 8, 16, 64, 256, 1024):
            Ld = np.rint(mids * d)
            inside = (Ld / d > lo) & (Ld / d < hi)
            L = np.where(inside & (L % (_DENOM // d) != 0), (Ld * (_DENOM // d)).astype(np.int64), L)
        C = L.shape[1]
        cand = np.repeat(Q[:, None] * _DENOM, C, axis=1)  # (K, C, n, 2)
        cand[:, :, m] = Q[:, None, u] * _DENOM + L[..., None] * (Q[:, None, w] - Q[:, None, u])
        cand = cand.reshape(K * C, n, 2)
        hit = np.nonzero((integer_signs(cand) == target).all(axis=1))[0]
        if len(hit):
            return _reduce(cand[hit[0]])
    return None


def middle_point(witness: np.ndarray, triple: tuple[int, int, int]) -> int:
    """The point of a collinear triple lying between the other two (exact, integers)."""
    pts = [witness[i].astype(object) for i in triple]
    axis = 0 if len({int(p[0]) for p in pts}) > 1 else 1
    order = sorted(range(3), key=lambda x: int(pts[x][axis]))
    return triple[order[1]]


def _mismatch(w: np.ndarray, codes: np.ndarray, n: int, zero: np.ndarray | None = None) -> np.ndarray:
    """(N,) bool: rows of integer configurations w (N, n, 2) whose exact signs differ from the
    sign vectors ``codes`` (with a 0 at ``zero[r]`` when given). One determinant column per
    triple in int64 when every |coordinate| < 2**30 (no overflow), Python integers otherwise."""
    if w.size and int(np.abs(w).max()) >= 2**30:
        expect = decode_many(codes, n)
        if zero is not None:
            expect[np.arange(len(codes)), zero] = 0
        return ~(integer_signs(w) == expect).all(axis=1)
    x = np.ascontiguousarray(w[..., 0], dtype=np.int64)
    y = np.ascontiguousarray(w[..., 1], dtype=np.int64)
    T = len(triples(n))
    bad = np.zeros(len(codes), dtype=bool)
    for t, (i, j, k) in enumerate(triples(n)):
        xi, xj, yi, yj = x[:, i] - x[:, k], x[:, j] - x[:, k], y[:, i] - y[:, k], y[:, j] - y[:, k]
        d = np.sign(xi * yj - yi * xj)
        expect = 1 - 2 * ((codes >> (T - 1 - t)) & 1)
        if zero is not None:
            expect = np.where(zero == t, 0, expect)
        bad |= d != expect
    return bad


def check_strata(codes: np.ndarray, witnesses, n: int) -> None:
    """WitnessError unless every witness realises exactly its stratum (exact integers).

    ``witnesses``: an (S, n, 2) array or a :class:`~service.core.strata.model.Transported`, checked in
    blocks so that memory stays bounded for n = 7."""
    if len(witnesses) != len(codes):
        raise WitnessError(f"n={n}: {len(witnesses)} stratum witnesses for {len(codes)} strata")
    codes = np.asarray(codes, dtype=np.int64)
    for lo, hi, w in blocks(witnesses):
        _check_range(w, "stratum", n)
        bad = np.nonzero(_mismatch(w, codes[lo:hi], n))[0]
        if len(bad):
            raise WitnessError(
                f"n={n}: the witness of stratum {int(codes[lo + bad[0]])} does not realise it "
                f"({len(bad)} stratum witnesses of a block do not re-check)"
            )


def check_walls(codes, a, b, pos, middle, walls, n: int) -> None:
    """WitnessError unless every wall witness has exactly the crossed triple collinear, every
    other sign as in both strata, the strata differ only there (a < b), and the middle point
    lies strictly between the other two. Vectorised, exact integers, in blocks."""
    a, b, pos, middle = (np.asarray(x, dtype=np.int64) for x in (a, b, pos, middle))
    codes = np.asarray(codes, dtype=np.int64)
    if len(walls) != len(a):
        raise WitnessError(f"n={n}: {len(walls)} wall witnesses for {len(a)} adjacencies")
    if len(a) == 0:
        return
    if not (a < b).all():
        raise WitnessError(f"n={n}: an adjacency has edge_a >= edge_b")
    T = len(triples(n))
    if not np.array_equal(codes[a] ^ codes[b], np.int64(1) << (T - 1 - pos)):
        raise WitnessError(f"n={n}: an adjacency's strata do not differ in exactly its triple")
    tri_all = np.asarray(triples(n), dtype=np.int64)
    for lo, hi, w in blocks(walls):
        _check_range(w, "wall", n)
        ab, pb, mb = a[lo:hi], pos[lo:hi], middle[lo:hi]
        bad = np.nonzero(_mismatch(w, codes[ab], n, zero=pb))[0]
        if len(bad):
            x = int(bad[0])
            raise WitnessError(
                f"n={n}: the wall witness between strata {int(codes[ab[x]])} and "
                f"{int(codes[b[lo + x]])} does not check"
            )
        rows = np.arange(hi - lo)
        tri = tri_all[pb]
        is_mid = tri == mb[:, None]
        if not is_mid.any(axis=1).all():
            raise WitnessError(f"n={n}: an adjacency's middle point is not in its triple")
        others = np.sort(np.where(is_mid, -1, tri), axis=1)[:, 1:]
        # Python integers unless int64 cannot overflow in the dot product
        w = w if (w.size == 0 or int(np.abs(w).max()) < 2**30) else w.astype(object)
        pm, p0, p1 = w[rows, mb], w[rows, others[:, 0]], w[rows, others[:, 1]]
        if not (((p0 - pm) * (p1 - pm)).sum(axis=1) < 0).all():
            raise WitnessError(f"n={n}: an adjacency's middle point is not between the other two")


def _check_range(w: np.ndarray, name: str, n: int) -> None:
    if w.size and int(np.abs(w).max()) >= COORD_LIMIT:
        raise WitnessError(f"n={n}: a {name} witness has a coordinate of 2**31 or more")
