"""Cells of one moving point: where point p can go while the other points stand still.

With every point but p fixed, the sign of each triple (p, u, v) is that of an affine function of
p's position, d = A x + B y + C, whose zero set is the line through p_u and p_v. The signs of the
triples containing p are therefore those of the cell of the arrangement of lines through pairs of
the other points that p lies in; a cell is an open convex polygon (clipped here to a box).

This module finds such cells and picks points in them: :func:`pick` clips the cell with the
wanted signs from the box (floats, to find a candidate), chooses a point that keeps at least a
required distance from every wall through p (the smallest height of each triangle p p_u p_v,
relative to a length scale), snaps it to a short dyadic coordinate (an exact float) and leaves
the exact check of its signs to the caller. :func:`cell_exists` decides exactly (rationals)
whether a cell with given signs exists, and :func:`infeasible_core` names three (or fewer) of
its half-planes that cannot hold together (Helly's theorem in the plane).

>>> X = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 3.0]])
>>> incident(4, 3)
((1, 0, 1), (2, 0, 2), (3, 1, 2))
>>> cell_exists(X, 3, [1, 1, 1], None)      # p4 left of p1p2, of p1p3 and of p2p3
True
>>> cell_exists(X, 3, [-1, 1, -1], None)    # right of p1p2 and of p2p3 yet left of p1p3
False
"""

from __future__ import annotations

from fractions import Fraction
from functools import lru_cache
from itertools import combinations
import math
from math import floor, log2

import numpy as np

from ..geometry.signs import triples

__all__ = ["incident", "coefficients", "clip", "pick", "heights", "cell_exists", "infeasible_core", "far_box"]

_SNAP_STEPS = 2.0 ** -np.array([3, 5, 7, 9, 11, 14, 18, 24, 30, 40], dtype=np.float64)
_GRID = 7


@lru_cache(maxsize=None)
def incident(n: int, p: int) -> tuple[tuple[int, int, int], ...]:
    """(position, u, v) of every triple containing p, with (p, u, v) a cyclic rotation of the
    sorted triple (so d(p, u, v) is that triple's determinant)."""
    out = []
    for pos, (i, j, k) in enumerate(triples(n)):
        if p == i:
            out.append((pos, j, k))
        elif p == j:
            out.append((pos, k, i))
        elif p == k:
            out.append((pos, i, j))
    return tuple(out)


def coefficients(X, p: int):
    """(U, V, A, B, C) as float arrays: d(p=(x, y), u, v) = A x + B y + C for each incident triple."""
    inc = incident(len(X), p)
    us = [u for _, u, _ in inc]
    vs = [v for _, _, v in inc]
    U, V = X[us], X[vs]
    A = U[:, 1] - V[:, 1]
    B = V[:, 0] - U[:, 0]
    C = U[:, 0] * V[:, 1] - V[:, 0] * U[:, 1]
    return U, V, A, B, C


def clip(poly: list, a, b, c, s) -> list:
    """The part of a convex polygon where s (a x + b y + c) > 0 (floats or Fractions)."""
    out = []
    m = len(poly)
    for i in range(m):
        P, Q = poly[i], poly[(i + 1) % m]
        fp = s * (a * P[0] + b * P[1] + c)
        fq = s * (a * Q[0] + b * Q[1] + c)
        if fp > 0:
            out.append(P)
        if (fp > 0) != (fq > 0) and fp != fq:
            t = fp / (fp - fq)
            out.append((P[0] + t * (Q[0] - P[0]), P[1] + t * (Q[1] - P[1])))
    return out


def _box_poly(box) -> list:
    x0, y0, x1, y1 = box
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]


def heights(Y: np.ndarray, U, V, A, B, C) -> tuple[np.ndarray, np.ndarray]:
    """(D, h) for candidate positions Y (m, 2): determinants (m, L) and the smallest height of
    each triangle (p, u, v), i.e. |d| over its longest side (m, L)."""
    D = Y[:, 0:1] * A + Y[:, 1:2] * B + C
    y = (Y[:, 0] + 1j * Y[:, 1])[:, None]
    u, v = U[:, 0] + 1j * U[:, 1], V[:, 0] + 1j * V[:, 1]
    side = np.maximum(np.maximum(np.abs(u - v), np.abs(y - u)), np.abs(y - v))
    return D, np.abs(D) / side  # side > 0: the points are distinct


_G = (np.arange(1, _GRID + 1) / (_GRID + 1.0))
_GRID_UNIT = np.stack(np.meshgrid(_G, _G), axis=-1).reshape(-1, 2)
_LAM = np.array([0.25, 0.5, 0.75, 0.9])[:, None, None]


