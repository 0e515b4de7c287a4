"""Orientation signs of integer input are exact for every integer dtype, at its extremes (the
int64 minimum, uint64 beyond 2**63), for Python ints of any size and for floats mixed with
integers beyond 2**53: never rounded, never wrapped. Checked against Python-int and Fraction
determinants."""

from __future__ import annotations

from fractions import Fraction
from itertools import combinations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from service.core.errors import InvalidInput
from service.core.geometry.orientation import integer_signs, near_walls, orientation_signs


def oracle(points) -> list[int]:
    p = [[Fraction(v) for v in row] for row in points]
    out = []
    for i, j, k in _paper_triples(len(p)):
        (ax, ay), (bx, by), (cx, cy) = p[i], p[j], p[k]
        d = (ax - cx) * (by - cy) - (ay - cy) * (bx - cx)
        out.append((d > 0) - (d < 0))
    return out


def _paper_triples(n):
    from service.core.geometry.signs import triples

    return [tuple(t) for t in triples(n)]


I64 = st.one_of(st.sampled_from([-(2**63), -(2**63) + 1, 2**63 - 1, -1, 0, 1, 2**53 + 1, -(2**53) - 1]),
                st.integers(-(2**63), 2**63 - 1))
U64 = st.one_of(st.sampled_from([0, 1, 2**63 - 1, 2**63, 2**63 + 1, 2**64 - 1, 2**53 + 1]), st.integers(0, 2**64 - 1))


def configs(values, n_max=6):
    return st.integers(3, n_max).flatmap(lambda n: st.lists(st.lists(values, min_size=2, max_size=2), min_size=n, max_size=n))


def test_the_reported_cases():
    assert orientation_signs(np.array([[-(2**63), 0], [0, 0], [0, 1]], dtype=np.int64)).tolist() == [1]
    assert orientation_signs(np.array([[2**64 - 1, 0], [0, 0], [0, 1]], dtype=np.uint64)).tolist() == [-1]
    assert orientation_signs([[0, 0], [2**53 + 1, 2**53], [1, 1]]).tolist() == [1]


@settings(max_examples=300, deadline=None)
@given(configs(I64))
def test_int64_extremes(points):
    a = np.array(points, dtype=np.int64)
    assert orientation_signs(a).tolist() == oracle(points)
    assert integer_signs(a).tolist() == oracle(points)
    assert orientation_signs(points).tolist() == oracle(points)  # the list as given


@settings(max_examples=300, deadline=None)
@given(configs(U64))
def test_uint64_extremes(points):
    a = np.array(points, dtype=np.uint64)
    assert orientation_signs(a).tolist() == oracle(points)
    assert orientation_signs(points).tolist() == oracle(points)


@settings(max_examples=200, deadline=None)
@given(configs(st.integers(-(2**200), 2**200)))
def test_python_ints_of_any_size(points):
    assert orientation_signs(points).tolist() == oracle(points)


@settings(max_examples=200, deadline=None)
@given(configs(st.one_of(st.integers(-(2**70), 2**70), st.floats(-1e6, 1e6, allow_nan=False), st.sampled_from([0.5, 2**53 + 1]))))
def test_floats_mixed_with_big_integers_are_not_rounded(points):
    assert orientation_signs(points).tolist() == oracle(points)


@settings(max_examples=100, deadline=None)
@given(configs(st.sampled_from([np.int8, np.int16, np.int32, np.uint8, np.uint16, np.uint32])).flatmap(
    lambda rows: st.just(rows)))
def test_every_small_dtype_at_its_extremes(rows):
    for dtype in (np.int8, np.int16, np.int32, np.uint8, np.uint16, np.uint32):
        info = np.iinfo(dtype)
        picks = [[info.min if (i + j) % 2 else info.max for j in range(2)] for i in range(len(rows))]
        picks[0] = [info.min, info.min]
        assert orientation_signs(np.array(picks, dtype=dtype)).tolist() == oracle(picks)


def test_near_walls_keeps_exact_zeros_exact():
    pts = [[0, 0], [2**53 + 1, 2**53], [1, 1]]  # float64 rounds them onto one line
    assert near_walls(pts, 0.0).tolist() == [False]
    assert near_walls([[0, 0], [2**60, 2**60], [1, 1]], 0.0).tolist() == [True]


def test_non_numbers_are_refused():
    for bad in ([[np.True_, 2**70], [0, 0], [0, 1]], [["a", 0], [0, 0], [0, 1]], [[2**70, float("nan")], [0, 0], [0, 1]]):
        with pytest.raises(InvalidInput):
            orientation_signs(bad)
