"""The enumeration, checked by routes independent of it: the one-candidate-at-a-time check of
every 4/5-point relation for n <= 6, restrictions to every (n-1)-subset, and orbit counts by
Burnside's lemma against the published number of order types (135 for 7 points)."""

from itertools import permutations
from math import comb, factorial

import numpy as np
import pytest

from service.core.geometry.chirotope import valid_mask
from service.core.strata.enumerate import enumerate_strata, flip_candidates
from service.core.errors import InvalidInput
from service.core.geometry.signs import decode_many, encode_many
from service.core.strata.states import orbit_labels, sn_generators
from service.core.strata.symmetry import act_many

#: order types of n points in general position up to relabelling and mirror image
#: (Aichholzer, Aurenhammer, Krasser: 1, 2, 3, 16, 135 for n = 3..7)
ORDER_TYPES = {3: 1, 4: 2, 5: 3, 6: 16, 7: 135}


@pytest.fixture(scope="module")
def strata():
    return {n: enumerate_strata(n) for n in range(3, 8)}


@pytest.mark.parametrize("n", [4, 5, 6])
def test_matches_every_candidate_checked_whole(strata, n):
    prev, new = strata[n - 1], comb(n - 1, 2)
    cand = ((prev[:, None] << new) | np.arange(1 << new, dtype=np.int64)[None, :]).reshape(-1)
    keep = cand[valid_mask(decode_many(cand, n), n)]
    assert np.array_equal(np.sort(keep), strata[n])


@pytest.mark.parametrize("n", [3, 4, 5, 6, 7])
def test_sorted_unique_and_valid(strata, n):
    c = strata[n]
    assert c.dtype == np.int64 and (np.diff(c) > 0).all()
    sample = c[:: max(1, len(c) // 20000)]
    assert valid_mask(decode_many(sample, n), n).all()


def _relabel_last(n: int, d: int) -> tuple[int, ...]:
    """A permutation moving point d to the last label, the others in order."""
    return tuple([x for x in range(n) if x != d] + [d])


@pytest.mark.parametrize("n", [5, 6, 7])
def test_every_restriction_is_a_stratum(strata, n):
    signs = decode_many(strata[n], n)
    prev = strata[n - 1]
    shift = comb(n, 3) - comb(n - 1, 3)
    for d in range(n):
        sub = encode_many(act_many(_relabel_last(n, d), signs)) >> shift
        j = np.minimum(np.searchsorted(prev, sub), len(prev) - 1)
        assert (prev[j] == sub).all(), f"deleting p{d + 1}"


def _cycle_types(n: int):
    """One permutation per conjugacy class of S_n with the class size."""
    seen = {}
    for p in permutations(range(n)):
        t, todo = [], set(range(n))
        while todo:
            x, k = todo.pop(), 1
            y = p[x]
            while y != x:
                todo.discard(y)
                y, k = p[y], k + 1
            t.append(k)
        key = tuple(sorted(t))
        if key not in seen:
            seen[key] = [p, 0]
        seen[key][1] += 1
    return list(seen.values())


@pytest.mark.parametrize("n", [4, 5, 6, 7])
def test_burnside_orbit_counts(strata, n, n7_orbits):
    codes = strata[n]
    signs = decode_many(codes, n)
    fixed = fixed_mirror = 0
    for p, size in _cycle_types(n):
        img = act_many(p, signs)
        fixed += size * int((img == signs).all(axis=1).sum())
        fixed_mirror += size * int((img == -signs).all(axis=1).sum())
    assert fixed % factorial(n) == 0 and (fixed + fixed_mirror) % (2 * factorial(n)) == 0
    assert (fixed + fixed_mirror) // (2 * factorial(n)) == ORDER_TYPES[n]
    rep = n7_orbits[1] if n == 7 else orbit_labels(codes, n, sn_generators(n))[1]
    assert len(np.unique(rep)) == fixed // factorial(n)


def test_flip_candidates_differ_in_one_sign(strata):
    codes = strata[5]
    a, b, pos = flip_candidates(codes, 5)
    assert (a < b).all() and len(a) == len(set(zip(a.tolist(), b.tolist())))
    assert np.array_equal(codes[a] ^ codes[b], np.int64(1) << (9 - pos))


@pytest.mark.parametrize("n", [2, 8])
def test_out_of_range(n):
    with pytest.raises(InvalidInput):
        enumerate_strata(n)


def test_relations_hold_agrees_with_valid_mask():
    from service.core.strata.enumerate import relations_hold

    rng = np.random.default_rng(3)
    codes = rng.integers(0, 1 << 20, size=20000)
    assert np.array_equal(relations_hold(codes, 6), valid_mask(decode_many(codes, 6), 6))
    assert relations_hold(enumerate_strata(6), 6).all()
