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


def _softgym(n_x: int, n_z: int) -> np.ndarray:
    """pyflex.get_positions() of a flat cloth: x, y, z, inverse mass per particle, y up (flat, 4N numbers)."""
    xs, zs = np.meshgrid(np.linspace(-0.3, 0.3, n_x), np.linspace(-0.2, 0.2, n_z))
    return np.column_stack([xs.ravel(), np.full(xs.size, 0.005), zs.ravel(), np.ones(xs.size)]).ravel()


def test_softgym_particles_sent_with_dim_3_are_told_to_send_dim_4(client):
    flat = _softgym(33, 19)  # 627 particles: 2508 numbers, a multiple of 3 (836 "vertices")
    assert flat.size == 2508
    body = {"vertices": flat.tolist(), "dim": 3, "corners": [0, 32, 626, 594], "up": "y"}
    r = client.post("/v1/mesh/distribution", json=body)
    assert r.status_code == 200 and r.json()["n_vertices"] == 836
    assert r.json()["warnings"][0] == (
        "these 2508 numbers look like 627 SoftGym/PyFleX particles (x, y, z, inverse mass: every 4th number is 1), "
        'read here as 836 vertices of 3 numbers; send `"dim": 4, "row_format": "xyzw"` (and `"up": "y"` for SoftGym)'
    )
    right = client.post("/v1/mesh/distribution", json={**body, "dim": 4, "row_format": "xyzw", "corners": [594, 626, 32, 0]})
    assert right.status_code == 200 and right.json()["n_vertices"] == 627 and right.json()["warnings"] == []
    assert right.json()["binned"] == 627 - 4 - right.json()["on_wall_count"]


def test_real_vertices_with_dim_3_get_no_particle_warning(client):
    xs, ys = np.meshgrid(np.linspace(0, 0.6, 8), np.linspace(0, 0.4, 6))  # 48 vertices, 144 numbers
    flat = np.column_stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)]).ravel().tolist()
    r = client.post("/v1/mesh/distribution", json={"vertices": flat, "dim": 3, "corners": [0, 7, 47, 40]})
    assert r.status_code == 200 and r.json()["warnings"] == []


def test_corners_in_bowtie_order_get_a_warning(svc):
    v = np.array([[0, 0], [4, 0], [4, 3], [0, 3], [1, 1], [3, 2]], dtype=float)
    assert svc.mesh_distribution(v, [0, 1, 2, 3])["warnings"] == []
    assert svc.mesh_distribution(v, [0, 2, 1, 3])["warnings"] == [
        "the corners [0, 2, 1, 3] are not in order around the cloth: the quadrilateral p1 p2 p3 p4 crosses itself "
        "(a bowtie; their signs are -++-); in order, counter-clockwise from p1, they are [0, 1, 2, 3]"
    ]


def test_mesh_distance_and_its_picture_take_paths(svc, tmp_path):
    (tmp_path / "flat.obj").write_bytes(_grid_obj())
    v = np.array([line.split()[1:] for line in _grid_obj().decode().splitlines() if line.startswith("v ")], dtype=float)
    right = v[:, 0] > 0.3
    v[right, 2] = (v[right, 0] - 0.3) * 0.95  # the right half turned up by 108 degrees, over the left
    v[right, 0] = 0.3 - (v[right, 0] - 0.3) * 0.31
    np.savez(tmp_path / "folded.npz", vertices=v, corners=np.array([0, 6, 34, 28]))
    d = svc.mesh_distance([{"vertices": tmp_path / "flat.obj", "corners": "auto"}, str(tmp_path / "folded.npz")], kind="sigma")
    assert len(d["distances"]) == 2 and d["distances"][0][0] == 0 and d["distances"][0][1] > 0
    assert svc.mesh_distance([tmp_path / "flat.obj"], kind="sigma", corners="auto")["binned"] == [d["binned"][0]]
    svg = svc.distances_picture([tmp_path / "flat.obj", tmp_path / "flat.obj"], corners="auto")
    assert svg.startswith(b"<?xml") and b"cell-0-1" in svg


