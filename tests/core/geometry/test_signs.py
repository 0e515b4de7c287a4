import numpy as np
import pytest

from service.core.errors import InvalidSigns
from service.core.geometry.signs import (
    decode,
    decode_many,
    encode,
    encode_many,
    from_string,
    n_from_length,
    prefix_code,
    to_string,
    triples,
)


def test_triple_order_matches_design():
    assert [tuple(x + 1 for x in t) for t in triples(5)] == [
        (1, 2, 3), (1, 2, 4), (1, 3, 4), (2, 3, 4),
        (1, 2, 5), (1, 3, 5), (1, 4, 5), (2, 3, 5), (2, 4, 5), (3, 4, 5),
    ]
    assert [tuple(x + 1 for x in t) for t in triples(6)][10:12] == [(1, 2, 6), (1, 3, 6)]


def test_code_order_is_label_order():
    strings = ["".join("+-"[(c >> (9 - b)) & 1] for b in range(10)) for c in range(1024)]
    codes = [encode(from_string(s)) for s in strings]
    assert codes == list(range(1024))
    assert sorted(strings, key=lambda s: s.replace("+", "0").replace("-", "1")) == strings


def test_roundtrip_and_prefix():
    rng = np.random.default_rng(0)
    codes = rng.integers(0, 2**20, size=100)
    s = decode_many(codes, 6)
    assert encode_many(s).tolist() == codes.tolist()
    assert (decode_many(prefix_code(codes, 6, 5), 5) == s[:, :10]).all()
    assert to_string(decode(5, 4)) == "+-+-"


@pytest.mark.parametrize("bad,msg", [("++", "C\\(n,3\\)"), ("+x+-", "'x'"), ("", "C\\(n,3\\)")])
def test_bad_strings(bad, msg):
    with pytest.raises(InvalidSigns, match=msg):
        from_string(bad)


def test_zero_only_when_allowed():
    with pytest.raises(InvalidSigns):
        from_string("+0++")
    assert from_string("+0++", allow_zero=True).tolist() == [1, 0, 1, 1]
    assert n_from_length(56) == 8
