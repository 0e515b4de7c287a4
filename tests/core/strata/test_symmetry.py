import numpy as np
from hypothesis import given, settings, strategies as st

from service.core.strata.enumerate import enumerate_strata
from service.core.geometry.orientation import orientation_signs
from service.core.geometry.signs import decode_many, encode, encode_many
from service.core.strata.symmetry import act, compose, inverse, sn_label, sn_label_codes

coord = st.integers(min_value=-1000, max_value=1000)


@st.composite
def config_and_perm(draw):
    n = draw(st.integers(min_value=3, max_value=7))
    pts = np.asarray(draw(st.lists(st.tuples(coord, coord), min_size=n, max_size=n)))
    perm = draw(st.permutations(range(n)))
    return pts, tuple(perm)


@settings(max_examples=300, deadline=None)
@given(config_and_perm())
def test_relabelling_acts_as_predicted(case):
    pts, g = case
    assert orientation_signs(pts[list(g)]).tolist() == act(g, orientation_signs(pts)).tolist()


@settings(max_examples=200, deadline=None)
@given(config_and_perm(), st.data())
def test_composition_and_inverse(case, data):
    pts, g = case
    h = tuple(data.draw(st.permutations(range(len(g)))))
    s = orientation_signs(pts)
    assert act(h, act(g, s)).tolist() == act(compose(g, h), s).tolist()
    assert act(inverse(g), act(g, s)).tolist() == s.tolist()


@settings(max_examples=100, deadline=None)
@given(config_and_perm())
def test_translation_rotation_invariance(case):
    pts, _ = case
    s = orientation_signs(pts)
    rot90 = np.stack([-pts[:, 1], pts[:, 0]], axis=1) + np.asarray([17, -5])
    assert orientation_signs(rot90).tolist() == s.tolist()
    mirror = pts * np.asarray([-1, 1])
    assert orientation_signs(mirror).tolist() == (-s).tolist()


def test_sn_label_is_orbit_minimum():
    codes = enumerate_strata(5)
    labels = sn_label_codes(decode_many(codes, 5), 5)
    assert sorted(set(labels.tolist())) == [0, 1, 7]  # ++++++++++, +++++++++-, +++++++---
    for c in codes[::17]:
        s = decode_many(np.asarray([c]), 5)[0]
        assert encode(sn_label(s)) == labels[np.searchsorted(codes, c)]
        assert encode(sn_label(act((4, 2, 0, 1, 3), s))) == encode(sn_label(s))
    assert encode_many(decode_many(labels, 5)).tolist() == labels.tolist()
