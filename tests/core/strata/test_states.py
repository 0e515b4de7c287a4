"""State counts against Burnside's lemma: an independent count of orbits."""

from itertools import permutations

import numpy as np
import pytest

from service.core.strata.enumerate import enumerate_strata
from service.core.errors import InvalidInput
from service.core.geometry.signs import decode_many, encode_many
from service.core.strata.states import compute_states, from_cycles, orbit_labels, sn_generators, subgroup_states
from service.core.strata.symmetry import act_many, compose


def group_closure(gens, n):
    elems = {tuple(range(n))}
    frontier = list(elems)
    while frontier:
        nxt = []
        for g in frontier:
            for h in gens:
                k = compose(g, h)
                if k not in elems:
                    elems.add(k)
                    nxt.append(k)
        frontier = nxt
    return elems


def burnside(codes, n, elems):
    s = decode_many(codes, n)
    return sum(int((encode_many(act_many(g, s)) == codes).sum()) for g in elems) // len(elems)


@pytest.mark.parametrize(
    "n,cycles",
    [(5, [[(1, 2)], [(3, 4, 5)]]), (6, [[(1, 2, 3, 4, 5, 6)]]), (6, [[(1, 2), (3, 4)], [(5, 6)]]), (5, [[(1, 2, 3, 4, 5)], [(1, 2)]])],
)
def test_subgroup_orbit_count_is_burnsides(n, cycles):
    codes = enumerate_strata(n)
    labels = subgroup_states(codes, n, cycles)
    elems = group_closure([from_cycles(n, c) for c in cycles], n)
    assert len(set(labels.tolist())) == burnside(codes, n, elems)


def test_sn_orbits_and_transport_permutations():
    codes = enumerate_strata(6)
    label, rep, perm = orbit_labels(codes, 6, sn_generators(6))
    assert len(set(label.tolist())) == burnside(codes, 6, list(permutations(range(6)))) == 20
    s = decode_many(codes, 6)
    for i in range(0, len(codes), 97):
        assert encode_many(act_many(tuple(perm[i]), s[rep[i]][None]))[0] == codes[i]
    assert compute_states(codes, 6)["cyclic"].tolist() == subgroup_states(codes, 6, [[(1, 2, 3, 4, 5, 6)]]).tolist()


@pytest.mark.parametrize("bad", [[[(1, 7)]], [[(1, 2), (2, 3)]], []])
def test_bad_generators(bad):
    with pytest.raises(InvalidInput):
        subgroup_states(enumerate_strata(6), 6, bad)
