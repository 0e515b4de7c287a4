"""The in-process operations: the same answers as HTTP, and the vectorised classify."""

from __future__ import annotations

import numpy as np
import pytest

from service.core.errors import CoincidentPoints, InvalidSigns, NotRealisable
from service.core.graph.atlas import NoPath
from service.core.geometry.orientation import orientation_signs
from service.ops import NotStored, PayloadTooLarge, Service, describe_kind


@pytest.mark.parametrize(
    "method, path, call",
    [
        ("post", "/v1/classify", lambda s: s.classify([[0, 0], [4, 0], [4, 3], [0, 3], [1, 2], [3, 1]])),
        ("get", "/v1/strata/++++++++++", lambda s: s.stratum("++++++++++")),
        ("get", "/v1/strata/+++++++++-/neighbors", lambda s: s.neighbors("+++++++++-")),
        ("get", "/v1/states?n=6&kind=sigma", lambda s: s.states(6, "sigma")),
        ("get", "/v1/states/graph?n=5&kind=gamma_mn_4", lambda s: s.state_graph(5, "gamma_mn_4")),
        ("get", "/v1/meta", lambda s: s.meta()),
    ],
)
def test_same_as_http(client, svc, method, path, call):
    kwargs = {"json": {"points": [[0, 0], [4, 0], [4, 3], [0, 3], [1, 2], [3, 1]]}} if method == "post" else {}
    assert client.request(method, path, **kwargs).json() == call(svc)


def test_shortest_same_as_http(client, svc):
    body = {"source": {"signs": "++++++++++"}, "target": {"state": "+++++++---", "kind": "sn"}, "movable": [5]}
    assert client.post("/v1/transitions/shortest", json=body).json() == svc.shortest(
        body["source"], body["target"], movable=[5]
    )


def test_classify_array(svc):
    rng = np.random.default_rng(0)
    pts = rng.integers(-50, 50, size=(2000, 6, 2)).astype(float)
    out = svc.classify_array(pts)
    signs = orientation_signs(pts)
    assert (out["signs"] == signs).all()
    clean = ~(signs == 0).any(axis=1)
    assert (out["index"][~clean] == -1).all() and (out["index"][clean] >= 0).all()
    atlas = svc.atlas(6)
    for b in np.nonzero(clean)[0][:50]:
        one = svc.classify(pts[b].tolist())
        assert one["stratum"]["signs"] == svc._signs(atlas.codes[out["index"][b]], 6)
        assert one["states"]["sn"] == svc._signs(out["sn"][b], 6)
    with pytest.raises(NotStored):
        svc.classify_array(np.zeros((1, 7, 2)))


def test_errors_are_domain_exceptions(svc):
    with pytest.raises(InvalidSigns):
        svc.stratum("+-x")
    with pytest.raises(NotRealisable) as e:
        svc.stratum("+-+-")
    assert e.value.subset == (1, 2, 3, 4)
    with pytest.raises(CoincidentPoints):
        svc.classify([[0, 0], [0, 0], [1, 1]])
    with pytest.raises(NoPath):
        svc.shortest({"signs": "++++"}, {"signs": "----"}, movable=[1])
    with pytest.raises(PayloadTooLarge):
        svc.classify([[i, i * i] for i in range(65)])


def test_built_from_stratifications(svc):
    small = Service({n: svc.atlas(n).strat for n in (3, 4)})
    assert small.n_values == [3, 4] and small.n_max == 4
    assert small.classify([[0, 0], [4, 0], [4, 3], [0, 3], [1, 1]])["note"] == (
        "no stored stratum exists for n=5: the store holds n = 3..4 (build n = 5 with `clothstrata build --n-max 5`)"
    )
    odd = Service({3: svc.atlas(3).strat, 5: svc.atlas(5).strat})
    with pytest.raises(NotStored, match=r"the store holds n in \{3, 5\}"):
        odd.stratum("++++")


def test_describe_kind():
    assert describe_kind("gamma_mn_4") == (
        "Gamma(4,n)-states: same S_n-state and p1..p4 in the same sigma*-state (Definition 3)"
    )
