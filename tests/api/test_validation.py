"""Validation at the edge: strict types, shapes, limits (413) and problem bodies."""

from __future__ import annotations

import json

import pytest
from fastapi.testclient import TestClient

from service.api import Settings, create_app
from service.ops import Service

SQUARE = [[0, 0], [4, 0], [4, 3], [0, 3]]


def _raw(client, path, text):
    return client.post(path, content=text.encode(), headers={"content-type": "application/json"})


@pytest.mark.parametrize(
    "points, where, msg",
    [
        ([[0, 0], [1, 0], [True, 1]], ["body", "points", 2, 0], "a coordinate is a number (not a boolean or a string)"),
        ([[0, 0], [1, 0], ["1", 1]], ["body", "points", 2, 0], "a coordinate is a number (not a boolean or a string)"),
        ([[0, 0], [1, 0], [None, 1]], ["body", "points", 2, 0], "a coordinate is a number (not a boolean or a string)"),
        ([[0, 0], [1, 0], [2**60, 1]], ["body", "points", 2, 0],
         "an integer coordinate must have |x| <= 2**53 to be represented exactly"),
        ([[0, 0], [1, 0], [1]], ["body", "points", 2],
         'a point is [x, y] or [x, y, z] (or [x, y, z, w] with "row_format": "xyzw"); got 1 number'),
        ([[0, 0], [1, 0], [1, 2, 3, 4, 5]], ["body", "points", 2],
         'a point is [x, y] or [x, y, z] (or [x, y, z, w] with "row_format": "xyzw"); got 5 numbers'),
        ([[0, 0], [1, 0], [1, 2, 3, 4]], ["body"], "points: every point must have the same number of coordinates; got [2, 4]"),
        ([[0, 0], [1, 0], [0, 1, 0]], ["body"], "points: every point must have the same number of coordinates; got [2, 3]"),
    ],
)
def test_strict_coordinates(client, points, where, msg):
    r = client.post("/v1/classify", json={"points": points})
    assert r.status_code == 422 and r.headers["content-type"] == "application/problem+json"
    body = r.json()
    assert body["type"] == "/problems/invalid-request" and body["status"] == 422
    assert body["errors"][0]["loc"] == where and body["errors"][0]["msg"] == msg
    assert body["detail"] == ".".join(map(str, where)) + ": " + msg


@pytest.mark.parametrize("token", ["NaN", "Infinity", "-Infinity", "1e999"])
def test_non_finite_numbers(client, token):
    r = _raw(client, "/v1/classify", '{"points": [[0, 0], [1, 0], [%s, 1]]}' % token)
    assert r.status_code == 422
    assert r.json()["errors"][0]["msg"] == "a coordinate must be finite (no NaN or infinity)"
    r = _raw(client, "/v1/classify", '{"points": %s, "tolerance": %s}' % (json.dumps(SQUARE), token))
    assert r.status_code == 422


def test_huge_integer_literal(client):
    r = _raw(client, "/v1/classify", '{"points": [[0, 0], [1, 0], [%s, 1]]}' % ("9" * 5000))
    assert r.status_code in (400, 422) and r.headers["content-type"] == "application/problem+json"


@pytest.mark.parametrize(
    "body, msg",
    [
        ({}, "Value error, give exactly one of 'points' and 'configurations'"),
        ({"points": SQUARE, "configurations": [SQUARE]}, "Value error, give exactly one of 'points' and 'configurations'"),
        ({"points": SQUARE, "tolerance": -1}, "Input should be greater than or equal to 0"),
        ({"points": SQUARE, "tolerance": False}, "`tolerance` is a number (not a boolean or a string)"),
        ({"points": SQUARE, "tolerence": 1}, "unknown field `tolerence`; did you mean `tolerance`?"),
        ([1, 2], "expected a JSON object; got an array"),
    ],
)
def test_request_shape(client, body, msg):
    r = client.post("/v1/classify", json=body)
    assert r.status_code == 422
    assert r.json()["errors"][0]["msg"] == msg.removeprefix("Value error, ")


def test_too_few_points_and_coincident(client):
    r = client.post("/v1/classify", json={"points": [[0, 0], [1, 0]]})
    assert r.status_code == 422 and r.json()["detail"] == "a configuration needs at least 3 points; got 2"
    r = client.post("/v1/classify", json={"points": [[0, 0], [1, 0], [0, 0], [1, 0]]})
    assert r.json()["pairs"] == [[1, 3], [2, 4]]
    assert r.json()["detail"] == "coincident points: p1 = p3, p2 = p4"


def test_malformed_json(client):
    r = _raw(client, "/v1/classify", '{"points": [[0, 0], ')
    assert r.status_code == 400 and r.json()["type"] == "/problems/malformed-json"


@pytest.fixture(scope="module")
def small(svc):
    """An app with tiny limits, over the already loaded stratifications."""
    settings = Settings(max_body_bytes=2048, max_points=8, max_configurations=3, max_vertices=50, max_meshes=2)
    app = create_app(settings, service=Service({n: a.strat for n, a in svc.atlases.items()}, limits=settings.limits()))
    with TestClient(app) as c:
        yield c


def test_body_limit_declared(small):
    r = small.post("/v1/classify", json={"points": [[i, i * i] for i in range(400)]})
    assert r.status_code == 413 and r.headers["content-type"] == "application/problem+json"
    assert r.json()["type"] == "/problems/payload-too-large" and r.json()["limit"] == 2048


def test_body_limit_streamed_without_length(small):
    def chunks():
        yield b'{"points": ['
        for i in range(400):
            yield b"[%d, %d]," % (i, i * i)
        yield b"[0, 1]]}"

    r = small.post("/v1/classify", content=chunks(), headers={"content-type": "application/json"})
    assert r.status_code == 413


@pytest.mark.parametrize(
    "path, body, detail",
    [
        ("/v1/classify", {"points": [[i, i * i] for i in range(9)]}, "a configuration has at most 8 points; got 9"),
        ("/v1/classify", {"configurations": [SQUARE] * 4}, "a batch has at most 3 configurations; got 4"),
        ("/v1/mesh/distribution", {"vertices": [[i, i * i] for i in range(51)], "corners": [0, 1, 2, 3]},
         "a mesh has at most 50 vertices; got 51 (the server's setting CLOTHSTRATA_MAX_VERTICES; /v1/meta lists the limits)"),
        ("/v1/mesh/distance", {"meshes": [{"vertices": [[i, i * i] for i in range(30)], "corners": [0, 1, 2, 3]}] * 2},
         "at most 50 vertices in all; got 60 (the server's setting CLOTHSTRATA_MAX_VERTICES; /v1/meta lists the limits)"),
        ("/v1/mesh/distance", {"meshes": [{"vertices": SQUARE + [[1, 1]], "corners": [0, 1, 2, 3]}] * 3},
         "at most 2 meshes per request; got 3"),
    ],
)
def test_count_limits(small, path, body, detail):
    r = small.post(path, json=body)
    assert r.status_code == 413 and r.json()["detail"] == detail


def test_within_limits_passes(small):
    assert small.post("/v1/classify", json={"points": [[i, i * i] for i in range(8)]}).status_code == 200
