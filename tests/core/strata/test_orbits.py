"""The orbit-wise enumeration (orbits, their witnesses and certified flips) against the flat
tables of n <= 7, where every stratum can be listed."""

from math import comb

import numpy as np
import pytest

from service.core.errors import InvalidInput
from service.core.geometry.orientation import integer_signs
from service.core.geometry.signs import decode_many, encode_many, triples
from service.core.strata.enumerate import enumerate_strata, extend_codes
from service.core.strata.orbitflips import certify_flips, cross_wall, flips_near_sigma
from service.core.strata.orbits import extension_frames, orbits
from service.core.strata.orbitwitness import grow_pools
from service.core.strata.relabel import sn_canonical, sn_label_search
from service.core.strata.states import orbit_labels, sn_generators
from service.core.strata.symmetry import act, all_permutations


@pytest.mark.parametrize("n", [4, 5, 6])
def test_orbits_are_the_flat_tables_orbits(n):
    codes = enumerate_strata(n)
    lab, rep, _ = orbit_labels(codes, n, sn_generators(n))
    o = orbits(n)
    assert o.labels.tolist() == np.unique(lab).tolist()
    assert o.n_strata == o.count_by_extension == len(codes)
    # the stabiliser is the number of relabellings that fix the label
    src, sgn = all_permutations(n)
    for code, st in zip(o.labels.tolist(), o.stabiliser.tolist()):
        s = decode_many(np.asarray([code]), n)[0]
        assert int((encode_many(s[src] * sgn) == code).sum()) == st


def test_orbits_of_seven_count_the_flat_table():
    o = orbits(7)
    assert (o.n_orbits, o.n_strata, o.count_by_extension) == (242, 1198560, 1198560)


def test_extend_codes_is_the_enumeration_one_point_on():
    assert extend_codes(enumerate_strata(5), 6).tolist() == enumerate_strata(6).tolist()
    with pytest.raises(InvalidInput):
        extend_codes(enumerate_strata(5), 9)


def test_canonical_gives_the_label_a_relabelling_to_it_and_the_stabiliser():
    rng = np.random.default_rng(3)
    P = rng.integers(-50, 50, size=(200, 8, 2))
    s = integer_signs(P)
    s = s[(s != 0).all(axis=1)]
    lab, perm, stab = sn_canonical(s, 8)
    assert lab.tolist() == sn_label_search(s, 8).tolist()
    assert [int(encode_many(act(g, x)[None])[0]) for g, x in zip(perm, s)] == lab.tolist()
    # a relabelled configuration has the same label and stabiliser order
    g = rng.permutation(8)
    P = P[(integer_signs(P) != 0).all(axis=1)]
    one, two = sn_canonical(integer_signs(P), 8), sn_canonical(integer_signs(P[:, g]), 8)
    assert one[0].tolist() == two[0].tolist() and one[2].tolist() == two[2].tolist()


def test_the_frames_relabel_every_extension_to_its_label():
    ext, which, perm = extension_frames(6)
    labels = orbits(6).labels
    s = decode_many(ext, 6)
    got = [int(encode_many(act(g, x)[None])[0]) for g, x in zip(perm, s)]
    assert got == labels[which].tolist()


@pytest.mark.parametrize("n", [5, 6])
def test_grown_pools_realise_every_representative_exactly(n):
    pools, missing = grow_pools(n, 4)
    labels = orbits(n).labels
    assert missing.size == 0 and sorted(pools) == list(range(labels.size))
    for o, P in pools.items():
        assert (encode_many(integer_signs(P)) == labels[o]).all()


@pytest.mark.parametrize("n,edges", [(5, 600), (6, 36000)])
def test_flips_count_the_certified_adjacencies(n, edges):
    pools, _ = grow_pools(n, 4)
    f, _ = certify_flips(n, pools)
    o = orbits(n)
    assert int((o.sizes * f.degrees(o.n_orbits)).sum()) // 2 == edges
    labels, T = o.labels, comb(n, 3)
    for e in range(len(f.orbit)):
        a, p = int(f.orbit[e]), int(f.pos[e])
        want = decode_many(labels[[a]], n)[0]
        want[p] = 0
        assert (integer_signs(f.wall[e][None])[0] == want).all()  # the wall, exactly
        flipped = decode_many(labels[[a]] ^ (1 << (T - 1 - p)), n)[0]
        assert int(encode_many(act(f.perm[e], flipped)[None])[0]) == int(labels[f.target[e]])
        assert f.middle[e] in triples(n)[p]
    # each flip's reverse is a flip of the orbit reached
    pairs = {(int(a), int(b)) for a, b in zip(f.orbit, f.target)}
    assert all((b, a) in pairs for a, b in pairs)


def test_crossing_a_wall_realises_the_other_side():
    pools, _ = grow_pools(5, 4)
    f, _ = certify_flips(5, pools)
    e = 0
    a, p = int(f.orbit[e]), int(f.pos[e])
    s = decode_many(orbits(5).labels[[a]], 5)[0]
    x = cross_wall(f.wall[e], p, 5, -int(s[p]))
    want = s.copy()
    want[p] = -want[p]
    assert (integer_signs(x[None])[0] == want).all()


def test_orbit_counts_refuse_a_wrong_stabiliser(monkeypatch):
    from service.core.strata import orbits as mod

    real = mod.sn_canonical

    def halved(signs, n):
        lab, perm, stab = real(signs, n)
        return lab, perm, np.maximum(stab // 2, 1) if n == 5 else stab

    mod.orbits.cache_clear()
    monkeypatch.setattr(mod, "sn_canonical", halved)
    try:
        with pytest.raises(Exception, match="extending n - 1"):
            mod.orbits(5)
    finally:
        monkeypatch.undo()
        mod.orbits.cache_clear()


def test_flips_from_sigma_close_on_every_orbit_of_six():
    labels, pools, flips, unsure = flips_near_sigma(6, 30)
    assert labels.tolist() == orbits(6).labels.tolist() and unsure == 0  # the flip graph is connected
    assert len(flips.orbit) == 126


def test_a_certified_part_of_eight_near_sigma():
    """The orbits of n = 8 within two flips of sigma*, each fact checked exactly (the whole n = 8
    build takes minutes: ``clothstrata build --n-max 8``)."""
    labels, pools, f, unsure = flips_near_sigma(8, 2)
    assert unsure == 0 and labels[0] == 0 and len(labels) == 7 and len(f.orbit) == 16
    lab, _, _ = sn_canonical(decode_many(labels, 8), 8)
    assert lab.tolist() == labels.tolist()  # each is the lowest member of its orbit
    for o, P in pools.items():
        assert (encode_many(integer_signs(P)) == labels[o]).all()
    T = comb(8, 3)
    for e in range(len(f.orbit)):
        a, p = int(f.orbit[e]), int(f.pos[e])
        want = decode_many(labels[[a]], 8)[0]
        want[p] = 0
        assert (integer_signs(f.wall[e][None])[0] == want).all() and np.abs(f.wall[e]).max() < 2**31
        flipped = decode_many(labels[[a]] ^ (1 << (T - 1 - p)), 8)[0]
        assert int(encode_many(act(f.perm[e], flipped)[None])[0]) == int(labels[f.target[e]])
