"""n = 7 end to end on a few orbits (the full build runs in benchmarks/bench_n7.py): every
orbit gets an exactly re-checked witness grown from n = 6, and the walls of a few orbit
representatives, transported to members of their orbits, certify every flip out of them."""

import numpy as np
import pytest

from service.core import stratify
from service.core.model import Transported
from service.core.orientation import integer_signs
from service.core.signs import decode_many, encode_many, triples
from service.core.witness import WitnessPool, check_strata, check_walls, middle_point


@pytest.fixture(scope="module")
def pool(n7_orbits):
    codes, rep, perm = n7_orbits
    return stratify._pool(codes, 7, rep, perm, 0, None)


def test_every_orbit_has_a_witness(n7_orbits, pool):
    codes, rep, perm = n7_orbits
    reps = np.unique(rep)
    assert np.array_equal(pool.reps, reps) and len(reps) == 242
    for r in reps.tolist():
        w = pool.pool[r]
        assert (encode_many(integer_signs(w)) == codes[r]).all()
        assert int(np.abs(w).max()) < 1 << 10
    # transported to every stratum (the build's stratum witnesses), checked exactly
    slot = np.searchsorted(reps, rep)
    wit = Transported(np.stack([pool.pool[int(r)][0] for r in reps]), slot, perm.astype(np.int8))
    sample = np.arange(0, len(codes), 97)
    check_strata(codes[sample], wit[sample], 7)


@pytest.mark.parametrize("k", [0, 1, 120, 241])
def test_walls_of_an_orbit_certify_its_members_flips(n7_orbits, pool, k):
    codes, rep, perm = n7_orbits
    r = int(pool.reps[k])
    one = WitnessPool(7, np.asarray([r]), {r: pool.pool[r]})
    walls, refuted = stratify._rep_walls(codes, 7, rep, perm, one, None)
    T = triples(7)
    is_stratum = np.isin(codes[r] ^ (np.int64(1) << (34 - np.arange(35))), codes)
    assert sorted(p for (_, p) in walls) == np.flatnonzero(is_stratum).tolist() and not refuted
    # every flip out of members of the orbit, through the transported wall witnesses
    members = np.flatnonzero(rep == r)[:50]
    a, pos = np.repeat(members, 35), np.tile(np.arange(35), len(members))
    flipped = codes[a] ^ (np.int64(1) << (34 - pos))
    j = np.minimum(np.searchsorted(codes, flipped), len(codes) - 1)
    hit = codes[j] == flipped
    a, pos, b = a[hit], pos[hit], j[hit]
    src = stratify._source_positions(perm[a], pos, 7)
    keys = sorted(walls)
    base = np.stack([walls[q] for q in keys])
    which = np.searchsorted(np.asarray([p for _, p in keys]), src)
    w = Transported(base, which, perm[a])
    mids = np.asarray([middle_point(np.asarray(w[e]), T[int(pos[e])]) for e in range(len(a))])
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    check_walls(codes, lo, hi, pos, mids, w, 7)
    s = decode_many(codes[a], 7)
    assert (integer_signs(np.asarray(w)) == np.where(np.arange(35) == pos[:, None], 0, s)).all()