def _candidates(poly: np.ndarray, cur, extra=None) -> np.ndarray:
    """Candidate points of a convex polygon: its centroid, points towards its vertices and
    edge midpoints, a grid over its bounding box, towards ``cur``'s nearest vertex, ``extra``."""
    nxt = np.concatenate([poly[1:], poly[:1]])
    x, y, xn, yn = poly[:, 0], poly[:, 1], nxt[:, 0], nxt[:, 1]
    cross = x * yn - xn * y
    area = cross.sum() / 2.0
    if abs(area) > 0:
        cen = np.array([((x + xn) * cross).sum(), ((y + yn) * cross).sum()]) / (6.0 * area)
    else:
        cen = poly.mean(axis=0)
    ref = np.concatenate([poly, (poly + nxt) / 2.0])
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    near = poly[np.argmin((poly[:, 0] - cur[0]) ** 2 + (poly[:, 1] - cur[1]) ** 2)]
    out = [cen[None], (cen + _LAM * (ref - cen)).reshape(-1, 2), lo + _GRID_UNIT * (hi - lo),
           near + _LAM[:, 0] * (cen - near)]
    if extra is not None:
        out.append(extra)
    return np.concatenate(out)


def pick(X, p: int, want, box, scale: float, required: float, goal: float | None, check):
    """A dyadic position y for point p with the signs ``want`` (+1/-1 per :func:`incident`
    triple), inside ``box`` (x0, y0, x1, y1), every incident height >= required * scale;
    or None when the float search finds none.

    Among the candidates it maximises min(smallest height, goal * scale) and then prefers the
    one nearest p's current position; ``goal=None`` maximises the smallest height (a centre).
    ``check(y)`` is the caller's exact test of a snapped candidate.
    """
    U, V, A, B, C = coefficients(X, p)
    s = np.asarray(want, dtype=np.float64)
    poly = _box_poly(box)
    for a, b, c, sg in zip(A.tolist(), B.tolist(), C.tolist(), s.tolist()):
        poly = clip(poly, a, b, c, sg)
        if len(poly) < 3:
            return None
    P = np.asarray(poly, dtype=np.float64)
    cur = X[p]
    # just across the wall being crossed from cur (when exactly one sign differs)
    D0 = A * cur[0] + B * cur[1] + C
    flip = np.nonzero(np.sign(D0) != s)[0]
    extra = None
    if flip.size == 1 and goal is not None:
        f = int(flip[0])
        nrm = np.array([A[f], B[f]])
        nn = float(nrm @ nrm)
        foot = cur - (D0[f] / nn) * nrm
        extra = foot + (s[f] * goal * scale / np.sqrt(nn)) * np.array([[1.5], [3.0]]) * nrm
    Y = _candidates(P, cur, extra)
    lo, hi = np.array(box[:2]), np.array(box[2:])
    D, h = heights(Y, U, V, A, B, C)
    hmin = h.min(axis=1)
    ok = (D * s > 0).all(axis=1) & (hmin >= required * scale) & ((Y >= lo) & (Y <= hi)).all(axis=1)
    if not ok.any():
        return None
    Y, hmin = Y[ok], hmin[ok]
    primary = hmin if goal is None else np.minimum(hmin, goal * scale)
    dist = np.hypot(Y[:, 0] - cur[0], Y[:, 1] - cur[1])
    order = np.lexsort((dist, -primary))
    steps = (2.0 ** floor(log2(scale))) * _SNAP_STEPS[:, None]
    for idx in order[:4].tolist():
        y0 = Y[idx]
        snapped = np.concatenate([np.round(y0 / steps) * steps, y0[None]])
        Ds, hs = heights(snapped, U, V, A, B, C)
        good = (Ds * s > 0).all(axis=1) & (hs.min(axis=1) >= required * scale)
        good &= ((snapped >= lo) & (snapped <= hi)).all(axis=1)
        for j in np.nonzero(good)[0].tolist()[:3]:
            if check(snapped[j]):
                return snapped[j]
    return None


def _exact_halfplanes(X, p: int):
    """(a, b, c) in Fractions for each incident triple: d = a x + b y + c exactly."""
    out = []
    for _, u, v in incident(len(X), p):
        xu, yu, xv, yv = (Fraction(float(t)) for t in (X[u][0], X[u][1], X[v][0], X[v][1]))
        out.append((yu - yv, xv - xu, xu * yv - xv * yu))
    return out


