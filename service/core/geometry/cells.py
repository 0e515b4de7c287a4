"""Realisations of n points grown from realisations of n-1: the new point in every cell.

The lines through the pairs of p1..p(n-1) cut the plane into cells, and the signs of the
triples containing a new point pn depend only on the cell it lies in. Every cell (bounded or
not) has a vertex of the arrangement on its boundary, so stepping from each vertex into each
of the sectors the lines through it make (half-way to the nearest other line) reaches every
cell. The steps are floats; the configurations are then rounded to integers on the coarsest
dyadic grid that keeps the signs, and every sign is recomputed exactly from those integers,
so a rounded point that left its cell only yields another (still exact) realisation.

>>> import numpy as np
>>> base = np.array([[[0, 0], [4, 0], [0, 4]]])
>>> P = extend_in_cells(base)
>>> P.shape[1:], len({tuple(x) for x in integer_signs(P).tolist()})
((4, 2), 7)
"""

from __future__ import annotations

from itertools import combinations

import numpy as np

from .orientation import integer_signs

__all__ = ["cell_points", "extend_in_cells", "grow_pool"]

def _vertex_directions(P: np.ndarray):
    """(vertices (R, V, 2), directions (R, V, D, 2), own (V, L) bool: lines through each vertex).

    Vertices are the crossings of lines with no common point, then the points themselves;
    directions bisect the sectors around each vertex (4 at a crossing, 2(k-1) at a point).
    """
    R, k, _ = P.shape
    pairs = list(combinations(range(k), 2))
    verts, dirs, own = [], [], []
    for a, b in combinations(range(len(pairs)), 2):
        (p, q), (r, s) = pairs[a], pairs[b]
        if len({p, q, r, s}) < 4:
            continue
        d1, d2 = P[:, q] - P[:, p], P[:, s] - P[:, r]
        cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
        w = P[:, r] - P[:, p]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (w[:, 0] * d2[:, 1] - w[:, 1] * d2[:, 0]) / cross
            v = P[:, p] + t[:, None] * d1
        e1 = d1 / np.linalg.norm(d1, axis=1, keepdims=True)
        e2 = d2 / np.linalg.norm(d2, axis=1, keepdims=True)
        dd = np.stack([e1 + e2, e1 - e2, -e1 - e2, e2 - e1], axis=1)
        verts.append(v)
        dirs.append(dd)
        own.append([x in (a, b) for x in range(len(pairs))])
    out_v = [np.stack(verts, axis=1)] if verts else []
    out_d = [np.stack(dirs, axis=1)] if dirs else []
    # at each point: the k-1 lines to the others, sorted by angle mod pi; bisect each sector
    pt_dirs = []
    for i in range(k):
        others = [j for j in range(k) if j != i]
        vec = P[:, others] - P[:, i : i + 1]
        ang = np.sort(np.mod(np.arctan2(vec[..., 1], vec[..., 0]), np.pi), axis=1)
        nxt = np.concatenate([ang[:, 1:], ang[:, :1] + np.pi], axis=1)
        mid = (ang + nxt) / 2
        mid = np.concatenate([mid, mid + np.pi], axis=1)
        pt_dirs.append(np.stack([np.cos(mid), np.sin(mid)], axis=-1))
        own.append([i in pairs[x] for x in range(len(pairs))])
    out_v.append(P.astype(np.float64))
    D = max(x.shape[2] for x in out_d) if out_d else 0
    D = max(D, pt_dirs[0].shape[1])
    pad = lambda x: np.concatenate(  # noqa: E731  repeat the first direction to a common width
        [x, np.repeat(x[:, :, :1], D - x.shape[2], axis=2)], axis=2
    )
    out_d = [pad(x) for x in out_d] + [pad(np.stack(pt_dirs, axis=1))]
    return np.concatenate(out_v, axis=1), np.concatenate(out_d, axis=1), np.asarray(own, dtype=bool), pairs


def cell_points(P: np.ndarray) -> np.ndarray:
    """(R, C, 2) float points, at least one inside every cell of the arrangement of the lines
    through the pairs of each configuration P[r] (R, k, 2); NaN where a step failed."""
    P = np.asarray(P, dtype=np.float64)
    V, Dn, own, pairs = _vertex_directions(P)
    A = P[:, [p for p, _ in pairs]]  # line x: A + s (B - A)
    B = P[:, [q for _, q in pairs]]
    n_line = B - A
    nrm = np.stack([-n_line[..., 1], n_line[..., 0]], axis=-1)  # (R, L, 2) normals
    off = (nrm * A).sum(-1)  # line: nrm . x = off
    # ray v + t d meets line x at t = (off - nrm.v) / (nrm.d)
    num = off[:, None, :] - np.einsum("rvc,rlc->rvl", V, nrm)  # (R, V, L)
    den = np.einsum("rvdc,rlc->rvdl", Dn, nrm)  # (R, V, D, L)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = num[:, :, None, :] / den
    t = np.where(own[None, :, None, :] | ~(t > 1e-12), np.inf, t)
    step = np.min(t, axis=-1) / 2
    step = np.where(np.isfinite(step), step, 1.0)
    pts = V[:, :, None, :] + step[..., None] * Dn
    return pts.reshape(P.shape[0], -1, 2)


