"""Trajectories: labelled points moving linearly between frames, and every wall crossing, exactly.

Between frames k and k+1 every point moves linearly, p(s) = (1 - s) P_k + s P_{k+1} with
s in [0, 1], so every orientation determinant is a polynomial of degree <= 2 in s:

    d(s) = (1-s)^2 D00 + 2 s (1-s) M/2 + s^2 D11,  D00 = d(P_k), D11 = d(P_{k+1}),
    M = cross(u0, w1) + cross(u1, w0)  (u = p_i - p_k, w = p_j - p_k at either end).

Its coefficients are computed in integers from the exact float values (no rounding), and its
roots are handled exactly: a rational root is a ``Fraction``; an irrational one
(-c1 +- sqrt(D)) / (2 c2) is compared with others by exact equality tests and enclosures
refined with integer square roots, so no event is ever misplaced or misordered, however close to
a frame boundary or to another event it lies. Times are mapped affinely (t = t_k + s (t_{k+1} -
t_k), exact) and reported correctly rounded to the nearest float.

Vectorised filter: the Bernstein coefficients (D00, M/2, D11) bound d on [0, 1]: when D00 and D11
have one sign and M does not have the opposite one, d has that sign on all of [0, 1]. The signs
of D00, D11 are the frames' exact orientation signs, and M's sign is computed with a float filter
and an exact fallback; only the other (interval, triple) pairs are solved exactly. So a
quadratic that changes sign twice inside one interval (and returns) is never missed.

An event is a time where a triple's sign changes: a crossing (+ to - or - to +), or entering or
leaving a wall on which the triple stays for whole intervals (then ``before`` or ``after``
holds a 0). A root where the sign does not change (the triple touches a wall and goes back) is a
*touch*, reported apart. Events at exactly the same time are *simultaneous*.

>>> frames = [[[0, 0], [2, 0], [1, 1]], [[0, 0], [2, 0], [1, -3]]]   # p3 passes between p1, p2
>>> [(str(e.s), e.triple, e.before, e.after) for e in crossings(frames).events]
[('1/4', (0, 1, 2), 1, -1)]
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from fractions import Fraction
from functools import cmp_to_key

import numpy as np

from ..errors import InvalidInput
from ..geometry.orientation import orientation_signs
from ..geometry.signs import triples

__all__ = ["Root", "Event", "Crossings", "crossings", "mixed_signs"]

_EPS = 2.0**-53
# the computed M = (a - b) + (c - d) of four products of float differences is within
# 5.01 eps (|a| + |b| + |c| + |d|) of the exact value; 8 eps leaves a margin
_MIXED_BOUND = 8.0 * _EPS
_TINY = 2.0**-400
_KEY_BITS = 64


def _sgn(x) -> int:
    return (x > 0) - (x < 0)


class Root:
    """An exact root s of c0 + c1 s + c2 s^2 (integers): a Fraction, or (-c1 + sigma sqrt(D)) / (2 c2)."""

    __slots__ = ("c1", "c2", "disc", "sigma", "value", "_approx")

    def __init__(self, value: Fraction | None = None, c1: int = 0, c2: int = 0, disc: int = 0, sigma: int = 0):
        self.value, self.c1, self.c2, self.disc, self.sigma = value, c1, c2, disc, sigma
        self._approx = None

    @property
    def approx_key(self) -> int:
        """An integer within 2 of root * 2**64 (for sorting; ties are settled by :meth:`compare`)."""
        if self._approx is None:
            if self.value is not None:
                self._approx = (self.value.numerator << _KEY_BITS) // self.value.denominator
            else:
                r = math.isqrt(self.disc << (2 * _KEY_BITS))
                self._approx = (-self.c1 * (1 << _KEY_BITS) + self.sigma * r) // (2 * self.c2)
        return self._approx

    @property
    def rational(self) -> bool:
        return self.value is not None

    def enclosure(self, bits: int) -> tuple[Fraction, Fraction]:
        """lo <= root <= hi (lo == hi when rational), width about 2**-bits / |c2|."""
        if self.value is not None:
            return self.value, self.value
        a = math.isqrt(self.disc << (2 * bits))
        one = 1 << bits
        ends = [Fraction(-self.c1 * one + self.sigma * x, 2 * self.c2 * one) for x in (a, a + 1)]
        return (ends[0], ends[1]) if ends[0] <= ends[1] else (ends[1], ends[0])

    def _key(self):
        # root = p + q sqrt(disc): p and q^2 disc and sign(q) identify it among quadratic irrationals
        return Fraction(-self.c1, 2 * self.c2), Fraction(self.disc, 4 * self.c2 * self.c2), self.sigma * _sgn(self.c2)

    def compare(self, other: "Root") -> int:
        """-1, 0, 1: exactly."""
        if self.value is not None and other.value is not None:
            return _sgn(self.value - other.value)
        if self.value is None and other.value is None and self._key() == other._key():
            return 0
        bits = 64
        while True:  # the roots differ: the enclosures separate eventually
            lo1, hi1 = self.enclosure(bits)
            lo2, hi2 = other.enclosure(bits)
            if hi1 < lo2:
                return -1
            if hi2 < lo1:
                return 1
            bits *= 2

    def compare_fraction(self, f: Fraction) -> int:
        return self.compare(Root(Fraction(f)))

    def approx(self, t0: Fraction, dt: Fraction) -> float:
        """t0 + root * dt correctly rounded to the nearest float (dt > 0)."""
        if self.value is not None:
            return float(t0 + self.value * dt)
        bits = 64
        while True:  # an irrational number is never a rounding boundary: this terminates
            lo, hi = self.enclosure(bits)
            a, b = float(t0 + lo * dt), float(t0 + hi * dt)
            if a == b:
                return a
            bits *= 2

    def __float__(self) -> float:
        return self.approx(Fraction(0), Fraction(1))

    def __str__(self) -> str:
        if self.value is not None:
            return str(self.value)
        return f"({-self.c1} {'+' if self.sigma > 0 else '-'} sqrt({self.disc})) / {2 * self.c2}"


_ZERO = Root(Fraction(0))


@dataclass
class Event:
    """One change of one triple's sign: in interval ``frame`` at ``s`` (0 <= s < 1)."""

    frame: int
    s: Root
    triple: tuple[int, int, int]  # 0-based points
    position: int  # index in the sign vector
    before: int
    after: int
    t: float = 0.0
    middle: int | None = None  # 0-based point lying between the other two, None if two coincide
    simultaneous: bool = False


