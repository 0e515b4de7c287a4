"""Distribution vectors over subsets of m = 6 and 7 points: the 4 corners and 2 or 3 vertices.

Section 4 proposes m > 5: every subset of k = m - 4 non-corner vertices, taken in ascending
index order as p5..pm after the corners p1..p4, is an m-point configuration whose state is
counted. A subset is *on a wall* when one of its C(m,3) triples is (exactly, or within the
tolerance of :mod:`service.core.mesh.distribution`); it is counted apart. The signs reuse what the per-vertex
kernel already knows: the 4 corner signs, and each vertex's 6 signs with two corners; only the
triples with two or three free vertices are evaluated per subset, exactly (float filter, then
the exact fallback), on (S,) columns without (S, m, 2) gathers. Codes are accumulated column by
column.

Subsets are enumerated exactly in lexicographic order, in chunks, or sampled: ``samples``
subsets drawn uniformly with replacement (each a uniform k-subset), from a seeded generator, so
that the same seed gives the same subsets.

>>> enumerate_subsets(4, 2).tolist()
[[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]]
>>> sample_subsets(10, 3, 4, seed=1).shape
(4, 3)
"""

from __future__ import annotations

from math import comb

import numpy as np

from ..errors import InvalidInput
from ..geometry.signs import triples
from .distribution import CORNER_PAIRS, VertexSigns, orient

__all__ = ["enumerate_subsets", "sample_subsets", "subset_codes", "wilson_interval", "n_subsets"]

_PAIR_INDEX = {p: q for q, p in enumerate(CORNER_PAIRS)}


def enumerate_subsets(n_free: int, k: int, start: int = 0, stop: int | None = None) -> np.ndarray:
    """(S, k) int64: the k-subsets of range(n_free) in lexicographic order, rows start..stop."""
    if k == 1:
        rows = np.arange(n_free, dtype=np.int64)[:, None]
    elif k == 2:
        i, j = np.triu_indices(n_free, 1)
        rows = np.stack([i, j], axis=1).astype(np.int64)
    elif k == 3:
        parts = []
        for a in range(n_free - 2):
            m = n_free - a - 1
            i, j = np.triu_indices(m, 1)
            parts.append(np.stack([np.full(i.size, a), i + a + 1, j + a + 1], axis=1))
        rows = np.concatenate(parts).astype(np.int64) if parts else np.zeros((0, 3), dtype=np.int64)
    else:
        raise InvalidInput(f"subsets of 1, 2 or 3 free vertices are implemented; got {k}")
    return rows[start:stop]


def sample_subsets(n_free: int, k: int, samples: int, seed: int = 0) -> np.ndarray:
    """(samples, k) int64: uniform random k-subsets (rows ascending), reproducible by ``seed``."""
    if n_free < k:
        raise InvalidInput(f"a subset of {k} free vertices needs at least {k}; the mesh has {n_free}")
    rng = np.random.default_rng(seed)
    out = np.sort(rng.integers(0, n_free, size=(samples, k)), axis=1)
    while True:
        bad = (np.diff(out, axis=1) == 0).any(axis=1)
        if not bad.any():
            return out.astype(np.int64)
        out[bad] = np.sort(rng.integers(0, n_free, size=(int(bad.sum()), k)), axis=1)


def subset_codes(points: np.ndarray, vs: VertexSigns, subsets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(codes (S,) int64, near (S,) bool) of the m-point configurations (corners, subset rows).

    ``subsets`` index ``vs.others`` (the non-corner vertices); ``codes`` is meaningless where
    ``near``. Uses ``vs.atol`` as the absolute tolerance.
    """
    k = subsets.shape[1]
    m = 4 + k
    tri = triples(m)
    length = len(tri)
    q = points[vs.others]
    cp = points[vs.corners]
    xs = [q[subsets[:, a]] for a in range(k)]  # (S, 2) each
    code = np.zeros(subsets.shape[0], dtype=np.int64)
    near = vs.near[subsets].any(axis=1)
    for t, (i, j, l) in enumerate(tri):
        weight = np.int64(1) << np.int64(length - 1 - t)
        if l < 4:
            if vs.corner_signs[t] < 0:
                code |= weight
            continue
        if j < 4:
            col = vs.signs[subsets[:, l - 4], _PAIR_INDEX[(i, j)]]
            code |= (col < 0).astype(np.int64) * weight
            continue
        a = cp[i] if i < 4 else xs[i - 4]
        b, c = xs[j - 4], xs[l - 4]
        s, nr = orient(a[..., 0], a[..., 1], b[:, 0], b[:, 1], c[:, 0], c[:, 1], vs.atol, vs.bound)
        code |= (s < 0).astype(np.int64) * weight
        near |= nr
    return code, near


def wilson_interval(count: np.ndarray, total: int, z: float = 1.959964) -> np.ndarray:
    """(K, 2) Wilson score intervals (95 % by default) of proportions count / total.

    >>> wilson_interval(np.array([50]), 100).round(4).tolist()
    [[0.4038, 0.5962]]
    """
    c = np.asarray(count, dtype=np.float64)
    if total <= 0:
        return np.zeros((c.size, 2))
    p = c / total
    denom = 1 + z * z / total
    centre = (p + z * z / (2 * total)) / denom
    half = z * np.sqrt(p * (1 - p) / total + z * z / (4 * total * total)) / denom
    return np.stack([np.clip(centre - half, 0, 1), np.clip(centre + half, 0, 1)], axis=1)


def n_subsets(n_free: int, k: int) -> int:
    return comb(n_free, k)
