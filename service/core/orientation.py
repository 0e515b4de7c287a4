"""Exact orientation signs d_ijk = det[[xi,yi,1],[xj,yj,1],[xk,yk,1]] for many point sets at once.

The float path evaluates ``(xi-xk)(yj-yk) - (yi-yk)(xj-xk)`` in IEEE double precision and keeps
its sign only where Shewchuk's a-priori bound (Robust Adaptive Floating-Point Geometric
Predicates, 1997: ``|det| > (3 + 16 eps) eps (|left| + |right|)``) proves it right; every other
triple (near-degenerate, overflowing or underflowing) is recomputed exactly from the floats as
given by :func:`service.core.exact.exact_signs`: vectorised, with no rational arithmetic, after
scaling each triple by an exact power of two (so subnormal points or points near 1e300 cost
about what ordinary ones do). Integer input with |coordinate| < 2**30 is computed exactly in
int64 (no product overflows); larger integers go through Python integers.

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

from functools import lru_cache

import numpy as np

from .errors import InvalidInput
from .exact import exact_signs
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
_BLOCK = 16384  # triples per block of the float filter: its temporaries stay in cache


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
    n = p.shape[-2]
    i, j, k = _index_arrays(n)
    flat = p.reshape(-1, n, 2)
    out = np.empty((flat.shape[0], i.size), dtype=np.int8)
    step = max(1, _BLOCK // i.size)
    for lo in range(0, flat.shape[0], step):
        x, y = flat[lo : lo + step, :, 0], flat[lo : lo + step, :, 1]
        out[lo : lo + step] = _signs_block(x[:, i], y[:, i], x[:, j], y[:, j], x[:, k], y[:, k])
    return out.reshape(p.shape[:-2] + (i.size,))


def _signs_block(ax, ay, bx, by, cx, cy) -> np.ndarray:
    """Signs of one block of triples (2-D arrays): the float filter, then the exact path."""
    with np.errstate(over="ignore", invalid="ignore", under="ignore"):
        left = (ax - cx) * (by - cy)
        right = (ay - cy) * (bx - cx)
        det = left - right
        detsum = np.abs(left) + np.abs(right)
        valid = (detsum > _TINY) & np.isfinite(detsum)
        sure = (np.abs(det) > CCW_ERRBOUND_A * detsum) & valid
    out = np.sign(det, where=sure, out=np.zeros(det.shape)).astype(np.int8)
    if not sure.all():
        undecided = ~sure
        six = np.stack([ax, ay, bx, by, cx, cy])[:, undecided]
        out[undecided] = exact_signs(*six, filtered=valid[undecided])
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
