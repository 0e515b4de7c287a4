"""m = 6, 7 subset codes against a brute-force oracle (orientation_signs of each configuration)."""

from __future__ import annotations

from math import comb

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from service.core.errors import InvalidInput
from service.core.mesh.distribution import vertex_signs
from service.core.mesh.subsets import enumerate_subsets, sample_subsets, subset_codes, wilson_interval
from service.core.geometry.orientation import orientation_signs
from service.core.strata.relabel import sn_label_search
from service.core.geometry.signs import encode_many
from service.core.strata.symmetry import sn_label_codes


@pytest.mark.parametrize("n_free, k", [(6, 1), (7, 2), (8, 3)])
def test_enumeration_is_every_subset_in_order(n_free, k):
    from itertools import combinations

    rows = enumerate_subsets(n_free, k)
    assert rows.tolist() == [list(c) for c in combinations(range(n_free), k)]
    assert enumerate_subsets(n_free, k, 2, 5).tolist() == rows[2:5].tolist()


def test_sampling_is_reproducible_and_proper():
    a, b = sample_subsets(30, 3, 5000, seed=7), sample_subsets(30, 3, 5000, seed=7)
    assert (a == b).all() and not (a == sample_subsets(30, 3, 5000, seed=8)).all()
    assert (np.diff(a, axis=1) > 0).all() and a.min() >= 0 and a.max() < 30
    # every one of the C(30, 3) subsets about equally likely: a chi-square-free check on first members
    assert abs(np.mean(a[:, 0]) - np.mean(np.sort(np.random.default_rng(0).choice(30, (5000, 3), replace=True), 1)[:, 0])) < 5
    with pytest.raises(InvalidInput):
        sample_subsets(2, 3, 10)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.sampled_from([2, 3]), st.booleans())
def test_subset_codes_match_the_oracle(seed, k, on_lines):
    rng = np.random.default_rng(seed)
    pts = np.round(rng.uniform(-8, 8, size=(14, 2))) / 2 if on_lines else rng.uniform(-1, 1, size=(14, 2))
    corners = [0, 1, 2, 3]
    if len({tuple(p) for p in pts.tolist()}) < len(pts):
        return
    vs = vertex_signs(pts, corners, 0.0)
    sub = enumerate_subsets(vs.others.size, k)
    codes, near = subset_codes(pts, vs, sub)
    configs = np.concatenate([np.broadcast_to(pts[corners], (sub.shape[0], 4, 2)), pts[vs.others[sub]]], axis=1)
    want = orientation_signs(configs)
    assert near.tolist() == (want == 0).any(axis=1).tolist()
    assert (codes[~near] == encode_many(want[~near])).all()


def test_tolerance_puts_near_triples_of_free_vertices_on_walls():
    pts = np.array([[0, 0], [4, 0], [4, 4], [0, 4], [1, 0.5], [2, 1.001], [3, 2.5]], dtype=float)
    vs = vertex_signs(pts, [0, 1, 2, 3], 0.0)
    sub = np.array([[0, 1], [0, 2]])
    assert subset_codes(pts, vs, sub)[1].tolist() == [False, False]
    vs = vertex_signs(pts, [0, 1, 2, 3], 0.01)  # (0, 0), (1, 0.5), (2, 1.001): 1e-3 off the line, about
    assert subset_codes(pts, vs, sub)[1].tolist() == [True, False]


@pytest.mark.parametrize("n", [4, 5, 6, 7])
def test_pruned_search_equals_all_relabellings(n):
    rng = np.random.default_rng(n)
    s = orientation_signs(rng.normal(size=(200 if n < 7 else 40, n, 2)))
    assert (sn_label_search(s, n) == sn_label_codes(s, n)).all()


def test_wilson_interval():
    iv = wilson_interval(np.array([0, 10, 100]), 100)
    assert iv[0, 0] == 0.0 and iv[2, 1] == 1.0 and iv[1, 0] < 0.1 < iv[1, 1]
    assert comb(625, 2) == 195_000


def test_labels_from_the_sub_configurations_equal_the_search():
    from service.core.mesh.distribution import zone_table
    from service.core.strata.relabel import sn_label_by_sublabels
    from service.core.build.stratify import build_stratification

    labels, table = zone_table(build_stratification(6), "sn")
    rng = np.random.default_rng(11)
    pts = np.concatenate([rng.normal(size=(150, 7, 2)), np.round(rng.uniform(0, 4, size=(150, 7, 2)) * 2) / 2])
    s = orientation_signs(pts)
    s = s[~(s == 0).any(axis=1)]
    assert (sn_label_by_sublabels(s, 7, lambda c: labels[table[c]]) == sn_label_codes(s, 7)).all()
