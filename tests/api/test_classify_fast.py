"""The fast path of POST /v1/classify (routers/classify.py ``fast_answer``, middleware ``FastPath``):
the same bytes as the route for what it answers, and the route's own answer (errors and their
messages included) for everything it declines."""

from __future__ import annotations

import json
import types

import numpy as np
import pytest
from fastapi.testclient import TestClient

from service.api import Settings, create_app
from service.api.routers import reply
from service.api.routers.classify import fast_answer
from service.api.schemas import ClassifyBatch, ClassifyResult
from service.ops import Service

HEX = [[0, 0], [4, 0], [4.5, 3], [0.5, 3.2], [2, 1], [1.1, 2.3]]


def _state(svc, **settings):
    return types.SimpleNamespace(store=types.SimpleNamespace(service=svc), settings=Settings(**settings))


def _body(obj) -> bytes:
    return json.dumps(obj).encode()


@pytest.mark.parametrize(
    "body, kwargs",
    [
        ({"points": HEX}, {}),
        ({"points": [[0, 0], [4, 0], [4, 3], [0, 3]]}, {}),  # integers, read as floats like the route does
        ({"points": [[0.1, 0.2], [0.9, 0.1], [0.7, 0.8], [0.2, 0.6], [0.5, 0.45]], "tolerance": 1e-3}, {"tolerance": 1e-3}),
        ({"points": [[0, 0, 0], [4, 0, 0.1], [4, 3, 0], [0, 3, 0.05]]}, {}),  # 3D, seen from above
        ({"points": [[0, 0, 0], [0, 0.1, 4], [4, 0, 3], [3, 0.05, 0]], "up": "y"}, {"up": "y"}),
        ({"points": [[0, 0, 0, 1], [4, 0, 0, 1], [4, 3, 0, 0.5], [0, 3, 0, 1]], "row_format": "xyzw"}, {"row_format": "xyzw"}),
        ({"points": [[0, 0, 0], [4, 0, 0], [4, 3, 0], [0, 3, 0]], "normal": [0, 0, 1]}, {}),
    ],
)
def test_a_single_configuration_gets_the_route_s_bytes(svc, body, kwargs):
    points = body["points"]
    expected = reply(ClassifyResult, svc.classify(points, **kwargs)).body
    assert fast_answer(_state(svc), _body(body)) == expected


def test_an_answered_body_never_reaches_the_route(svc):
    class RouteBroken(Service):
        def classify(self, *a, **k):
            raise AssertionError("the route ran")

    app = create_app(Settings(), service=RouteBroken({n: a.strat for n, a in svc.atlases.items()}))
    with TestClient(app) as c:
        r = c.post("/v1/classify", json={"points": HEX}, headers={"x-request-id": "fast-1"})
    assert r.status_code == 200
    assert r.content == reply(ClassifyResult, svc.classify(HEX)).body
    assert r.headers["content-type"] == "application/json"
    assert r.headers["content-length"] == str(len(r.content))
    assert r.headers["x-request-id"] == "fast-1"  # the request context still wraps it
    assert r.headers["x-content-type-options"] == "nosniff"


def _mixed(rng) -> list:
    out = rng.random((300, 6, 2)).tolist()
    out[7] = [[0, 0], [4, 0], [4, 3], [0, 3], [2, 0], [1, 1]]  # on a wall: classified one by one
    out[8] = [[0, 0], [1, 1], [2, 2], [3, 5], [1, 0], [0, 1]]  # three collinear
    return out


def test_a_large_batch_is_classified_whole_with_the_route_s_bytes(svc):
    batch = _mixed(np.random.default_rng(3))
    body = _body({"configurations": batch})
    assert len(body) > Settings().inline_body_bytes  # run off the event loop: walls are classified too
    expected = reply(ClassifyBatch, {"results": svc.classify_many(batch)}).body
    assert fast_answer(_state(svc), body) == expected
    assert json.loads(expected)["results"][7]["degenerate"] == [[1, 2, 5]]


def test_a_small_batch_with_a_wall_is_left_to_the_route(svc):
    """On the event loop (small bodies) only stored strata are answered; the rest is the route's."""
    plain = {"configurations": [HEX, HEX[::-1]]}
    assert fast_answer(_state(svc), _body(plain)) == reply(ClassifyBatch, {"results": svc.classify_many(plain["configurations"])}).body
    wall = {"configurations": [HEX, [[0, 0], [4, 0], [4, 3], [0, 3], [2, 0]]]}
    assert fast_answer(_state(svc), _body(wall)) is None


