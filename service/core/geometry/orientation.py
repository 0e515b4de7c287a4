"""Exact orientation signs d_ijk = det[[xi,yi,1],[xj,yj,1],[xk,yk,1]] for many point sets at once.

The float path evaluates ``(xi-xk)(yj-yk) - (yi-yk)(xj-xk)`` in IEEE double precision and keeps
its sign only where Shewchuk's a-priori bound (Robust Adaptive Floating-Point Geometric
Predicates, 1997: ``|det| > (3 + 16 eps) eps (|left| + |right|)``) proves it right; every other
triple (near-degenerate, overflowing or underflowing) is recomputed exactly from the floats as
given by :func:`service.core.geometry.exact.exact_signs`: vectorised, with no rational arithmetic, after
scaling each triple by an exact power of two (so subnormal points or points near 1e300 cost
about what ordinary ones do). Integer input with |coordinate| < 2**30 is computed exactly in
int64 (no product overflows); larger integers (any integer dtype, uint64 beyond 2**63, Python
ints of any size) go through Python integers. A list mixing floats with integers that float64
cannot hold (|v| > 2**53) is not rounded: it is computed in exact rationals
(:func:`exact_values`).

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

from ..errors import InvalidInput
from .exact import exact_block, finish_pending
from .signs import triples

__all__ = [
    "orientation_signs",
    "coincident_pairs",
    "near_walls",
    "integer_signs",
    "exact_values",
    "CCW_ERRBOUND_A",
]

_EPS = 2.0**-53
#: Shewchuk's ccwerrboundA: (3 + 16 eps) eps
CCW_ERRBOUND_A = (3.0 + 16.0 * _EPS) * _EPS
# below this, products may have underflowed and the relative bound no longer holds
_TINY = 2.0**-400
_INT_SAFE = 2**30
#: integers of larger magnitude may not be float64 numbers
_F64_INT = 2**53
_BLOCK = 16384  # triples per block of the float filter: its temporaries stay in cache


@lru_cache(maxsize=None)
def _index_arrays(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = np.asarray(triples(n), dtype=np.intp).reshape(-1, 3)
    return t[:, 0].copy(), t[:, 1].copy(), t[:, 2].copy()


def exact_values(values) -> np.ndarray:
    """``values`` (numbers, nested lists or an array) as an array holding exactly the numbers
    given: the array itself when its dtype holds them (float64, any integer dtype); an object
    array of Python ints when integers exceed every dtype; an object array of ``Fraction`` values
    when floats are mixed with integers beyond 2**53 (which float64 would round). Raises
    InvalidInput for anything that is not a number (booleans included)."""
    p = values if isinstance(values, np.ndarray) else np.asarray(values)
    if p.dtype == object:
        return _exact_objects(p)
    if p.dtype.kind not in "iuf":
        raise InvalidInput("points must be numbers")
    if p.dtype.kind == "f" and not isinstance(values, np.ndarray) and p.size:
        with np.errstate(invalid="ignore"):
            big = float(np.abs(p).max()) >= _F64_INT  # NaN: False; the common case stops here
        if big:
            raw = np.asarray(values, dtype=object)
            if any(type(v) is int and abs(v) > _F64_INT for v in raw.reshape(-1).tolist()):
                return _exact_objects(raw)
    return p


def _exact_objects(p: np.ndarray) -> np.ndarray:
    from fractions import Fraction

    flat = p.reshape(-1).tolist()
    ints = True
    for v in flat:
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating, Fraction)):
            raise InvalidInput("points must be numbers")
        if not isinstance(v, (int, np.integer)):
            ints = False
    try:
        out = [int(v) for v in flat] if ints else [Fraction(v) for v in flat]  # Fraction(float) is exact
    except (ValueError, OverflowError):
        raise InvalidInput("coordinates must be finite numbers (no NaN or infinity)") from None
    a = np.empty(len(out), dtype=object)
    a[:] = out
    return a.reshape(p.shape)


def _as_points(points) -> np.ndarray:
    p = exact_values(points)
    if p.ndim < 2 or p.shape[-1] != 2:
        raise InvalidInput(f"points must have shape (..., n, 2); got {p.shape}")
    if p.shape[-2] < 3:
        raise InvalidInput(f"at least 3 points are needed; got {p.shape[-2]}")
    return p


def integer_signs(points) -> np.ndarray:
    """Exact signs of integer configurations (..., n, 2) of any integer dtype, or an object
    array of Python ints (or Fractions); the witness re-check.

    Uses int64 when every |coordinate| < 2**30 and Python integers otherwise (no dtype wraps:
    neither the int64 minimum nor uint64 beyond 2**63).
    """
    p = np.asarray(points)
    if p.dtype.kind not in "iu" and p.dtype != object:
        raise InvalidInput("integer_signs needs integer coordinates")
    if p.size and p.dtype != object and -_INT_SAFE < int(p.min()) and int(p.max()) < _INT_SAFE:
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
    if p.dtype.kind in "iu" or p.dtype == object:  # object: Python ints or Fractions, exact
        return integer_signs(p)
    p = p.astype(np.float64, copy=False)
    with np.errstate(over="ignore", invalid="ignore"):
        total = p.sum()  # finite: every coordinate is (no temporary array); else look closer
    if not np.isfinite(total) and not np.isfinite(p).all():
        raise InvalidInput("coordinates must be finite numbers (no NaN or infinity)")
    n = p.shape[-2]
    if p.ndim == 2 and n <= _ONE_MAX:  # one small configuration: the same filter in Python floats
        one = _one_signs(p.reshape(-1).tolist(), n)
        if one is not None:
            return np.array(one, dtype=np.int8)
    out = _float_signs(p.reshape(-1, n, 2))
    return out.reshape(p.shape[:-2] + (out.shape[1],))


#: configurations of up to this many points are filtered one triple at a time in Python floats
#: (35 triples at n = 7 in about 15 us, against about 150 us of numpy calls for one row)
_ONE_MAX = 10


@lru_cache(maxsize=None)
def _triple_list(n: int) -> tuple[tuple[int, int, int], ...]:
    return tuple((2 * i, 2 * j, 2 * k) for i, j, k in triples(n))


def _one_signs(row: list[float], n: int) -> list[int] | None:
    """The signs of one configuration (x0, y0, x1, ...) when the float filter of
    :func:`_float_signs` proves every one of them, else None (the caller takes the full path).
    An overflow gives inf or NaN, which no comparison below accepts."""
    out = []
    bound, tiny = CCW_ERRBOUND_A, _TINY
    for i, j, k in _triple_list(n):
        xk, yk = row[k], row[k + 1]
        left = (row[i] - xk) * (row[j + 1] - yk)
        right = (row[i + 1] - yk) * (row[j] - xk)
        det = left - right
        total = abs(left) + abs(right)
        if not (abs(det) > bound * total and total > tiny):
            return None
        out.append(1 if det > 0 else -1)
    return out


def _float_signs(flat: np.ndarray) -> np.ndarray:
    """(m, C(n,3)) signs of (m, n, 2) finite floats, block by block: the float filter in place in
    preallocated buffers, then the exact path on the block's undecided triples (gathered while
    the block is in cache); stage D, rare, once at the end for all blocks."""
    m, n = flat.shape[0], flat.shape[1]
    i, j, k = _index_arrays(n)
    t = i.size
    out = np.empty((m, t), dtype=np.int8)
    out_flat = out.reshape(-1)
    rows = max(1, _BLOCK // t)
    size = min(m, rows) * t
    buf = np.empty((6, size))
    coords = np.empty((6, size)) if n > 3 else None  # ax, ay, bx, by, cx, cy of the block's triples
    sure_buf = np.empty(size, dtype=bool)
    ok_buf = np.empty(size, dtype=bool)
    rows2 = flat.reshape(m, 2 * n)
    x, y = flat[..., 0], flat[..., 1]
    pending: list = []
    with np.errstate(over="ignore", invalid="ignore", under="ignore"):
        for lo in range(0, m, rows):
            hi = min(lo + rows, m)
            r = (hi - lo) * t
            ux, uy, vx, vy, left, right = (b[:r].reshape(hi - lo, t) for b in buf)
            sure = sure_buf[:r].reshape(hi - lo, t)
            ok = ok_buf[:r].reshape(hi - lo, t)
            if n == 3:  # views, no gathers
                np.subtract(x[lo:hi, 0:1], x[lo:hi, 2:3], out=ux)
                np.subtract(y[lo:hi, 0:1], y[lo:hi, 2:3], out=uy)
                np.subtract(x[lo:hi, 1:2], x[lo:hi, 2:3], out=vx)
                np.subtract(y[lo:hi, 1:2], y[lo:hi, 2:3], out=vy)
            else:
                xb, yb = x[lo:hi], y[lo:hi]
                ax, ay, bx, by, cx, cy = (c[:r].reshape(hi - lo, t) for c in coords)
                for src, cols_, dst in ((xb, i, ax), (yb, i, ay), (xb, j, bx), (yb, j, by), (xb, k, cx), (yb, k, cy)):
                    np.take(src, cols_, axis=1, out=dst)
                np.subtract(ax, cx, out=ux)
                np.subtract(ay, cy, out=uy)
                np.subtract(bx, cx, out=vx)
                np.subtract(by, cy, out=vy)
            np.multiply(ux, vy, out=left)
            np.multiply(uy, vx, out=right)
            det = np.subtract(left, right, out=ux)
            np.sign(det, out=uy)
            out[lo:hi] = uy  # NaN (an overflow) casts to garbage here; the exact path rewrites it
            np.abs(left, out=left)
            np.abs(right, out=right)
            detsum = np.add(left, right, out=left)
            np.greater(detsum, _TINY, out=ok)  # no underflow
            np.abs(det, out=vy)
            np.multiply(detsum, CCW_ERRBOUND_A, out=right)
            # sure: |det| > bound, without underflow; an overflow (inf or NaN) is never sure
            np.greater(vy, right, out=sure)
            np.logical_and(sure, ok, out=sure)
            if sure.all():
                continue
            idx = np.flatnonzero(~sure)
            if n == 3:
                six = np.ascontiguousarray(rows2[lo:hi][idx].T)
            else:
                six = coords[:, :r][:, idx] if idx.size < r else coords[:, :r].copy()
            where = idx + lo * t
            # the hint: the filter ran without underflow and without overflow (then the filter on
            # scaled values would fail again)
            hint = ok.reshape(-1)[idx] & np.isfinite(detsum.reshape(-1)[idx])
            out_flat[where] = exact_block(six, hint, pending, where)
        finish_pending(pending, out_flat)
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
    exact = _as_points(points)
    p = exact.astype(np.float64)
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
    exact_zero = orientation_signs(exact) == 0  # the numbers given, not their float64 roundings
    if tolerance == 0:  # only the exact zeros: a float distance of 0 may be a rounding
        return exact_zero
    return (dist <= tolerance) | exact_zero
