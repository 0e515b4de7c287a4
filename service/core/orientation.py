"""Exact orientation signs d_ijk = det[[xi,yi,1],[xj,yj,1],[xk,yk,1]] for many point sets at once.

The float path evaluates ``(xi-xk)(yj-yk) - (yi-yk)(xj-xk)`` in IEEE double precision and keeps
its sign only where Shewchuk's a-priori bound (Robust Adaptive Floating-Point Geometric
Predicates, 1997: ``|det| > (3 + 16 eps) eps (|left| + |right|)``) proves it right; every other
triple (near-degenerate, overflowing or underflowing) is recomputed exactly from the floats as
given: vectorised with error-free transformations into a floating-point expansion, or with
``fractions.Fraction`` for coordinates of extreme magnitude (beyond 2**+-200). Integer input with |coordinate| < 2**30 is
computed exactly in int64 (no product overflows); larger integers go through Python integers.

>>> orientation_signs([[0, 0], [1, 0], [0, 1]]).tolist()
[1]
>>> orientation_signs([[0.1, 0.1], [0.2, 0.2], [0.3, 0.3]]).tolist()  # exactly on y = x
[0]
>>> orientation_signs([[0.1, 0.1], [0.2, 0.2], [0.3, 0.30000000000000004]]).tolist()
[1]
>>> orientation_signs([[0, 0], [1, 1], [3, 3]]).tolist()
[0]
"""

from __future__ import annotations

from fractions import Fraction
from functools import lru_cache

import numpy as np

from .errors import InvalidInput
from .signs import triples

__all__ = [
    "orientation_signs",
    "coincident_pairs",
    "near_walls",
    "integer_signs",
    "CCW_ERRBOUND_A",
]

_EPS = 2.0**-53
#: Shewchuk's ccwerrboundA: (3 + 16 eps) eps
CCW_ERRBOUND_A = (3.0 + 16.0 * _EPS) * _EPS
# below this, products may have underflowed and the relative bound no longer holds
_TINY = 2.0**-400
_INT_SAFE = 2**30


