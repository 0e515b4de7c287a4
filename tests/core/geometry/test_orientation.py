from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from service.core.errors import InvalidInput
from service.core.geometry.orientation import (
    coincident_pairs,
    integer_signs,
    near_walls,
    orientation_signs,
)
from service.core.geometry.signs import triples


def exact_oracle(points):
    """Fraction arithmetic on the floats as given: the definition of the exact sign."""
    n = len(points)
    out = []
    for i, j, k in triples(n):
        (ax, ay), (bx, by), (cx, cy) = (tuple(Fraction(float(v)) for v in points[x]) for x in (i, j, k))
        d = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
        out.append((d > 0) - (d < 0))
    return out


coords = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(coords, coords), min_size=3, max_size=7))
def test_random_floats_match_exact_oracle(pts):
    assert orientation_signs(np.asarray(pts)).tolist() == exact_oracle(pts)


@settings(max_examples=300, deadline=None)
@given(
    st.tuples(coords, coords),
    st.tuples(coords, coords),
    st.floats(min_value=-3, max_value=3, allow_nan=False),
    st.integers(min_value=-4, max_value=4),
)
def test_nearly_collinear_floats_match_exact_oracle(a, b, t, ulps):
    # a point on the line a-b up to float rounding, nudged by a few ulps: the float filter
    # cannot decide these and the exact fallback must
    c = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
    c[1] = float(np.float64(c[1]) + ulps * np.spacing(np.float64(c[1])))
    pts = [a, b, tuple(c)]
    assert orientation_signs(np.asarray(pts)).tolist() == exact_oracle(pts)


def test_classic_float_failures_are_exact():
    # naive float determinants give the wrong sign / zero on these (Kettner et al. style)
    pts = [[0.5, 0.5], [12.0, 12.0], [24.0, 24.0]]
    for dx in range(-5, 6):
        p = np.asarray(pts)
        p[0, 0] = np.nextafter(0.5, 1) if dx > 0 else np.nextafter(0.5, 0) if dx < 0 else 0.5
        assert orientation_signs(p).tolist() == exact_oracle(p.tolist())


def test_vectorised_equals_one_by_one():
    rng = np.random.default_rng(3)
    P = rng.normal(size=(200, 6, 2))
    P[::7, 2] = P[::7, 0] + 0.5 * (P[::7, 1] - P[::7, 0])  # near-walls in the batch
    batch = orientation_signs(P)
    assert batch.shape == (200, 20)
    for b in range(200):
        assert batch[b].tolist() == exact_oracle(P[b].tolist())


def test_integers_exact_in_int64_and_beyond():
    p = np.asarray([[0, 0], [2**29, 1], [2**30 - 1, 2]])
    assert integer_signs(p).tolist() == exact_oracle(p.tolist())
    big = np.asarray([[0, 0], [2**40, 1], [2**41, 2]], dtype=object)
    assert integer_signs(big).tolist() == [0]
    assert orientation_signs(np.asarray([[0, 0], [3, 3], [-7, -7]])).tolist() == [0]


def test_tiny_and_huge_values_fall_back_to_exact():
    tiny = np.asarray([[0.0, 0.0], [1e-300, 1e-300], [2e-300, 2.0000000000000001e-300]])
    assert orientation_signs(tiny).tolist() == exact_oracle(tiny.tolist())
    huge = np.asarray([[0.0, 0.0], [1e300, 1e300], [-1e300, 1e300]])
    assert orientation_signs(huge).tolist() == exact_oracle(huge.tolist()) == [1]


@pytest.mark.parametrize("bad", [[[0, 0], [1, np.nan], [2, 2]], [[0, 0], [1, np.inf], [2, 2]]])
def test_non_finite_rejected(bad):
    with pytest.raises(InvalidInput, match="finite"):
        orientation_signs(np.asarray(bad, dtype=float))


@pytest.mark.parametrize("shape", [(3,), (2, 2), (3, 3)])
def test_bad_shapes_rejected(shape):
    with pytest.raises(InvalidInput):
        orientation_signs(np.zeros(shape))


def test_coincident_pairs():
    assert coincident_pairs([[0, 0], [1, 1], [0, 0], [1, 1], [0, 0]]) == [(0, 2), (0, 4), (2, 4), (1, 3)]
    assert coincident_pairs([[0, 0], [1, 0], [0, 1]]) == []


def test_near_walls_by_distance():
    pts = np.asarray([[0.0, 0.0], [10.0, 0.0], [5.0, 0.01], [5.0, 5.0]])
    near = near_walls(pts, 0.02)
    assert near.tolist() == [True, False, False, False]  # only p3 close to line p1p2
    assert near_walls(pts, 0.0).tolist() == [False, False, False, False]
    with pytest.raises(InvalidInput):
        near_walls(pts, -1.0)


def test_vectorised_exact_fallback_matches_fraction_on_hard_cases():
    # many triples that the float filter cannot decide: exactly or nearly collinear, at mixed
    # scales, with zeros among them; plus extreme magnitudes that take the rational path
    rng = np.random.default_rng(5)
    N = 4000
    a = rng.normal(size=(N, 2)) * 10.0 ** rng.integers(-8, 9, size=(N, 1))
    b = a + rng.normal(size=(N, 2)) * 10.0 ** rng.integers(-8, 9, size=(N, 1))
    lam = rng.choice([0.5, 0.25, 2.0, -1.0, 3.0, 0.1], size=(N, 1))
    c = a + lam * (b - a)
    c[:, 1] += rng.integers(-2, 3, size=N) * np.spacing(c[:, 1])
    P = np.stack([a, b, c], axis=1)
    P[:50] *= 1e-250  # below 2**-200: rational fallback
    P[50:100] *= 1e250
    got = orientation_signs(P)[:, 0]
    want = np.asarray([exact_oracle(P[r].tolist())[0] for r in range(N)])
    assert (got == want).all()
    assert (want == 0).sum() > 100 and (want != 0).sum() > 100