def _new_signs(base: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Exact int8 signs (N, C(k,2)) of the triples (i, j, new), i < j in the paper's order, for
    integer base points (N, k, 2) and new points q (N, 2), all |coordinate| < 2**30."""
    k = base.shape[1]
    x = base[..., 0] - q[:, :1]
    y = base[..., 1] - q[:, 1:]
    cols = [np.sign(x[:, i] * y[:, j] - y[:, i] * x[:, j]) for j in range(1, k) for i in range(j)]
    return np.stack(cols, axis=1).astype(np.int8)


def extend_in_cells(P: np.ndarray, limit: int = 1 << 10) -> np.ndarray:
    """(M, k+1, 2) integer configurations: each P[r] (integers, in general position) with a
    new last point in every cell reached, on the coarsest grid (P scaled by 1, 2, 4, ...) that
    gives the same signs as a fine one; configurations that would need a coordinate of
    ``limit`` or more are dropped. Unsorted, may repeat."""
    P = np.asarray(P, dtype=np.int64)
    R, k, _ = P.shape
    pts = cell_points(P)
    C = pts.shape[1]
    src = np.repeat(np.arange(R), C)
    q = pts.reshape(R * C, 2)
    ok = np.isfinite(q).all(axis=1) & (np.abs(q) < limit).all(axis=1)
    src, q = src[ok], q[ok]
    fine = 1 << 12
    ref = _new_signs(P[src] * fine, np.rint(q * fine).astype(np.int64))
    todo = np.flatnonzero((ref != 0).all(axis=1))
    out = np.zeros((src.shape[0], k + 1, 2), dtype=np.int64)
    done = np.zeros(src.shape[0], dtype=bool)
    span = np.abs(P).reshape(R, -1).max(axis=1)
    d = 1
    while d <= fine and todo.size:
        qd = np.rint(q[todo] * d)
        small = (np.abs(qd) < limit).all(axis=1) & (span[src[todo]] * d < limit)
        t, qd = todo[small], qd[small].astype(np.int64)
        base = P[src[t]] * d
        same = (_new_signs(base, qd) == ref[t]).all(axis=1)
        hit = t[same]
        out[hit, :k] = base[same]
        out[hit, k] = qd[same]
        done[hit] = True
        todo = todo[~done[todo]]
        d *= 2
    return out[done]


def grow_pool(codes: np.ndarray, n: int, rep: np.ndarray, perm: np.ndarray, base: np.ndarray,
              pool_size: int = 48, limit: int = 1 << 10):
    """Realisations of every S_n orbit representative of ``codes`` (n points), grown from
    integer realisations ``base`` (R, n-1, 2) of n-1 points by :func:`extend_in_cells`.

    Returns {rep index: (K, n, 2) int64} with up to ``pool_size`` realisations each, smallest
    coordinates first, every one in the representative's own labelling (re-checked exactly);
    WitnessError if some orbit is never reached.
    """
    from ..errors import WitnessError
    from .signs import encode_many

    X = extend_in_cells(base, limit)
    code = encode_many(integer_signs(X))
    idx = np.minimum(np.searchsorted(codes, code), len(codes) - 1)
    if not (codes[idx] == code).all():
        raise WitnessError(f"n={n}: a grown configuration has signs that are no stratum")
    r = rep[idx]
    size = np.abs(X).reshape(len(X), -1).max(axis=1)
    order = np.lexsort((size, r))
    r_sorted = r[order]
    orbits, first = np.unique(r_sorted, return_index=True)
    missing = np.setdiff1d(np.unique(rep), orbits)
    if missing.size:
        raise WitnessError(f"n={n}: no realisation grown for orbit representatives {missing.tolist()}")
    inv = np.argsort(perm, axis=1)
    out = {}
    ends = np.append(first[1:], len(order))
    for o, lo, hi in zip(orbits.tolist(), first.tolist(), ends.tolist()):
        h = order[lo : min(hi, lo + pool_size)]
        # codes[idx] = act(perm[idx], rep): X[inv[idx]] realises the representative
        P = np.take_along_axis(X[h], inv[idx[h]][:, :, None], axis=1)
        if not (encode_many(integer_signs(P)) == codes[o]).all():
            raise WitnessError(f"n={n}: a transported realisation of orbit {o} does not re-check")
        out[int(o)] = P
    return out