@lru_cache(maxsize=None)
def _index_arrays(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = np.asarray(triples(n), dtype=np.intp).reshape(-1, 3)
    return t[:, 0].copy(), t[:, 1].copy(), t[:, 2].copy()


def _as_points(points) -> np.ndarray:
    p = np.asarray(points)
    if p.dtype == object or p.dtype.kind not in "iuf":
        raise InvalidInput("points must be numbers")
    if p.ndim < 2 or p.shape[-1] != 2:
        raise InvalidInput(f"points must have shape (..., n, 2); got {p.shape}")
    if p.shape[-2] < 3:
        raise InvalidInput(f"at least 3 points are needed; got {p.shape[-2]}")
    return p


def integer_signs(points) -> np.ndarray:
    """Exact signs of integer configurations (..., n, 2); the witness re-check.

    Uses int64 when every |coordinate| < 2**30 and Python integers otherwise.
    """
    p = np.asarray(points)
    if p.dtype.kind not in "iu" and p.dtype != object:
        raise InvalidInput("integer_signs needs integer coordinates")
    if p.size and p.dtype != object and int(np.abs(p.astype(np.int64)).max()) < _INT_SAFE:
        return _det_signs_int64(p.astype(np.int64))
    return _det_signs_object(p.astype(object))


def _det_signs_int64(p: np.ndarray) -> np.ndarray:
    i, j, k = _index_arrays(p.shape[-2])
    a, b, c = p[..., i, :], p[..., j, :], p[..., k, :]
    det = (a[..., 0] - c[..., 0]) * (b[..., 1] - c[..., 1]) - (a[..., 1] - c[..., 1]) * (
        b[..., 0] - c[..., 0]
    )
    return np.sign(det).astype(np.int8)


def _det_signs_object(p: np.ndarray) -> np.ndarray:
    i, j, k = _index_arrays(p.shape[-2])
    a, b, c = p[..., i, :], p[..., j, :], p[..., k, :]
    det = (a[..., 0] - c[..., 0]) * (b[..., 1] - c[..., 1]) - (a[..., 1] - c[..., 1]) * (
        b[..., 0] - c[..., 0]
    )
    return np.vectorize(lambda v: (v > 0) - (v < 0), otypes=[np.int8])(det)


def _two_sum(a, b):
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


_SPLITTER = 134217729.0  # 2**27 + 1


def _split(a):
    c = _SPLITTER * a
    hi = c - (c - a)
    return hi, a - hi


def _two_product(a, b):
    p = a * b
    ahi, alo = _split(a)
    bhi, blo = _split(b)
    return p, alo * blo - (((p - ahi * bhi) - alo * bhi) - ahi * blo)


def _expansion_signs(ax, ay, bx, by, cx, cy) -> np.ndarray:
    """Exact signs of (ax-cx)(by-cy) - (ay-cy)(bx-cx) for 1-D float arrays, vectorised.

    Error-free transformations (Knuth's TwoSum, Dekker's TwoProduct) turn the determinant into
    16 floats whose sum is exact; Shewchuk's grow-expansion makes them a nonoverlapping
    expansion, whose sign is that of its largest nonzero component. Exact when no step
    overflows or underflows, which holds for coordinates of magnitude in [2**-200, 2**200] or 0.
    """
    terms = []
    d1, e1 = _two_sum(ax, -cx)
    d2, e2 = _two_sum(by, -cy)
    d3, e3 = _two_sum(ay, -cy)
    d4, e4 = _two_sum(bx, -cx)
    for (u, v), sign in (((d1, e1), (d2, e2)), 1.0), (((d3, e3), (d4, e4)), -1.0):
        for x in u:
            for y in v:
                p, q = _two_product(x, y)
                terms += [sign * p, sign * q]
    expansion: list[np.ndarray] = []
    for t in terms:
        q = t
        for i, e in enumerate(expansion):
            q, expansion[i] = _two_sum(q, e)
        expansion.append(q)
    out = np.zeros(ax.shape, dtype=np.int8)
    for e in expansion:  # increasing magnitude: the last nonzero component decides
        out = np.where(e != 0, np.sign(e).astype(np.int8), out)
    return out


_EXP_LO, _EXP_HI = 2.0**-200, 2.0**200


def _exact_sign(a, b, c) -> int:
    ax, ay, bx, by, cx, cy = (Fraction(float(v)) for v in (*a, *b, *c))
    det = (ax - cx) * (by - cy) - (ay - cy) * (bx - cx)
    return (det > 0) - (det < 0)


def orientation_signs(points) -> np.ndarray:
    """Exact sign of every triple's orientation determinant, in the paper's order.

    ``points`` has shape (n, 2) or (..., n, 2); the result has shape (..., C(n,3)) with values
    +1 (counter-clockwise), -1 (clockwise) and 0 (exactly collinear).
    """
    p = _as_points(points)
    if p.dtype.kind in "iu":
        return integer_signs(p)
    p = p.astype(np.float64, copy=False)
    if not np.isfinite(p).all():
        raise InvalidInput("coordinates must be finite numbers (no NaN or infinity)")
    i, j, k = _index_arrays(p.shape[-2])
    a, b, c = p[..., i, :], p[..., j, :], p[..., k, :]
    with np.errstate(over="ignore", invalid="ignore", under="ignore"):
        left = (a[..., 0] - c[..., 0]) * (b[..., 1] - c[..., 1])
        right = (a[..., 1] - c[..., 1]) * (b[..., 0] - c[..., 0])
        det = left - right
        detsum = np.abs(left) + np.abs(right)
        sure = (np.abs(det) > CCW_ERRBOUND_A * detsum) & (detsum > _TINY) & np.isfinite(detsum)
    out = np.sign(det, where=sure, out=np.zeros(det.shape)).astype(np.int8)
    if not sure.all():
        idx = np.nonzero(~sure)
        six = np.stack([a[idx][:, 0], a[idx][:, 1], b[idx][:, 0], b[idx][:, 1], c[idx][:, 0], c[idx][:, 1]])
        mag = np.abs(six)
        safe = ((mag == 0) | ((mag >= _EXP_LO) & (mag <= _EXP_HI))).all(axis=0)
        res = np.empty(six.shape[1], dtype=np.int8)
        if safe.any():
            res[safe] = _expansion_signs(*six[:, safe])
        for r in np.nonzero(~safe)[0].tolist():  # extreme magnitudes: rational arithmetic
            res[r] = _exact_sign(six[0:2, r], six[2:4, r], six[4:6, r])
        out[idx] = res
    return out


def coincident_pairs(points) -> list[tuple[int, int]]:
    """0-based pairs (i, j), i < j, of exactly equal points of one configuration (n, 2)."""
    p = _as_points(points)
    if p.ndim != 2:
        raise InvalidInput("coincident_pairs takes one configuration of shape (n, 2)")
    seen: dict[tuple, list[int]] = {}
    for idx, row in enumerate(p.tolist()):
        seen.setdefault(tuple(row), []).append(idx)
    return [
        (g[x], g[y]) for g in seen.values() if len(g) > 1 for x in range(len(g)) for y in range(x + 1, len(g))
    ]


def near_walls(points, tolerance: float) -> np.ndarray:
    """(..., C(n,3)) bool: triples with a point within ``tolerance`` of the line through the others.

    ``points`` is one configuration (n, 2) or a stack (..., n, 2). The distance of p_k from line
    p_i p_j is |d_ijk| / |p_i - p_j|; a triple is near a wall when the smallest of its three
    point-line distances is <= tolerance. Exactly collinear triples are always near. Computed in
    floats: ``tolerance`` is a user's margin, not an exact test.
    """
    p = _as_points(points).astype(np.float64)
    if not (tolerance >= 0 and np.isfinite(tolerance)):
        raise InvalidInput("tolerance must be a finite number >= 0")
    i, j, k = _index_arrays(p.shape[-2])
    a, b, c = p[..., i, :], p[..., j, :], p[..., k, :]
    det = np.abs(
        (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0])
    )
    longest = np.maximum.reduce(
        [np.hypot(*np.moveaxis(b - a, -1, 0)), np.hypot(*np.moveaxis(c - a, -1, 0)), np.hypot(*np.moveaxis(c - b, -1, 0))]
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        dist = np.where(longest > 0, det / longest, 0.0)
    exact_zero = orientation_signs(p) == 0
    return (dist <= tolerance) | exact_zero
