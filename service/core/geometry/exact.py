"""Exact signs of orientation determinants of float triples, vectorised, for any finite doubles.

The sign of ``(ax-cx)(by-cy) - (ay-cy)(bx-cx)`` for 1-D float64 arrays, exact for the values
given; what :func:`service.core.geometry.orientation.orientation_signs` calls for the triples its float
filter cannot decide. No rational arithmetic; every step is numpy over all triples at once.

Two paths, chosen per triple:

1. **Scaled adaptive path** (almost every triple). The six coordinates are scaled by a power of
   two, ``2**k``, chosen per triple so that the largest magnitude lands in ``[2**478, 2**479)``:
   exact in binary floating point as long as no value leaves the normal range, and the sign is
   unchanged (the determinant scales by ``2**2k``). The triple takes this path when every nonzero
   scaled coordinate has magnitude ``>= 2**-428`` ("the window"; this also proves the scaling
   exact, as results that large are normal). In the window every difference, product and error
   term below is exact: differences are multiples of ``2**-480`` and at most ``2**480``, so
   products are normal and their error terms representable, and no sum overflows. Then Shewchuk's
   adaptive ``orient2d`` (1997) in stages, each ending as soon as its error bound decides:
   A) the float determinant of the scaled values (this decides most triples that were only
   undecided because their products overflowed or underflowed: subnormal points, points near
   1e300); then the short exact path where the four subtraction tails are zero (the differences
   are exact, and by the monotonicity of rounding the float determinant's sign is exact unless
   it is 0, when the two products' error terms decide); otherwise B) the exact head expansion
   ``acx*bcy - acy*bcx``; C) the first-order tail correction; D) the full 16-term expansion.
2. **Exponent-split path**, for triples whose coordinates span more than about 2**906 (points
   near 1e300 together with points near 1e-300 in one triple). First two cheap exits: two
   coincident points or three equal x (or y) give 0; the float filter on the cyclic rotation
   that puts the smallest point last (so a determinant of big x tiny products is not lost in
   cancelling big x big ones) decides most of the rest. Otherwise the determinant is expanded into
   the six products of raw coordinates ``ax*by - ax*cy - cx*by - ay*bx + ay*cx + cy*bx``; each
   product is exactly ``(p + q) * 2**E`` from an error-free product of the normalised mantissas
   and an integer exponent. The 12 terms are sorted by exponent and cut into clusters wherever
   two consecutive exponents differ by more than 64: a nonzero cluster sum is a multiple of
   ``2**(low - 53)`` (``low`` its smallest exponent), larger than the sum of all terms below the
   cut, so the first cluster with a nonzero exact sum decides the sign. A cluster spans at most
   11 * 64 bits, so it is scaled into the double range and summed exactly.

>>> import numpy as np
>>> exact_signs(*np.array([[0.5], [0.5], [12.0], [12.0], [24.0], [24.0]])).tolist()
[0]
>>> exact_signs(*np.array([[1e300], [1e300], [2e300], [2e300], [1e-300], [3e-300]])).tolist()
[1]
"""

from __future__ import annotations

import numpy as np

__all__ = ["exact_signs", "exact_six", "exact_block", "finish_pending", "two_sum", "two_product", "expansion_sign"]

_EPS = 2.0**-53
_CCW_A = (3.0 + 16.0 * _EPS) * _EPS
_CCW_B = (2.0 + 12.0 * _EPS) * _EPS
_CCW_C = (9.0 + 64.0 * _EPS) * _EPS * _EPS
_RESULT = (3.0 + 8.0 * _EPS) * _EPS
_SPLITTER = 134217729.0  # 2**27 + 1
_TOP = 479  # scaled maximum magnitude in [2**(_TOP-1), 2**_TOP)
_WINDOW_LO = 2.0**-428
_GAP = 64  # exponent gap that separates clusters (> 53 + log2(12) needed)
_CLUSTER_TOP = 900  # a cluster's largest term is scaled to about 2**_CLUSTER_TOP
_ZERO_EXP = -(1 << 40)
_BLOCK = 8192  # triples per block: the temporaries stay in cache


def two_sum(a, b):
    """(s, e) with s = fl(a + b) and s + e = a + b exactly (Knuth), elementwise; no overflow."""
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


def _split(a):
    c = _SPLITTER * a
    hi = c - (c - a)
    return hi, a - hi


def two_product(a, b):
    """(p, e) with p = fl(a * b) and p + e = a * b exactly (Dekker), when no step under- or
    overflows (see the module docstring for the ranges where this is proven)."""
    p = a * b
    ahi, alo = _split(a)
    bhi, blo = _split(b)
    return p, alo * blo - (((p - ahi * bhi) - alo * bhi) - ahi * blo)