def _far_box(X):
    """A rational box containing every vertex of the arrangement of lines through pairs of
    points of X (and X itself) well inside: every open cell meets it."""
    X = np.asarray(X, dtype=np.float64)
    return _far_box_of(X.tobytes(), X.shape[0])


@lru_cache(maxsize=64)
def _far_box_of(raw: bytes, n: int):
    """The box of :func:`_far_box`: every vertex is N / D in Python integers (the points scaled
    by their common power-of-two denominator), rounded to floats correctly by ``N / D`` and
    then outwards; the margin is the extent plus one, rounded up."""
    X = np.frombuffer(raw, dtype=np.float64).reshape(n, 2)
    ratios = [float(t).as_integer_ratio() for t in X.reshape(-1).tolist()]
    L = max(d for _, d in ratios)  # powers of two: every coordinate is an integer over L
    ints = [m * (L // d) for m, d in ratios]
    pts = list(zip(ints[0::2], ints[1::2]))
    lines = [(a[1] - b[1], b[0] - a[0], a[0] * b[1] - b[0] * a[1]) for a, b in combinations(pts, 2) if a != b]
    xs = [float(x) for x in X[:, 0].tolist()]
    ys = [float(y) for y in X[:, 1].tolist()]
    for (a1, b1, c1), (a2, b2, c2) in combinations(lines, 2):
        det = a1 * b2 - a2 * b1
        if det != 0:  # the vertex (b1 c2 - b2 c1, c1 a2 - c2 a1) / (det L), correctly rounded
            xs.append((b1 * c2 - b2 * c1) / (det * L))
            ys.append((c1 * a2 - c2 * a1) / (det * L))
    down, up = -math.inf, math.inf
    x0, x1 = math.nextafter(min(xs), down), math.nextafter(max(xs), up)
    y0, y1 = math.nextafter(min(ys), down), math.nextafter(max(ys), up)
    r = math.nextafter(math.nextafter(max(x1 - x0, y1 - y0), up) + 1.0, up)
    box = (math.nextafter(x0 - r, down), math.nextafter(y0 - r, down),
           math.nextafter(x1 + r, up), math.nextafter(y1 + r, up))
    return tuple(Fraction(v) for v in box)


def _area(poly) -> float:
    return abs(sum(float(a[0]) * float(b[1]) - float(b[0]) * float(a[1])
                   for a, b in zip(poly, poly[1:] + poly[:1]))) / 2.0


def cell_exists(X, p: int, want, box, among=None) -> bool:
    """Exactly: is there a position of p (in ``box``, or anywhere when None) with the signs
    ``want`` on its incident triples (restricted to the indices ``among`` when given)?

    Floats decide when the clipped cell is clearly not thin; rationals decide the rest."""
    X = np.asarray(X, dtype=np.float64)
    idx = list(range(len(incident(len(X), p)))) if among is None else list(among)
    qbox = tuple(Fraction(float(t)) for t in box) if box is not None else _far_box(X)
    fbox = tuple(float(t) for t in qbox)
    U, V, A, B, C = coefficients(X, p)
    poly = _box_poly(fbox)
    for i in idx:
        poly = clip(poly, float(A[i]), float(B[i]), float(C[i]), int(want[i]))
        if len(poly) < 3:
            break
    else:
        if _area(poly) > 1e-6 * (fbox[2] - fbox[0]) * (fbox[3] - fbox[1]):
            return True
    hp = _exact_halfplanes(X, p)
    poly = _box_poly(qbox)
    for i in idx:
        a, bb, c = hp[i]
        poly = clip(poly, a, bb, c, int(want[i]))
        if len(poly) < 3:
            return False
    return True


def infeasible_core(X, p: int, want, among=None) -> tuple[int, ...]:
    """The smallest set (<= 3, by Helly's theorem) of incident-triple indices (from ``among``, or
    all) whose signs in ``want`` no position of p satisfies together (anywhere in the plane)."""
    X = np.asarray(X)
    idx = list(range(len(incident(len(X), p)))) if among is None else list(among)
    for size in (1, 2, 3):
        for sub in combinations(idx, size):
            if not cell_exists(X, p, want, None, among=sub):
                return sub
    return tuple(idx)


def far_box(X) -> tuple[float, float, float, float]:
    """:func:`_far_box` in floats (outward-rounded): a box every cell of the arrangement meets."""
    x0, y0, x1, y1 = _far_box(X)
    return (float(x0) - 1.0, float(y0) - 1.0, float(x1) + 1.0, float(y1) + 1.0)
