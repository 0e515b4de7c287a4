import numpy as np
import pytest

from service.core.geometry.chirotope import find_violation, valid_mask
from service.core.geometry.orientation import integer_signs
from service.core.geometry.signs import decode_many, encode_many, from_string


def realised_by_sampling(n, samples=300_000, seed=0):
    """Brute-force oracle: sign vectors of many random integer configurations."""
    rng = np.random.default_rng(seed)
    P = rng.integers(-50, 51, size=(samples, n, 2))
    s = integer_signs(P)
    s = s[(s != 0).all(axis=1)]
    return set(encode_many(s).tolist())


@pytest.mark.parametrize("n,expected", [(3, 2), (4, 14), (5, 264)])
def test_validity_equals_brute_force_over_all_sign_vectors(n, expected):
    T = {3: 1, 4: 4, 5: 10}[n]
    every = decode_many(np.arange(2**T), n)
    valid = set(np.nonzero(valid_mask(every, n))[0].tolist())
    assert len(valid) == expected
    assert valid == realised_by_sampling(n)
    # find_violation says the same, one vector at a time
    assert {c for c in range(2**T) if find_violation(every[c]) is None} == valid


def test_violation_names_the_points():
    v = find_violation(from_string("+-+-"))
    assert (v.subset, v.relation) == ((1, 2, 3, 4), "4-point")
    assert "1,2,3,4" in v.message
    # a 5-point vector whose every 4-subset is fine but that breaks Grassmann-Pluecker
    every = decode_many(np.arange(2**10), 5)
    from service.core.geometry.chirotope import relation_tables

    pos4, coef4, *_ = relation_tables(5)
    t4 = every[:, pos4] * coef4
    four_ok = ~((t4 == 1).all(-1) | (t4 == -1).all(-1)).any(1)
    gp_bad = four_ok & ~valid_mask(every, 5)
    assert gp_bad.sum() > 0
    v = find_violation(every[np.nonzero(gp_bad)[0][0]])
    assert v.relation == "Grassmann-Pluecker" and v.subset == (1, 2, 3, 4, 5)


def test_violation_in_later_points_is_located():
    # the first 4 points are fine, points 2,3,4,5 carry an impossible pattern
    s = from_string("++++" + "++++++")
    # set (2,3,4),(2,3,5),(2,4,5),(3,4,5) to + - + - : positions 3, 7, 8, 9
    s[[3, 7, 8, 9]] = [1, -1, 1, -1]
    v = find_violation(s)
    assert (v.subset, v.relation) == ((2, 3, 4, 5), "4-point")
    assert v.message.startswith("points 2,3,4,5: signs (234,235,245,345) = +-+-")
