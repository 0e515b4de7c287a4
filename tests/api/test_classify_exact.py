"""Service.classify and classify_many keep integers beyond 2**53 exact (in process; the HTTP
API refuses them): no sign rounded to 0, no triple listed as degenerate that is not."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from service.core.errors import InvalidInput
from service.core.geometry.signs import triples


def exact_signs(points) -> str:
    out = []
    for i, j, k in triples(len(points)):
        (ax, ay), (bx, by), (cx, cy) = ([Fraction(v) for v in points[t]] for t in (i, j, k))
        d = (ax - cx) * (by - cy) - (ay - cy) * (bx - cx)
        out.append("+" if d > 0 else "-" if d < 0 else "0")
    return "".join(out)


def test_the_reported_case(svc):
    a = svc.classify([[0, 0], [2**53 + 1, 2**53], [1, 1]])
    assert a["signs"] == "+" and a["degenerate"] == []
    assert svc.classify(np.array([[0, 0], [2**53 + 1, 2**53], [1, 1]], dtype=np.int64))["signs"] == "+"
    assert svc.classify([[0, 0, 7], [2**53 + 1, 2**53, 7], [1, 1, 7]], up="z")["signs"] == "+"
    assert svc.classify([[0, 7, 0], [2**53 + 1, 7, -(2**53)], [1, 7, -1]], up="y")["signs"] == "+"
    many = svc.classify_many([[[0, 0], [2**53 + 1, 2**53], [1, 1]], [[0, 0], [1, 0], [0, 1]]])
    assert [m["signs"] for m in many] == ["+", "+"]
    with pytest.raises(InvalidInput, match="normal"):
        svc.classify([[0, 0, 0], [2**53 + 1, 2**53, 1], [1, 1, 0]], normal=[1, 1, 1])


BIG = st.integers(2**53 - 8, 2**53 + 8) | st.integers(-(2**62), 2**62) | st.integers(0, 2**64 - 1)


@settings(max_examples=150, deadline=None)
@given(st.integers(3, 6).flatmap(lambda n: st.lists(st.lists(BIG, min_size=2, max_size=2), min_size=n, max_size=n,
                                                     unique_by=lambda r: tuple(r))))
def test_classify_signs_are_exact(svc, points):
    want = exact_signs(points)
    for source in (points, np.array(points, dtype=object)):
        a = svc.classify(source)
        assert a["signs"] == want
        assert len(a["degenerate"]) == want.count("0")
    assert svc.classify_many([points])[0]["signs"] == want
