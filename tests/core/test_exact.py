"""The exact path at extreme exponents: subnormals, near the overflow threshold, and mixed."""

from fractions import Fraction

import numpy as np
from hypothesis import given, settings, strategies as st

from service.core.exact import exact_signs
from service.core.orientation import orientation_signs
from service.core.signs import triples


def oracle(points) -> list[int]:
    out = []
    for i, j, k in triples(len(points)):
        (ax, ay), (bx, by), (cx, cy) = (tuple(Fraction(float(v)) for v in points[x]) for x in (i, j, k))
        d = (ax - cx) * (by - cy) - (ay - cy) * (bx - cx)
        out.append((d > 0) - (d < 0))
    return out


def _scaled(mantissa: int, exponent: int) -> float:
    v = float(np.ldexp(float(mantissa), exponent))
    return v if np.isfinite(v) else float(np.copysign(np.finfo(float).max, mantissa))


small = st.integers(min_value=-7, max_value=7)
exponent = st.sampled_from([-1074, -1070, -1060, -1022, -1000, -700, -500, -430, -300, -60, 0, 60, 300, 480, 700, 960, 1000, 1015])


@st.composite
def grid_at_scales(draw, scales):
    # small-integer grids (many exact collinearities) with each point at its own power of two
    n = draw(st.integers(min_value=3, max_value=6))
    return [(_scaled(draw(small), e), _scaled(draw(small), e)) for e in (draw(scales) for _ in range(n))]


@settings(max_examples=400, deadline=None)
@given(grid_at_scales(exponent))
def test_mixed_power_of_two_grids_match_oracle(pts):
    assert orientation_signs(np.asarray(pts)).tolist() == oracle(pts)


@settings(max_examples=300, deadline=None)
@given(st.sampled_from([-1074, -1060, -1000, 900, 1000, 1015]), st.data())
def test_one_extreme_scale_grids_match_oracle(e, data):
    # the whole configuration at one extreme scale: subnormals or close to overflow
    pts = data.draw(grid_at_scales(st.just(e)))
    assert orientation_signs(np.asarray(pts)).tolist() == oracle(pts)


finite = st.floats(allow_nan=False, allow_infinity=False)


@settings(max_examples=400, deadline=None)
@given(st.lists(st.tuples(finite, finite), min_size=3, max_size=5))
def test_any_finite_doubles_match_oracle(pts):
    assert orientation_signs(np.asarray(pts)).tolist() == oracle(pts)


@settings(max_examples=300, deadline=None)
@given(
    st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)),
    st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)),
    st.floats(min_value=-3, max_value=3),
    st.integers(min_value=-3, max_value=3),
    st.sampled_from([-1074, -1040, -900, -400, 0, 400, 900, 1010]),
)
def test_nearly_collinear_at_extreme_scales_match_oracle(a, b, t, ulps, e):
    c = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
    c[1] = float(np.float64(c[1]) + ulps * np.spacing(np.float64(c[1])))
    pts = [[float(np.ldexp(v, e)) for v in p] for p in (a, b, c)]
    if not np.isfinite(pts).all():
        return
    assert orientation_signs(np.asarray(pts)).tolist() == oracle(pts)


def test_big_collinear_points_with_tiny_ones():
    # the heads cancel exactly; only the products of the tiny coordinates decide
    pts = [[1e300, 1e300], [2e300, 2e300], [1e-300, 3e-300], [3e-300, 1e-300], [0.0, 0.0], [5e-324, 1e-323]]
    assert orientation_signs(np.asarray(pts)).tolist() == oracle(pts)
    assert 0 in oracle(pts) and 1 in oracle(pts) and -1 in oracle(pts)


def test_every_path_on_many_triples():
    rng = np.random.default_rng(2)
    n = 3000
    m = rng.integers(-3, 4, size=(6, n)).astype(float)
    e = np.repeat(rng.choice([-1074, -1050, -600, 0, 600, 1000], size=(3, n)), 2, axis=0)  # one scale per point
    six = np.ldexp(m, e)
    six[np.isinf(six)] = 1.0
    want = [oracle([[six[0, r], six[1, r]], [six[2, r], six[3, r]], [six[4, r], six[5, r]]])[0] for r in range(n)]
    got = exact_signs(*six)
    assert got.tolist() == want
    assert want.count(0) > 50 and want.count(1) > 500 and want.count(-1) > 500