def expansion_sign(terms: list[np.ndarray]) -> np.ndarray:
    """Exact sign of the sum of float arrays ``terms`` (no overflow): Shewchuk's grow-expansion
    makes them a nonoverlapping expansion, whose largest nonzero component has the sign."""
    shape = terms[0].shape
    terms = [t for t in terms if t.any()]  # all-zero terms change nothing (often the error terms)
    expansion: list[np.ndarray] = []
    for t in terms:
        q = t
        for i, e in enumerate(expansion):
            q, expansion[i] = two_sum(q, e)
        expansion.append(q)
    out = np.zeros(shape, dtype=np.int8)
    for e in expansion:  # increasing magnitude: the last nonzero component decides
        out = np.where(e != 0, np.sign(e).astype(np.int8), out)
    return out


def exact_signs(ax, ay, bx, by, cx, cy, filtered=None) -> np.ndarray:
    """Exact sign (int8: -1, 0, 1) of ``(ax-cx)(by-cy) - (ay-cy)(bx-cx)`` for 1-D float64
    arrays of finite values, elementwise.

    ``filtered`` (optional bool array) marks triples whose plain float filter already ran
    without overflow or underflow and failed; the float filter on the scaled values is then
    skipped for them (it would fail again). It only saves time: the result is exact either way.
    """
    six = np.stack([np.asarray(v, dtype=np.float64) for v in (ax, ay, bx, by, cx, cy)])
    return exact_six(six, filtered)


def exact_six(six: np.ndarray, filtered=None) -> np.ndarray:
    """:func:`exact_signs` of a (6, R) float64 array of rows ax, ay, bx, by, cx, cy."""
    r = six.shape[1]
    out = np.empty(r, dtype=np.int8)
    filtered = np.zeros(r, dtype=bool) if filtered is None else np.asarray(filtered, dtype=bool)
    pending: list = []
    with np.errstate(over="ignore", under="ignore", invalid="ignore"):
        for lo in range(0, r, _BLOCK):
            hi = min(lo + _BLOCK, r)
            out[lo:hi] = exact_block(six[:, lo:hi], filtered[lo:hi], pending, np.arange(lo, hi))
        finish_pending(pending, out)
    return out


def exact_block(six: np.ndarray, filtered: np.ndarray, pending: list, where: np.ndarray) -> np.ndarray:
    """Signs of one block of (6, R) triples, except those needing the full expansion (stage D):
    left 0 and recorded in ``pending`` under their positions ``where`` (an (R,) index array), for
    :func:`finish_pending` to decide in one vectorised pass over all blocks (stage D costs about
    1000 numpy calls, whatever the number of rows). Call under ``np.errstate(all="ignore")``.
    """
    found: list = []
    out = _block(six, filtered, found)
    pending += [(where[rows], args) for rows, args in found]
    return out


def finish_pending(pending: list, out: np.ndarray) -> None:
    """Stage D for every row that :func:`exact_block` left in ``pending``, written into ``out``."""
    if pending:
        rows = np.concatenate([f[0] for f in pending])
        out[rows] = _full(*(np.concatenate([f[1][i] for f in pending]) for i in range(8)))


def _block(six: np.ndarray, filtered: np.ndarray, full: list) -> np.ndarray:
    """Signs of one block of (6, R) triples; rows needing the full expansion are appended to
    ``full`` (as (rows, arguments)) and left 0, for one vectorised pass over all blocks."""
    mag = np.abs(six)
    if mag.max() <= 2.0**_TOP and not ((mag < _WINDOW_LO) & (mag != 0)).any():
        # the whole block is inside the window as given: no scaling, no second filter
        w, rows, args = _adaptive(six)
        if rows.size:
            full.append((rows, args))
        return w
    out = np.zeros(six.shape[1], dtype=np.int8)
    k = _TOP - np.frexp(mag.max(axis=0))[1]
    scaled = np.ldexp(six, k[None, :])
    todo = np.ones(six.shape[1], dtype=bool)
    retry = np.nonzero(~filtered)[0]
    if retry.size:
        # the float filter on the scaled values: out of the window some of them were rounded
        # (by at most 2**-1075 each, being subnormal), which moves the determinant by less than
        # 2**-590 and the float evaluation by a few 2**-1074 more: the slack 2**-500 covers both
        sure, sign = _filter(scaled[:, retry])
        out[retry[sure]] = sign[sure]
        todo[retry[sure]] = False
    if not todo.any():
        return out
    window = ((six == 0) | (np.abs(scaled) >= _WINDOW_LO)).all(axis=0)
    w = np.nonzero(todo & window)[0]
    if w.size:
        out[w], rows, args = _adaptive(scaled[:, w])
        if rows.size:
            full.append((w[rows], args))
    x = np.nonzero(todo & ~window)[0]
    if x.size:
        # exactly 0 without arithmetic: two points coincide, or all three share x or y
        ax, ay, bx, by, cx, cy = six[:, x]
        ex, ey = (ax == bx, ax == cx, bx == cx), (ay == by, ay == cy, by == cy)
        zero = (ex[0] & ey[0]) | (ex[1] & ey[1]) | (ex[2] & ey[2]) | (ex[0] & ex[1]) | (ey[0] & ey[1])
        x = x[~zero]
        # the float filter again, on a cyclic rotation of the triple (same determinant) that
        # puts its smallest point last: then no difference is dominated by the big c, and a
        # determinant made of big x tiny products is no longer lost in cancelling big x big ones
        r = _rotate_smallest_last(six[:, x])
        k = _TOP - np.frexp(np.abs(r).max(axis=0))[1]
        sure, sign = _filter(np.ldexp(r, k[None, :]))
        out[x[sure]] = sign[sure]
        x = x[~sure]
        if x.size:
            out[x] = _split_exponents(six[:, x])
    return out