@pytest.mark.parametrize(
    "body",
    [
        b'{"points": [[0, 0], [4, 0], [4, 3], [0, true]]}',  # a boolean is no number
        b'{"points": [[0, 0], [4, 0], [4, 3], [0, "3"]]}',
        b'{"points": [[0, 0], [4, 0], [4, 3], null]}',  # occluded: the route
        b'{"points": [[0, 0], [4, 0], [4, 3], [0, NaN]]}',
        b'{"points": [[0, 0], [4, 0], [4, 3], [0, Infinity]]}',
        b'{"points": [[0, 0], [4, 0], [4, 3], [0, 1e400]]}',
        b'{"points": [[0, 0], [4, 0], [4, 3], [0, 9007199254740993]]}',  # an integer beyond 2**53
        b'{"points": [[0, 0], [4, 0], [4, 3], [0, -9223372036854775808]]}',  # int64's minimum
        b'{"points": [[0, 0], [4, 0], [4, 3], [0, 18446744073709551615]]}',  # uint64
        b'{"points": [[0, 0], [4, 0], [4, 3], [0, 3, 1]]}',  # ragged rows
        b'{"points": [[0, 0, 0, 1], [4, 0, 0, 1], [4, 3, 0, 1], [0, 3, 0, 1]]}',  # rows of 4, no row_format
        b'{"points": [[0, 0], [4, 0], [4, 3]], "row_format": "xyz"}',
        b'{"points": [[0, 0], [4, 0]]}',  # n < 3
        b'{"points": []}',
        b'{"points": [[0, 0], [4, 0], [4, 3], [0, 3]], "tolerance": -1}',
        b'{"points": [[0, 0], [4, 0], [4, 3], [0, 3]], "up": "z", "normal": [0, 0, 1]}',
        b'{"points": [[0, 0], [4, 0], [4, 3], [0, 3]], "pts": 1}',  # unknown field
        b'{"points": [[0, 0], [4, 0], [4, 3], [0, 3]], "points": [[0, 0], [4, 0], [4, 3], [0, 3]]}',  # duplicated key
        b'{"points": [[0, 0], [4, 0], [4, 3], [0, 3]], "noise": {"sigma": 0.1}}',
        b'{"points": [[0, 0], [4, 0], [4, 3], [0, 3]], "configurations": []}',
        b'{"configurations": []}',
        b'{"configurations": [[[0, 0], [4, 0], [4, 3]], [[0, 0], [4, 0], [4, 3], [0, 3]]]}',  # ragged batch
        b'{"points": [[0, 0], [4, 0], [4, 3], [0, 0]]}',  # coincident points
        b'{"points": [[0, 0], [4, 0], [4, 3], [2, 0]]}',  # on a wall
        b'{"points": [[0, 0], [1, 0], [2, 0.001], [0, 1]], "tolerance": 0.01}',  # near a wall
        b'{"points": [[0, 0, 0], [4, 0, 9], [4, 3, 0], [0, 3, 0]]}',  # a plane warning
        b'{"points": [[0, 0], [6, 0], [7, 4], [3, 7], [-1, 4], [2, 2], [4, 3]]}',  # n = 7: not stored here
        b'[[0, 0], [4, 0], [4, 3], [0, 3]]',
        b'{"points": [[0, 0], [4, 0], [4, 3], [0, 3]]} x',  # trailing garbage
        b'{"points": [[0, 0], [4, 0], [4, 3], [0, 3]],}',
        b"{'points': [[0, 0], [4, 0], [4, 3], [0, 3]]}",
        '{"points": [[0, 0], [4, 0], [4, 3], [0, 3]]}'.encode("utf-16"),
        b"",
    ],
)
def test_declined_bodies_are_left_to_the_route(svc, body):
    assert fast_answer(_state(svc), body) is None


def test_declined_without_a_store_and_beyond_the_budget(svc):
    body = _body({"configurations": [HEX] * 60})  # 60 x C(6,3) = 1200 signs
    assert fast_answer(_state(None), body) is None
    assert fast_answer(_state(svc, max_signs=1000), body) is None
    assert fast_answer(_state(svc, max_signs=1200), body) is not None


@pytest.mark.parametrize(
    "body, status, detail",
    [
        (b'{"points": [[0, 0], [4, 0], [4, 3], [0, 9007199254740993]]}', 422,
         "body.points.3.1: an integer coordinate must have |x| <= 2**53 to be represented exactly"),
        (b'{"points": [[0, 0], [4, 0], [4, 3], [0, -9223372036854775808]]}', 422,
         "body.points.3.1: an integer coordinate must have |x| <= 2**53 to be represented exactly"),
        (b'{"points": [[0, 0], [4, 0], [4, 3], [0, true]]}', 422,
         "body.points.3.1: a coordinate is a number (not a boolean or a string)"),
        (b'{"points": [[0, 0], [4, 0], [4, 3], [0, NaN]]}', 422,
         "body.points.3.1: a coordinate must be finite (no NaN or infinity)"),
        (b'{"points": [[0, 0], [4, 0], [4, 3], [0, 0]]}', 422, "coincident points: p1 = p4"),
        (b'{"points": [[0, 0], [4, 0], [4, 3], [0, 3]], "points": [[0, 0], [4, 0], [4, 3], [0, 3]]}', 422,
         "the key `points` appears twice in one object of the body: give each key once"),
        (b'{"points": [[0, 0], [4, 0], [4, 3], [0, 3]],}', 400, None),
    ],
)
def test_declined_bodies_get_the_route_s_problem(client, body, status, detail):
    r = client.post("/v1/classify", content=body, headers={"content-type": "application/json"})
    assert r.status_code == status and r.headers["content-type"] == "application/problem+json"
    if detail is not None:
        assert r.json()["detail"] == detail


