"""Trajectories: exact crossing times (hand-made cases with known times), ordering, simultaneity,
touches, walls held over intervals, and an exact oracle on random trajectories."""

from __future__ import annotations

from decimal import Decimal, getcontext
from fractions import Fraction

import numpy as np
import pytest

from service.core.errors import InvalidInput
from service.core.geometry.signs import triples
from service.core.perception.trajectory import Root, _coefficients, crossings, mixed_signs

P12 = [[0, 0], [2, 0]]


def _events(c):
    return [(e.frame, e.t, tuple(v + 1 for v in e.triple), e.before, e.after) for e in c.events]


def test_corner_over_an_edge_known_times():
    c = crossings([[[0, 0], [4, 0], [4, 3], [1, 2]], [[0, 0], [4, 0], [4, 3], [3, -2]]], [0.0, 2.0])
    assert _events(c) == [(0, float(Fraction(5, 11)), (1, 3, 4), 1, -1), (0, 1.0, (1, 2, 4), 1, -1)]
    assert [str(e.s) for e in c.events] == ["5/22", "1/2"]
    assert [e.middle for e in c.events] == [3, 3]  # p4 passes between the others


def test_a_wall_crossed_twice_between_two_frames():
    # d_123 = (2s-1)^2 - 1/4: + at both frames; a frame-sign filter alone would miss both
    c = crossings([[[-1, 1], [0.25, -1], [0, 0]], [[1, 1], [0.25, 1], [0, 0]]])
    assert _events(c) == [(0, 0.25, (1, 2, 3), 1, -1), (0, 0.75, (1, 2, 3), -1, 1)]
    assert c.signs.tolist() == [[1], [1]]


def test_irrational_crossing_times_are_correctly_rounded():
    # d_123 = (2s-1)^2 - 1/2: roots (1 -+ sqrt(1/2)) / 2, times 10 + s / 2
    c = crossings([[[-1, 1], [0.5, -1], [0, 0]], [[1, 1], [0.5, 1], [0, 0]]], [10.0, 10.5])
    getcontext().prec = 60
    half = Decimal(1) / 2
    want = [float(10 + (1 - half.sqrt()) / 2 * half), float(10 + (1 + half.sqrt()) / 2 * half)]
    assert [e.t for e in c.events] == want
    assert not c.events[0].s.rational and [e.before for e in c.events] == [1, -1]


def test_simultaneous_events_are_flagged_exactly():
    # the same irrational crossing in triples 123 and 456 (rotated, scaled by 2, moved): the same time
    a0, a1 = np.array([[-1, 1], [0.5, -1], [0, 0]]), np.array([[1, 1], [0.5, 1], [0, 0]])
    r = np.array([[0, -2], [2, 0]])
    f0 = np.concatenate([a0, a0 @ r.T + [20, 7]])
    f1 = np.concatenate([a1, a1 @ r.T + [20, 7]])
    c = crossings([f0, f1])
    by = {}
    for e in c.events:
        by.setdefault(tuple(v + 1 for v in e.triple), []).append(e)
    assert [e.t for e in by[1, 2, 3]] == [e.t for e in by[4, 5, 6]]
    assert all(e.simultaneous for e in by[1, 2, 3] + by[4, 5, 6])
    others = [e for e in c.events if tuple(v + 1 for v in e.triple) not in ((1, 2, 3), (4, 5, 6))]
    assert not any(e.simultaneous for e in others)
    times = [e.t for e in c.events]
    assert times == sorted(times) and len(times) == 16
    # four points on one line at once: p1, p2 translated so that 1 2 4 5 become collinear together
    line = crossings([[[0, 1], [1, 1], [5, 0], [6, 0]], [[0, -1], [1, -1], [5, 0], [6, 0]]])
    assert [(e.t, e.simultaneous) for e in line.events] == [(0.5, True)] * 4


def test_crossing_exactly_at_a_frame_and_a_touch():
    through = crossings([P12 + [[1, 1]], P12 + [[1, 0]], P12 + [[1, -1]]])
    assert _events(through) == [(1, 1.0, (1, 2, 3), 1, -1)]
    assert through.signs.tolist() == [[1], [0], [-1]]
    touch = crossings([P12 + [[1, 1]], P12 + [[1, 0]], P12 + [[1, 1]]])
    assert touch.events == [] and [(e.frame, e.t) for e in touch.touches] == [(1, 1.0)]
    # d_123 = -(s - 1/2)^2: a double root inside the interval, the sign stays -
    inside = crossings([[[1, -0.5], [1.5, -1], [0, 0]], [[1, 0.5], [2.5, 1], [0, 0]]])
    assert inside.events == [] and [(e.frame, e.t, e.before) for e in inside.touches] == [(0, 0.5, -1)]