def _filter(scaled: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(sure, sign) of the float filter on (6, R) coordinates scaled to at most 2**_TOP."""
    ax, ay, bx, by, cx, cy = scaled
    left = (ax - cx) * (by - cy)
    right = (ay - cy) * (bx - cx)
    det = left - right
    return np.abs(det) > _CCW_A * (np.abs(left) + np.abs(right)) + 2.0**-500, np.sign(det).astype(np.int8)


def _rotate_smallest_last(six: np.ndarray) -> np.ndarray:
    """(a, b, c) -> the cyclic rotation with the point of smallest magnitude as c."""
    mag = np.abs(six).reshape(3, 2, -1).max(axis=1)
    small = np.argmin(mag, axis=0)  # 0: a, 1: b, 2: c
    rows = np.arange(6)
    order = np.stack([np.roll(rows, -2 * (s + 1)) for s in range(3)])  # s=2 is the identity
    return np.take_along_axis(six, order[small].T, axis=0)


def _adaptive(s: np.ndarray):
    """Shewchuk's orient2d stages A-C on (6, R) scaled coordinates inside the window; returns
    the signs, the rows left for stage D (the full expansion) and their arguments.

    First the short exact path: where the four subtraction tails are zero the differences are
    exact, and rounding is monotone, so ``fl(acx*bcy) > fl(acy*bcx)`` implies
    ``acx*bcy > acy*bcx``: the float determinant's sign is exact unless it is 0, when the two
    products rounded to the same float and the exact difference of their error terms decides.
    Only the other triples (a tail is nonzero) build the head expansion of stage B.
    """
    ax, ay, bx, by, cx, cy = s
    acx, bcx, acy, bcy = ax - cx, bx - cx, ay - cy, by - cy
    acx_t = _diff_tail(ax, cx, acx)
    bcx_t = _diff_tail(bx, cx, bcx)
    acy_t = _diff_tail(ay, cy, acy)
    bcy_t = _diff_tail(by, cy, bcy)
    left = acx * bcy
    right = acy * bcx
    det = left - right
    out = np.sign(det).astype(np.int8)
    # A: the float filter (decides what only failed before scaling)
    a_ok = np.abs(det) > _CCW_A * (np.abs(left) + np.abs(right))
    no_tail = (acx_t == 0) & (bcx_t == 0) & (acy_t == 0) & (bcy_t == 0)
    tie = np.nonzero(no_tail & (det == 0) & ~a_ok)[0]
    if tie.size:
        # left == right as floats: the determinant is exactly left_t - right_t
        out[tie] = np.sign(_product_tail(acx[tie], bcy[tie], left[tie]) - _product_tail(acy[tie], bcx[tie], right[tie]))
    r = np.nonzero(~(no_tail | a_ok))[0]
    if not r.size:
        return out, r, ()
    acx, bcx, acy, bcy = acx[r], bcx[r], acy[r], bcy[r]
    acx_t, bcx_t, acy_t, bcy_t = acx_t[r], bcx_t[r], acy_t[r], bcy_t[r]
    left, right = left[r], right[r]
    left_t = _product_tail(acx, bcy, left)
    right_t = _product_tail(acy, bcx, right)
    detsum = np.abs(left) + np.abs(right)
    # B: the head expansion left + left_t - right - right_t (exact products, inexact differences)
    b = _two_two_diff(left, left_t, right, right_t)
    est = b[0] + b[1] + b[2] + b[3]
    sub = np.sign(est).astype(np.int8)
    decided = np.abs(est) >= _CCW_B * detsum
    # C: first-order tail terms
    c = np.nonzero(~decided)[0]
    if c.size:
        e = est[c]
        bound = _CCW_C * detsum[c] + _RESULT * np.abs(e)
        e = e + ((acx[c] * bcy_t[c] + bcy[c] * acx_t[c]) - (acy[c] * bcx_t[c] + bcx[c] * acy_t[c]))
        ok = np.abs(e) >= bound
        sub[c[ok]] = np.sign(e[ok]).astype(np.int8)
        c = c[~ok]
    out[r] = sub
    d = r[c]
    return out, d, tuple(v[c] for v in (acx, acx_t, bcy, bcy_t, acy, acy_t, bcx, bcx_t))


def _product_tail(a, b, p):
    """The exact error of p = fl(a * b) (Dekker's Two_Product_Tail; exact inside the window)."""
    ahi, alo = _split(a)
    bhi, blo = _split(b)
    return alo * blo - (((p - ahi * bhi) - alo * bhi) - ahi * blo)


def _diff_tail(a, b, x):
    """The exact error of x = fl(a - b) (Two_Diff_Tail)."""
    bvirt = a - x
    avirt = x + bvirt
    return (a - avirt) + (bvirt - b)


def _two_two_diff(a1, a0, b1, b0):
    """Expansion (ascending components) of (a1 + a0) - (b1 + b0), Shewchuk's Two_Two_Diff."""
    i, x0 = two_sum(a0, -b0)
    j, r0 = two_sum(a1, i)
    i, x1 = two_sum(r0, -b1)
    x3, x2 = two_sum(j, i)
    return [x0, x1, x2, x3]


def _full(acx, acx_t, bcy, bcy_t, acy, acy_t, bcx, bcx_t) -> np.ndarray:
    terms = []
    for (u, v), sign in (((acx, acx_t), (bcy, bcy_t)), 1.0), (((acy, acy_t), (bcx, bcx_t)), -1.0):
        for x in u:
            for y in v:
                p, q = two_product(x, y)
                terms += [sign * p, sign * q]
    return expansion_sign(terms)


def _split_exponents(six: np.ndarray) -> np.ndarray:
    """The exponent-split path (see the module docstring) on (6, R) raw coordinates."""
    ax, ay, bx, by, cx, cy = six
    mant: list[np.ndarray] = []
    expo: list[np.ndarray] = []
    frac = {}
    for name, v in zip("ABCDEF", (ax, ay, bx, by, cx, cy)):
        frac[name] = np.frexp(v)
    # det = ax*by - ax*cy - cx*by - ay*bx + ay*cx + cy*bx
    for u, v, sign in (("A", "D", 1.0), ("A", "F", -1.0), ("E", "D", -1.0), ("B", "C", -1.0), ("B", "E", 1.0), ("F", "C", 1.0)):
        (mu, eu), (mv, ev) = frac[u], frac[v]
        p, q = two_product(mu, mv)  # |mu|, |mv| in [0.5, 1): exact
        for t in (p, q):
            m, e = np.frexp(sign * t)
            mant.append(m)
            expo.append(np.where(m == 0, _ZERO_EXP, e.astype(np.int64) + eu + ev))
    m = np.stack(mant, axis=1)
    x = np.stack(expo, axis=1)
    order = np.argsort(-x, axis=1, kind="stable")
    m = np.take_along_axis(m, order, axis=1)
    x = np.take_along_axis(x, order, axis=1)
    start = np.ones(x.shape, dtype=bool)
    start[:, 1:] = (x[:, :-1] - x[:, 1:]) > _GAP
    cluster = np.cumsum(start, axis=1) - 1
    top = np.minimum.accumulate(np.where(start, x, np.iinfo(np.int64).max), axis=1)
    shift = np.clip(x - top + _CLUSTER_TOP, -2000, 2000)  # zero terms are clipped; they stay 0
    values = np.ldexp(m, shift.astype(np.int32))
    out = np.zeros(x.shape[0], dtype=np.int8)
    last = np.where(m != 0, cluster, -1).max(axis=1)  # the last cluster holding a nonzero term
    todo = np.arange(x.shape[0])
    for c in range(x.shape[1]):
        todo = todo[last[todo] >= c]
        if not todo.size:
            break
        vals = np.where(cluster[todo] == c, values[todo], 0.0)
        sign = expansion_sign(list(vals.T))
        out[todo] = sign
        todo = todo[sign == 0]
        if not todo.size:
            break
    return out