def test_a_body_not_sent_as_json_is_still_415(client):
    r = client.post("/v1/classify", content=_body({"points": HEX}), headers={"content-type": "text/plain"})
    assert r.status_code == 415


def test_the_big_batch_over_http_is_the_route_s_answer(client, svc):
    batch = _mixed(np.random.default_rng(5))
    r = client.post("/v1/classify", json={"configurations": batch})
    assert r.status_code == 200
    assert r.content == reply(ClassifyBatch, {"results": svc.classify_many(batch)}).body


def test_an_error_in_a_large_batch_is_the_route_s_problem(client, svc):
    batch = _mixed(np.random.default_rng(7))
    batch[5] = [[0, 0], [4, 0], [4, 3], [0, 3], [4, 0], [1, 1]]
    body = _body({"configurations": batch})
    assert fast_answer(_state(svc), body) is None
    r = client.post("/v1/classify", content=body, headers={"content-type": "application/json"})
    assert r.status_code == 422 and r.json()["detail"] == "configurations[5]: coincident points: p2 = p5"


def _hard_configurations(rng) -> list[np.ndarray]:
    """Configurations whose float determinants the filter cannot all decide, and easy ones."""
    out = [rng.random((6, 2)) for _ in range(50)]
    line = rng.random((6, 1))
    out += [np.hstack([line, 0.5 * line + 0.25]) + rng.standard_normal((6, 2)) * 10.0**-e for e in range(8, 18)]
    out += [np.array([[0.1, 0.1], [0.2, 0.2], [0.3, 0.30000000000000004], [1, 0], [0, 1], [0.7, 0.2]])]
    out += [rng.integers(-3, 4, (6, 2)).astype(float) for _ in range(30)]  # exact walls, coincident points
    out += [rng.random((6, 2)) * s for s in (1e-310, 1e-160, 1e150, 1e300, 1.7e308)]  # underflow, overflow
    out += [rng.random((5, 2)) * np.array([[1e300, 1e-300]]), rng.random((4, 2))]
    return out


def test_one_configuration_takes_the_short_filter_with_the_exact_answer(svc):
    """B = 1 takes a Python float filter; its index is the vectorised (exact) one, and -1 exactly
    where a sign is 0 (a wall, coincident points) or n is not stored."""
    from service.core.geometry.orientation import orientation_signs

    configurations = _hard_configurations(np.random.default_rng(17))
    for p in configurations:
        one = svc.stratum_indices(p[None])
        two = svc.stratum_indices(np.stack([p, p]))  # B = 2: numpy filter and exact path
        assert one.tolist() == two[:1].tolist()
        zero = (orientation_signs(p) == 0).any()
        assert (one[0] == -1) == bool(zero or p.shape[0] not in svc.atlases)
        if not zero:
            assert svc.stratum_answer(p.shape[0], int(one[0]))["signs"] == svc.classify(p)["signs"]


def test_the_answer_cache_is_bounded(svc, monkeypatch):
    import service.api.routers.classify as route

    monkeypatch.setattr(route, "_ANSWER_JSON_MAX", 3)
    monkeypatch.setattr(route, "_ANSWER_JSON", route.WeakKeyDictionary())
    indices = [0, 1, 2, 3, 4, 1]
    parts = route._stratum_parts(svc, 5, indices)
    assert sorted(route._ANSWER_JSON[svc][5]) == [0, 1, 2]
    assert parts == [reply(ClassifyResult, svc.stratum_answer(5, i)).body for i in indices]
    assert route._results([]) == b'{"results":[]}' and route._results([b"1"]) == b'{"results":[1]}'
    assert route._results([b"1", b"2"]) == b'{"results":[1,2]}'


def test_the_fast_path_is_behind_the_api_key_and_cors(svc):
    app = create_app(Settings(api_keys=["k1"], cors_origins=["https://lab.example"]), service=svc)
    with TestClient(app) as c:
        r = c.post("/v1/classify", json={"points": HEX})
        assert r.status_code == 401 and r.headers["content-type"] == "application/problem+json"
        r = c.post("/v1/classify", json={"points": HEX}, headers={"x-api-key": "k1", "origin": "https://lab.example"})
        assert r.status_code == 200 and r.content == reply(ClassifyResult, svc.classify(HEX)).body
        assert r.headers["access-control-allow-origin"] == "https://lab.example"