def test_a_wall_held_for_a_whole_interval():
    c = crossings([P12 + [[1, 1]], P12 + [[1, 0]], P12 + [[3, 0]], P12 + [[3, -1]]], [0.0, 1.0, 2.5, 3.0])
    assert [(e.frame, e.t, e.before, e.after) for e in c.events] == [(1, 1.0, 1, 0), (2, 2.5, 0, -1)]


def test_first_frame_on_a_wall_starts_with_the_sign_just_after():
    c = crossings([P12 + [[1, 0]], P12 + [[1, 2]]])
    assert c.events == [] and c.start.tolist() == [1]


def test_bad_frames():
    with pytest.raises(InvalidInput, match=r"times must be strictly increasing; times\[2\] = 1.0 <= times\[1\] = 1.0"):
        crossings([P12 + [[1, 1]]] * 3, [0.0, 1.0, 1.0])
    with pytest.raises(InvalidInput, match="times must be 2 finite numbers"):
        crossings([P12 + [[1, 1]]] * 2, [0.0])
    with pytest.raises(InvalidInput, match=r"frames must have shape \(T, n, 2\)"):
        crossings([P12])


def test_mixed_signs_are_exact():
    rng = np.random.default_rng(2)
    p0 = rng.integers(-3, 4, (300, 5, 2)).astype(float) * 0.1  # many exact zeros and near-ties
    p1 = rng.integers(-3, 4, (300, 5, 2)).astype(float) * 0.1
    got = mixed_signs(p0, p1)
    tri = triples(5)
    for k in range(300):
        for t, tr in enumerate(tri):
            _, m, _ = _coefficients(p0[k], p1[k], tr)
            assert got[k, t] == (m > 0) - (m < 0)


def _exact_signs_at(p0, p1, s: Fraction) -> list[int]:
    q = [[Fraction(float(a)) + s * (Fraction(float(b)) - Fraction(float(a))) for a, b in zip(u, v)] for u, v in zip(p0, p1)]
    out = []
    for i, j, k in triples(len(q)):
        d = (q[i][0] - q[k][0]) * (q[j][1] - q[k][1]) - (q[i][1] - q[k][1]) * (q[j][0] - q[k][0])
        out.append((d > 0) - (d < 0))
    return out


def _between(a: Root, b: Root) -> Fraction:
    lo, hi = a.enclosure(200)[1], b.enclosure(200)[0]
    assert lo < hi
    return (lo + hi) / 2


@pytest.mark.parametrize("seed", range(8))
def test_random_trajectories_against_exact_signs_between_events(seed):
    """Between any two consecutive event times the exact signs of the interpolated points are
    the running sign vector (the start, with every earlier event applied)."""
    rng = np.random.default_rng(seed)
    frames = rng.integers(-4, 5, (7, 5, 2)).astype(float) * 0.5  # many exact walls at frames
    c = crossings(frames)
    assert len(c.events) > 5
    current = c.start.copy()
    for k in range(frames.shape[0] - 1):
        here = [e for e in c.events if e.frame == k]
        distinct: list[Root] = []
        for e in here:
            if not distinct or e.s.compare(distinct[-1]) != 0:
                distinct.append(e.s)
        ends = [Root(Fraction(0))] + distinct + [Root(Fraction(1))]
        applied = 0
        for lo, hi in zip(ends, ends[1:]):
            while applied < len(here) and here[applied].s.compare(lo) <= 0:
                current[here[applied].position] = here[applied].after
                applied += 1
            if lo.compare(hi) == 0:
                continue  # an event exactly at the frame (s = 0)
            probe = _between(lo, hi)
            assert _exact_signs_at(frames[k], frames[k + 1], probe) == current.tolist()
        assert applied == len(here)
    last = c.signs[-1]
    assert all(current[t] == last[t] for t in range(last.size) if last[t] != 0)


def test_a_low_frame_rate_gives_the_same_events():
    rng = np.random.default_rng(9)
    start = rng.integers(-50, 50, (6, 2)) * 10
    step = rng.integers(-50, 50, (6, 2))
    fine = np.stack([start + k * step for k in range(11)]).astype(float)  # exact: integers
    coarse = fine[[0, 10]]
    a = crossings(fine, np.arange(11.0))
    b = crossings(coarse, [0.0, 10.0])
    assert len(a.events) >= 3
    assert [(e.t, e.triple, e.before, e.after) for e in a.events] == [(e.t, e.triple, e.before, e.after) for e in b.events]