@dataclass
class Crossings:
    """``signs`` (T, C(n,3)) exact signs per frame; ``start`` the signs just after the first
    frame; ``events`` in time order; ``touches``: roots where a sign returns."""

    signs: np.ndarray
    start: np.ndarray
    events: list[Event] = field(default_factory=list)
    touches: list[Event] = field(default_factory=list)


def _scaled_ints(values) -> list[int]:
    """Integers X_i = x_i * 2**-E for one common E: exact images of floats."""
    parts = [math.frexp(v) for v in values]
    exps = [e - 53 for m, e in parts]
    low = min(e for (m, _), e in zip(parts, exps) if m != 0) if any(m != 0 for m, _ in parts) else 0
    return [int(m * (1 << 53)) << (e - low) if m != 0 else 0 for (m, _), e in zip(parts, exps)]


def mixed_signs(p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
    """(K, C(n,3)) exact signs of M = cross(u0, w1) + cross(u1, w0) between frames p0 and p1 (K, n, 2)."""
    n = p0.shape[1]
    x0, y0 = np.ascontiguousarray(p0[..., 0].T), np.ascontiguousarray(p0[..., 1].T)
    x1, y1 = np.ascontiguousarray(p1[..., 0].T), np.ascontiguousarray(p1[..., 1].T)
    tri = triples(n)
    out = np.empty((p0.shape[0], len(tri)), dtype=np.int8)
    with np.errstate(over="ignore", invalid="ignore", under="ignore"):
        for pos, (i, j, k) in enumerate(tri):
            a = (x0[i] - x0[k]) * (y1[j] - y1[k])
            b = (y0[i] - y0[k]) * (x1[j] - x1[k])
            c = (x1[i] - x1[k]) * (y0[j] - y0[k])
            d = (y1[i] - y1[k]) * (x0[j] - x0[k])
            m = (a - b) + (c - d)
            bound = (np.abs(a) + np.abs(b)) + (np.abs(c) + np.abs(d))
            sure = (np.abs(m) > _MIXED_BOUND * bound) & (bound > _TINY) & np.isfinite(bound)
            out[:, pos] = np.sign(m, where=sure, out=np.zeros(m.shape))
            for kk in np.nonzero(~sure)[0].tolist():
                _, mm, _ = _coefficients(p0[kk].tolist(), p1[kk].tolist(), (i, j, k))
                out[kk, pos] = _sgn(mm)
    return out


def _coefficients(q0, q1, tri: tuple[int, int, int]) -> tuple[int, int, int]:
    """(D00, M, D11) in integers (one common scale) for one triple between two frames (n x 2 lists)."""
    i, j, k = tri
    vals = (*q0[i], *q0[j], *q0[k], *q1[i], *q1[j], *q1[k])
    ax, ay, bx, by, cx, cy, ax1, ay1, bx1, by1, cx1, cy1 = _scaled_ints(vals)
    u0x, u0y, w0x, w0y = ax - cx, ay - cy, bx - cx, by - cy
    u1x, u1y, w1x, w1y = ax1 - cx1, ay1 - cy1, bx1 - cx1, by1 - cy1
    d00 = u0x * w0y - u0y * w0x
    d11 = u1x * w1y - u1y * w1x
    m = (u0x * w1y - u0y * w1x) + (u1x * w0y - u1y * w0x)
    return d00, m, d11


def _between01(num: int, den: int) -> bool:
    """0 < num / den < 1 for integers, den != 0."""
    if den < 0:
        num, den = -num, -den
    return 0 < num < den


def _analyse(d00: int, m: int, d11: int):
    """(zeros in (0, 1) as (root, left, right), sign just after 0, sign just before 1).

    Roots are located without comparing irrational numbers: with opposite signs at the ends,
    the one root inside is the one where d rises towards the sign at 1 (d'(root) = sigma
    sqrt(disc)); with equal nonzero signs there are two roots inside exactly when disc > 0, the
    vertex lies inside and the ends have the sign of c2; a zero end is a rational root factored out.
    """
    c0, c1, c2 = d00, m - 2 * d00, d00 - m + d11
    if c0 == 0 and c1 == 0 and c2 == 0:
        return [], 0, 0
    e0, e1 = _sgn(c0), _sgn(c0 + c1 + c2)
    after0 = e0 or _sgn(c1) or _sgn(c2)
    before1 = e1 or -_sgn(c1 + 2 * c2) or _sgn(c2)
    if c2 == 0:  # linear
        if c1 != 0 and _between01(-c0, c1):
            return [(Root(Fraction(-c0, c1)), -_sgn(c1), _sgn(c1))], after0, before1
        return [], after0, before1
    if e0 == 0 or e1 == 0:  # a root at an end: the other root is rational
        other = Fraction(-c1, c2) if e0 == 0 else Fraction(c0, c2)
        if not (0 < other < 1):  # includes a double root at the end (other = 0 or 1)
            return [], after0, before1
        slope = _sgn(2 * c2 * other + c1)
        return [(Root(other), -slope, slope)], after0, before1
    disc = c1 * c1 - 4 * c2 * c0
    if e0 != e1:
        sigma = e1
        return [(_root(c1, c2, disc, sigma), -sigma, sigma)], after0, before1
    if disc < 0 or e0 != _sgn(c2) or not _between01(-c1, 2 * c2):
        return [], after0, before1
    if disc == 0:
        return [(Root(Fraction(-c1, 2 * c2)), e0, e0)], after0, before1  # a double root: a touch
    lo, hi = (-1, 1) if c2 > 0 else (1, -1)  # the smaller root first
    return [(_root(c1, c2, disc, lo), -lo, lo), (_root(c1, c2, disc, hi), -hi, hi)], after0, before1


def _root(c1: int, c2: int, disc: int, sigma: int) -> Root:
    sq = math.isqrt(disc)
    if sq * sq == disc:
        return Root(Fraction(-c1 + sigma * sq, 2 * c2))
    return Root(None, c1, c2, disc, sigma)


def _middle(q0: np.ndarray, q1: np.ndarray, tri, s: Root) -> int | None:
    """The point of ``tri`` lying between the other two at the collinear moment s.

    Floats decide when the three points are well apart along the line (gaps above 1e-9 of the
    scale, far beyond the rounding of s and of the interpolation); otherwise exact rationals.
    """
    sf = s.approx_key / 2.0**_KEY_BITS
    pts = [[a + sf * (b - a) for a, b in zip(q0[v], q1[v])] for v in tri]
    xs, ys = [p[0] for p in pts], [p[1] for p in pts]
    sx, sy = max(xs) - min(xs), max(ys) - min(ys)
    coord = xs if sx >= sy else ys
    order = sorted(range(3), key=coord.__getitem__)
    scale = max(abs(c) for v in tri for c in (*q0[v], *q1[v])) + max(sx, sy)
    if min(coord[order[1]] - coord[order[0]], coord[order[2]] - coord[order[1]]) > 1e-9 * scale:
        return tri[order[1]]
    return _middle_exact(q0, q1, tri, s)


def _middle_exact(q0, q1, tri, s: Root) -> int | None:
    """Exactly: at a rational root directly; at an irrational one (where no two of the points can
    coincide, as their coordinate differences are linear in s) from enclosures refined until the
    order along the line is the same at both ends."""
    ends = [[(Fraction(a), Fraction(b) - Fraction(a)) for a, b in zip(q0[v], q1[v])] for v in tri]

    def order_at(x: Fraction):
        pts = [[a + x * d for a, d in e] for e in ends]
        sx = max(p[0] for p in pts) - min(p[0] for p in pts)
        sy = max(p[1] for p in pts) - min(p[1] for p in pts)
        axis = 0 if sx >= sy else 1
        order = sorted(range(3), key=lambda t: pts[t][axis])
        ties = pts[order[0]][axis] == pts[order[1]][axis] or pts[order[1]][axis] == pts[order[2]][axis]
        return order[1], ties

    if s.rational:
        mid, ties = order_at(s.value)
        return None if ties else tri[mid]
    bits = 96
    while True:
        lo, hi = s.enclosure(bits)
        (m1, t1), (m2, t2) = order_at(lo), order_at(hi)
        if m1 == m2 and not t1 and not t2:
            return tri[m1]
        bits *= 2


def crossings(frames, times=None) -> Crossings:
    """Every sign change of a trajectory (T, n, 2) under linear interpolation, in time order.

    ``times``: None (t = frame index + s) or T strictly increasing finite floats.
    """
    p = np.asarray(frames, dtype=np.float64)
    if p.ndim != 3 or p.shape[2] != 2 or p.shape[1] < 3 or p.shape[0] < 1:
        raise InvalidInput(f"frames must have shape (T, n, 2) with n >= 3; got {list(p.shape)}")
    n_frames = p.shape[0]
    if times is not None:
        tt = np.asarray(times, dtype=np.float64)
        if tt.shape != (n_frames,) or not np.isfinite(tt).all():
            raise InvalidInput(f"times must be {n_frames} finite numbers, one per frame")
        if n_frames > 1 and not (np.diff(tt) > 0).all():
            k = int(np.nonzero(~(np.diff(tt) > 0))[0][0])
            raise InvalidInput(f"times must be strictly increasing; times[{k + 1}] = {tt[k + 1]} <= times[{k}] = {tt[k]}")
        tf = [Fraction(float(v)) for v in tt]
    else:
        tf = None
    signs = orientation_signs(p)
    tri = triples(p.shape[1])
    out = Crossings(signs=signs, start=signs[0].copy())
    if n_frames == 1:
        return out
    s0, s1 = signs[:-1], signs[1:]
    mixed = mixed_signs(p[:-1], p[1:])
    cand = (s0 != s1) | (s0 == 0) | (s1 == 0) | (mixed == -s0)
    rows = p.tolist()  # Python floats for the exact integer arithmetic
    after0: dict[tuple[int, int], int] = {}
    before1: dict[tuple[int, int], int] = {}
    found: list[Event] = []
    for k, pos in zip(*(a.tolist() for a in np.nonzero(cand))):
        d00, m, d11 = _coefficients(rows[k], rows[k + 1], tri[pos])
        zeros, a0, b1 = _analyse(d00, m, d11)
        after0[k, pos], before1[k, pos] = a0, b1
        for root, left, right in zeros:
            found.append(Event(k, root, tri[pos], pos, left, right))
    # zeros at frames strictly inside the trajectory: the signs on either side meet there
    for k, pos in zip(*(a.tolist() for a in np.nonzero(signs[1:-1] == 0))):
        k += 1
        found.append(Event(k, _ZERO, tri[pos], pos, before1[k - 1, pos], after0[k, pos]))
    for pos in np.nonzero(signs[0] == 0)[0].tolist():
        out.start[pos] = after0[0, pos]
    found.sort(key=lambda e: (e.frame, e.s.approx_key, e.position))
    _settle_near_ties(found)
    for e in found:
        t0, dt = (tf[e.frame], tf[e.frame + 1] - tf[e.frame]) if tf is not None else (Fraction(e.frame), Fraction(1))
        e.t = e.s.approx(t0, dt)
        if e.before == e.after:
            if e.before != 0:
                out.touches.append(e)
            continue
        if e.before != 0 and e.after != 0:
            e.middle = _middle(rows[e.frame], rows[e.frame + 1], e.triple, e.s)
        out.events.append(e)
    for a, b in zip(out.events, out.events[1:]):
        if a.frame == b.frame and a.s.compare(b.s) == 0:
            a.simultaneous = b.simultaneous = True
    return out


def _settle_near_ties(events: list[Event]) -> None:
    """Exact order inside runs whose integer keys are within 4 of each other (same interval)."""
    i = 0
    while i < len(events):
        j = i + 1
        while j < len(events) and events[j].frame == events[i].frame and events[j].s.approx_key - events[j - 1].s.approx_key <= 4:
            j += 1
        if j - i > 1:
            events[i:j] = sorted(events[i:j], key=cmp_to_key(_order))
        i = j


def _order(a: Event, b: Event) -> int:
    if a.frame != b.frame:
        return -1 if a.frame < b.frame else 1
    c = a.s.compare(b.s)
    return c if c else (a.position > b.position) - (a.position < b.position)
