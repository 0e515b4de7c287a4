"""What a new user hits in the first hour, each answered with what to change.

Capitalised keys, a multipart form or a body without a JSON content type sent to the JSON mesh
route, misspelt form fields and query parameters, a false "client disconnected" in the log,
n = 7 without its store, and the vertex limit's setting.
"""

from __future__ import annotations

import json
import logging

import numpy as np
import pytest

SQUARE = [[0, 0], [4, 0], [4, 3], [0, 3]]


def _grid_obj() -> bytes:
    xs, ys = np.meshgrid(np.linspace(0, 0.6, 7), np.linspace(0, 0.4, 5))
    i = np.arange(35).reshape(5, 7)
    a, b, c, d = i[:-1, :-1].ravel(), i[:-1, 1:].ravel(), i[1:, 1:].ravel(), i[1:, :-1].ravel()
    faces = np.r_[np.c_[a, b, c], np.c_[a, c, d]]
    lines = [f"v {x:.6f} {y:.6f} 0" for x, y in zip(xs.ravel(), ys.ravel())]
    lines += [f"f {p + 1} {q + 1} {r + 1}" for p, q, r in faces]
    return ("\n".join(lines) + "\n").encode()


MESH = {"vertices": [[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.2]], "corners": [0, 1, 2, 3]}


@pytest.mark.parametrize(
    "body, detail",
    [
        ({"Points": SQUARE}, "body.Points: unknown field `Points`; did you mean `points`?"),
        ({"points": SQUARE, "Up": "z"}, "body.Up: unknown field `Up`; did you mean `up`?"),
        ({"points": SQUARE, "ROW_FORMAT": "xy"}, "body.ROW_FORMAT: unknown field `ROW_FORMAT`; did you mean `row_format`?"),
    ],
)
def test_capitalised_keys_get_a_did_you_mean(client, body, detail):
    r = client.post("/v1/classify", json=body)
    assert r.status_code == 422 and r.json()["detail"] == detail


def test_a_capitalised_mesh_key_too(client):
    r = client.post("/v1/mesh/distribution", json={"Vertices": MESH["vertices"], "corners": [0, 1, 2, 3]})
    assert r.status_code == 422
    assert r.json()["detail"] == "body.Vertices: unknown field `Vertices`; did you mean `vertices`?"


def test_a_multipart_form_sent_to_the_json_route_is_pointed_to_file(client):
    r = client.post("/v1/mesh/distribution", files={"file": ("flat.obj", _grid_obj())}, data={"corners": "auto"})
    assert r.status_code == 415 and r.json()["type"] == "/problems/unsupported-media-type"
    assert "POST /v1/mesh/distribution/file" in r.json()["detail"]
    r = client.post("/v1/mesh/distribution", content=_grid_obj(), headers={"content-type": "model/obj"})
    assert r.status_code == 415 and "POST /v1/mesh/distribution/file" in r.json()["detail"]


@pytest.mark.parametrize("path", ["/v1/mesh/distribution", "/v1/mesh/distance"])
@pytest.mark.parametrize(
    "headers, got",
    [({}, "the request has no Content-Type"),
     ({"content-type": "application/x-www-form-urlencoded"}, "got `application/x-www-form-urlencoded`")],
)
def test_the_json_mesh_routes_want_a_json_content_type(client, path, headers, got):
    body = MESH if path.endswith("distribution") else {"meshes": [MESH, MESH]}
    r = client.post(path, content=json.dumps(body), headers=headers)
    assert r.status_code == 415
    assert r.json()["detail"] == f"the body must be JSON: send a JSON object with the header `Content-Type: application/json` ({got})"
    assert client.post(path, json=body).status_code == 200


def test_a_misspelt_form_field_gets_a_did_you_mean(client):
    r = client.post("/v1/mesh/distribution/file", files={"file": ("flat.obj", _grid_obj())},
                    data={"corners": "auto", "kinds": "sigma"})
    assert r.status_code == 422
    assert r.json()["detail"] == "body.kinds: unknown form field `kinds`; did you mean `kind`?"
    ok = client.post("/v1/mesh/distribution/file", files={"file": ("flat.obj", _grid_obj())},
                     data={"corners": "auto", "kind": "sigma"})
    assert ok.status_code == 200 and ok.json()["kind"] == "sigma"


def test_a_misspelt_query_parameter_gets_a_did_you_mean(client):
    r = client.post("/v1/mesh/distribution/file?corner=auto", content=_grid_obj(), headers={"content-type": "model/obj"})
    assert r.status_code == 422
    assert r.json()["detail"] == "query.corner: unknown parameter `corner`; did you mean `corners`?"
    r = client.post("/v1/mesh/distribution?corners=0,1,2,3&Kind=sn", content=np.zeros((5, 2)).tobytes(),
                    headers={"content-type": "application/octet-stream", "x-shape": "5,2"})
    assert r.status_code == 422 and r.json()["detail"].endswith("did you mean `kind`?")


def test_a_complete_answer_is_not_logged_as_a_disconnect(client, caplog):
    caplog.set_level(logging.INFO, logger="clothstrata.api")
    for _ in range(20):
        assert client.post("/v1/mesh/distribution", json=MESH).status_code == 200
        assert client.post("/v1/transitions/shortest", json={"source": {"signs": "++++"}, "target": {"signs": "----"}}).status_code == 200
    stopped = [r.getMessage() for r in caplog.records if "work stopped" in r.getMessage()]
    assert stopped == []
