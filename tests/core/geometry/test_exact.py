"""The exact path at extreme exponents: subnormals, near the overflow threshold, and mixed."""

from fractions import Fraction

import numpy as np
from hypothesis import given, settings, strategies as st

from service.core.geometry.exact import exact_signs
from service.core.geometry.orientation import orientation_signs
from service.core.geometry.signs import triples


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


def _filter_undecided_with_zero_tails(six: np.ndarray) -> np.ndarray:
    """Which (6, R) triples the float filter leaves undecided while their 4 differences are exact."""
    exact_diffs = np.array([
        all(Fraction(float(p)) - Fraction(float(q)) == Fraction(float(p - q)) for p, q in ((a, c), (b, c), (d, e), (f, e)))
        for a, b, c, d, e, f in zip(six[0], six[2], six[4], six[1], six[5], six[3])
    ])
    left = (six[0] - six[4]) * (six[3] - six[5])
    right = (six[1] - six[5]) * (six[2] - six[4])
    undecided = ~(np.abs(left - right) > (3 + 16 * 2.0**-53) * 2.0**-53 * (np.abs(left) + np.abs(right)))
    return exact_diffs & undecided


def _six(triples_):
    return np.array([[ax, ay, bx, by, cx, cy] for (ax, ay), (bx, by), (cx, cy) in triples_], dtype=float).T


def test_zero_tail_short_path_signs():
    # exact differences (c at the origin, or on a power-of-two grid), products that round:
    # det != 0 in floats (the short path keeps its sign) and det == 0 in floats (a tie of the
    # rounded products: the error terms decide)
    u = 1 + 2.0**-52
    cases = [
        ((u, 1.0), (1.0, u), (0.0, 0.0)),          # float det 2^-51 (undecided), exact 2^-51 + 2^-104: +
        ((1.0, u), (u, 1.0), (0.0, 0.0)),          # the mirror: -
        ((u, 1.0), (1 + 2.0**-51, u), (0.0, 0.0)),  # both products round to 1 + 2^-51: float det 0, exact 2^-104: +
        ((1 + 2.0**-51, u), (u, 1.0), (0.0, 0.0)),  # the mirror: -
        ((2.0**27 + 1, 2.0**27), (2.0**27, 2.0**27 - 1), (0.0, 0.0)),  # (2^27+1)(2^27-1) - 2^54 = -1, float det 0
        ((2.0**27 + 3, 2.0**27 + 2), (2.0**27 + 2, 2.0**27 + 1), (2.0, 2.0)),  # the same shifted by an exact 2: -1
        ((3.0, 3.0 + 2.0**-50), (5.0, 5.0 + 2.0**-49), (1.0, 1.0)),  # float det 0, exactly collinear: 0
    ]
    six = _six(cases)
    assert _filter_undecided_with_zero_tails(six).all()  # every case takes the short exact path
    want = [oracle([p[0], p[1], p[2]])[0] for p in cases]
    assert exact_signs(*six).tolist() == want
    assert orientation_signs(np.array(cases)).ravel().tolist() == want
    assert want == [1, -1, 1, -1, -1, -1, 0]


@settings(max_examples=300, deadline=None)
@given(
    st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)),
    st.floats(min_value=-4, max_value=4),
    st.integers(min_value=-3, max_value=3),
    st.integers(min_value=-3, max_value=3),
    st.sampled_from([-1060, -500, 0, 500, 1000]),
)
def test_zero_tail_near_collinear_match_oracle(a, t, ux, uy, e):
    # c at the origin makes every difference exact: the short path or the tie decides
    b = [t * a[0], t * a[1]]
    b = [float(b[0] + ux * np.spacing(b[0])), float(b[1] + uy * np.spacing(b[1]))]
    pts = [[float(np.ldexp(v, e)) for v in p] for p in (a, b, (0.0, 0.0))]
    if not np.isfinite(pts).all():
        return
    assert orientation_signs(np.asarray(pts)).tolist() == oracle(pts)


def test_many_zero_tail_triples_at_once():
    rng = np.random.default_rng(5)
    n = 20000
    a = rng.normal(size=(n, 2))
    b = a * rng.choice([0.5, 2.0, 3.0, -1.0, 1 / 3, 0.1], size=(n, 1))
    b += rng.integers(-2, 3, size=(n, 2)) * np.spacing(b)
    c = np.zeros((n, 2))
    P = np.stack([a, b, c], axis=1)
    six = P.reshape(n, 6).T
    short = _filter_undecided_with_zero_tails(six[:, :2000])
    assert short.sum() > 500  # the short path is exercised
    want = [oracle(p)[0] for p in P[:2000].tolist()]
    got = orientation_signs(P)[:, 0]
    assert got[:2000].tolist() == want
    assert exact_signs(*six).tolist() == got.tolist()
    assert set(want) == {-1, 0, 1}