def test_the_server_log_says_where_it_listens(api_store_n5):
    import os
    import socket
    import subprocess
    import sys
    import time

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    env = {k: v for k, v in os.environ.items() if not k.startswith("CLOTHSTRATA_")}
    proc = subprocess.Popen(
        [sys.executable, "-c", "import sys; from service.api.server import run, settings_for; "
         "run(settings_for('127.0.0.1', int(sys.argv[1]), sys.argv[2], workers=1))", str(port), str(api_store_n5)],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )
    try:
        deadline, lines = time.monotonic() + 60, []
        while time.monotonic() < deadline and not any("store loaded" in x for x in lines):
            lines.append(proc.stdout.readline())
        assert any(f'"msg":"listening on http://127.0.0.1:{port}"' in x for x in lines), lines
    finally:
        proc.terminate()
        proc.wait(timeout=10)


def test_a_start_without_pyc_files_says_so(monkeypatch, tmp_path):
    import importlib.util

    from service.api import server

    monkeypatch.setattr(server.sys, "dont_write_bytecode", True)
    monkeypatch.setattr(importlib.util, "cache_from_source", lambda path: str(tmp_path / "missing.pyc"))
    assert server.bytecode_warning().startswith("no compiled .pyc files and PYTHONDONTWRITEBYTECODE is set")
    (tmp_path / "missing.pyc").write_bytes(b"")
    assert server.bytecode_warning() is None
    monkeypatch.setattr(server.sys, "dont_write_bytecode", False)
    (tmp_path / "missing.pyc").unlink()
    assert server.bytecode_warning() is None


@pytest.mark.parametrize("unit", [1.0, 1000.0, 1e-3])
def test_tolerance_means_the_same_in_any_unit(client, unit):
    """`tolerance` is relative to the points' size on classify as on the mesh routes: the same
    cloth in metres and in millimetres gets the same answer."""
    cloth = np.array([[0, 0], [0.6, 0], [0.6, 0.4], [0, 0.4], [0.3, 0.0004]]) * unit  # p5 0.4 mm above an edge
    one = client.post("/v1/classify", json={"points": cloth.tolist(), "tolerance": 1e-3}).json()
    assert one["degenerate"] == [[1, 2, 5]] and one["stratum"] is None
    clear = client.post("/v1/classify", json={"points": cloth.tolist(), "tolerance": 1e-4}).json()
    assert clear["degenerate"] == [] and clear["stratum"]["signs"] == one["signs"]
    batch = client.post("/v1/classify", json={"configurations": [cloth.tolist()] * 2, "tolerance": 1e-3}).json()
    assert [r["degenerate"] for r in batch["results"]] == [[[1, 2, 5]]] * 2
    hidden = client.post("/v1/classify", json={"points": [*cloth[:4].tolist(), cloth[4].tolist(), None], "tolerance": 1e-3}).json()
    assert hidden["degenerate"] == [[1, 2, 5]]
    mesh = client.post("/v1/mesh/distribution", json={"vertices": cloth.tolist(), "corners": [0, 1, 2, 3], "tolerance": 1e-3}).json()
    assert mesh["on_wall"] == [4]


@pytest.mark.parametrize("fmt", ["obj", "npz", "npy"])
def test_a_nan_in_a_mesh_file_names_the_vertex(client, fmt):
    import io

    v = np.array([line.split()[1:] for line in _grid_obj().decode().splitlines() if line.startswith("v ")], dtype=float)
    v[9, 1] = np.nan
    if fmt == "obj":
        data = "".join(f"v {x} {y} {z}\n" for x, y, z in v).encode()
    else:
        buf = io.BytesIO()
        np.savez(buf, vertices=v) if fmt == "npz" else np.save(buf, v)
        data = buf.getvalue()
    r = client.post("/v1/mesh/distribution/file", files={"file": (f"cloth.{fmt}", data)}, data={"corners": "0,6,34,28"})
    assert r.status_code == 422
    assert r.json()["detail"].startswith("vertex 9 (0-based) is not finite: [0.2, nan, 0.0]")
