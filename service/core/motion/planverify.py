"""Exact re-checks of motion plans (rational arithmetic only): the judge of every plan.

Along a segment on which one point moves, each orientation determinant is an affine function of
the segment's parameter, so its sign is constant on the closed segment exactly when it has the
same strict sign at both ends, and it vanishes exactly once when the signs at the ends differ.
:func:`verify_step` checks a step that way from its two end configurations, converted exactly
from floats to :class:`fractions.Fraction`; :func:`verify_plan` chains steps and checks fixed
points (bit for bit), clearance (compared squared, in rationals) and the target.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from ..errors import WitnessError
from ..geometry.orientation import orientation_signs
from ..geometry.signs import encode, triples

__all__ = ["verify_step", "verify_plan", "middle_exact"]


def _q(X) -> list[tuple[Fraction, Fraction]]:
    return [(Fraction(float(x)), Fraction(float(y))) for x, y in np.asarray(X, dtype=np.float64).tolist()]


def _det(a, b, c) -> Fraction:
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def _sgn(v) -> int:
    return (v > 0) - (v < 0)


def middle_exact(before, after, m: int, tri) -> int:
    """The point of ``tri`` between the other two where m's segment from ``before`` to ``after``
    crosses their line, exactly; -1 when it passes through one of them."""
    P, Q = _q(before), _q(after)
    u, v = [t for t in tri if t != m]
    d0, d1 = _det(P[m], P[u], P[v]), _det(Q[m], P[u], P[v])
    t = d0 / (d0 - d1)
    x = (P[m][0] + t * (Q[m][0] - P[m][0]), P[m][1] + t * (Q[m][1] - P[m][1]))
    du = (P[v][0] - P[u][0], P[v][1] - P[u][1])
    lam = ((x[0] - P[u][0]) * du[0] + (x[1] - P[u][1]) * du[1]) / (du[0] ** 2 + du[1] ** 2)
    if lam <= 0:
        return u if lam < 0 else -1
    return m if lam < 1 else (v if lam > 1 else -1)


def verify_step(before, after, triple=None) -> dict:
    """Exactly (rationals): ``after`` differs from ``before`` in one point only, moved along the
    segment between them; with ``triple`` (0-based) the determinant of exactly that triple
    changes sign exactly once on the segment and every other one keeps a constant nonzero sign;
    without it (a reposition) no sign changes. Returns ``moved``, ``t`` (where the wall is
    crossed, or None) and ``middle``; raises :class:`WitnessError` otherwise.

    >>> verify_step([[0, 0], [4, 0], [0, 3], [1, 1]], [[0, 0], [4, 0], [0, 3], [1, -1]], (0, 1, 3))
    {'moved': 3, 't': Fraction(1, 2), 'middle': 3}
    """
    P, Q = _q(before), _q(after)
    if len(P) != len(Q):
        raise WitnessError("a step keeps the number of points")
    moved = [i for i in range(len(P)) if P[i] != Q[i]]
    if len(moved) != 1:
        raise WitnessError(f"a step moves exactly one point; this one moves {len(moved)}")
    m = moved[0]
    want = None if triple is None else tuple(sorted(triple))
    t_cross = None
    for tri in triples(len(P)):
        d0, d1 = _det(*(P[i] for i in tri)), _det(*(Q[i] for i in tri))
        if d0 == 0 or d1 == 0:
            raise WitnessError(f"d{''.join(str(i + 1) for i in tri)} is zero at an end of the step")
        if tri == want:
            if m not in tri or _sgn(d0) == _sgn(d1):
                raise WitnessError(f"the planned wall d{''.join(str(i + 1) for i in tri)} is not crossed")
            # one point moves: d is linear on the segment, so it vanishes exactly once
            t_cross = d0 / (d0 - d1)
        elif _sgn(d0) != _sgn(d1):
            raise WitnessError(f"d{''.join(str(i + 1) for i in tri)} changes sign but is not the planned wall")
    if want is not None and t_cross is None:
        raise WitnessError(f"{want} is not a triple of {len(P)} points")
    middle = None if want is None else middle_exact(before, after, m, want)
    if middle == -1:
        raise WitnessError("the moving point passes through another point")
    return {"moved": m, "t": t_cross, "middle": middle}


def verify_plan(start, waypoints, crossings, fixed=(), targets=None, clearance=None) -> None:
    """Exactly: each waypoint is one verified step from the one before (``crossings[i]`` its
    wall or None), ``fixed`` points (0-based) equal the start bit for bit in every waypoint, the
    last configuration's code is in ``targets`` (when given), and with ``clearance`` every moved
    point keeps it (smallest height of each triangle through it >= clearance times the start's
    bounding-box diagonal, compared squared in rationals). Raises :class:`WitnessError`."""
    S = np.asarray(start, dtype=np.float64)
    prev = S
    P0 = _q(S)
    xs, ys = [p[0] for p in P0], [p[1] for p in P0]
    diag2 = (max(xs) - min(xs)) ** 2 + (max(ys) - min(ys)) ** 2
    if len(waypoints) != len(crossings):
        raise WitnessError("one crossing (or None) per waypoint")
    for i, (w, tri) in enumerate(zip(waypoints, crossings)):
        W = np.asarray(w, dtype=np.float64)
        for f in fixed:
            if W[f].tobytes() != S[f].tobytes():
                raise WitnessError(f"step {i}: fixed point p{f + 1} moved")
        m = verify_step(prev, W, tri)["moved"]
        if clearance is not None:
            Q = _q(W)
            c2 = Fraction(float(clearance)) ** 2 * diag2
            for tr in triples(len(Q)):
                if m not in tr:
                    continue
                a, b, c = (Q[j] for j in tr)
                side2 = max((x[0] - y[0]) ** 2 + (x[1] - y[1]) ** 2 for x, y in ((a, b), (a, c), (b, c)))
                if _det(a, b, c) ** 2 < c2 * side2:
                    raise WitnessError(f"step {i}: p{m + 1} is closer than the clearance to wall {tr}")
        prev = W
    if targets is not None:
        code = encode(orientation_signs(prev))
        if code not in set(int(t) for t in targets):
            raise WitnessError("the last configuration is not in the target")
