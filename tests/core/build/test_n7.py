"""n = 7 end to end on a few orbits (the full build runs in benchmarks/bench_n7.py): every
orbit gets an exactly re-checked witness grown from n = 6, and the walls of a few orbit
representatives, transported to members of their orbits, certify every flip out of them."""

import numpy as np
import pytest

from service.core.build import stratify
from service.core.strata.model import Transported
from service.core.geometry.orientation import integer_signs
from service.core.geometry.signs import decode_many, encode_many, triples
from service.core.strata.witness import WitnessPool, check_strata, check_walls, middle_point


def _stored(values, codes):
    """Membership in the sorted code array by binary search (np.isin sorts 1.2 M codes per call)."""
    assert codes.size and (np.diff(codes) > 0).all()
    j = np.minimum(np.searchsorted(codes, values), len(codes) - 1)
    return codes[j] == values


@pytest.fixture(scope="module")
def pool(n7_pool):
    return n7_pool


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
    is_stratum = _stored(codes[r] ^ (np.int64(1) << (34 - np.arange(35))), codes)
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


def test_random_and_near_degenerate_configurations_are_enumerated(n7_orbits):
    codes = n7_orbits[0]
    rng = np.random.default_rng(11)
    P = rng.uniform(-1, 1, size=(3000, 7, 2))
    near = P.copy()
    t = rng.uniform(-2, 2, size=(3000, 1))
    near[:, 6] = (1 - t) * near[:, 0] + t * near[:, 1] + rng.normal(scale=1e-9, size=(3000, 2))
    from service.core.geometry.orientation import orientation_signs

    for conf in (P, near):
        s = np.stack([orientation_signs(c) for c in conf])
        s = s[(s != 0).all(axis=1)]
        assert len(s) > 2900
        assert _stored(encode_many(s), codes).all()


def test_one_point_moves_cross_one_wall_at_a_time(n7_orbits):
    """Sliding p7 along a segment: consecutive strata differ in exactly one sign of a triple
    containing p7, and both are strata (so the flip is a candidate the build certifies)."""
    from service.core.geometry.orientation import orientation_signs

    codes = n7_orbits[0]
    rng = np.random.default_rng(5)
    crossings = 0
    for _ in range(200):
        P = rng.uniform(-1, 1, size=(7, 2))
        Q = rng.uniform(-1, 1, size=2)
        line = [(j, k) for k in range(6) for j in range(k)]
        f = lambda x, j, k: (P[k, 0] - P[j, 0]) * (x[1] - P[j, 1]) - (P[k, 1] - P[j, 1]) * (x[0] - P[j, 0])  # noqa: E731
        ts = sorted(f(P[6], j, k) / (f(P[6], j, k) - f(Q, j, k)) for j, k in line if (f(P[6], j, k) > 0) != (f(Q, j, k) > 0))
        if not ts or (len(ts) > 1 and np.min(np.diff(ts)) < 1e-6):
            continue
        mids = [ts[0] / 2] + [(x + y) / 2 for x, y in zip(ts, ts[1:])] + [(ts[-1] + 1) / 2]
        seq = []
        for t in mids:
            C = P.copy()
            C[6] = (1 - t) * P[6] + t * Q
            seq.append(int(encode_many(orientation_signs(C)[None])[0]))
        assert _stored(np.asarray(seq), codes).all()
        for u, v in zip(seq, seq[1:]):
            d = u ^ v
            assert d.bit_count() == 1 and 6 in triples(7)[34 - (d.bit_length() - 1)]
            crossings += 1
    assert crossings > 300
