"""Mesh bodies as arrays (nested, flat, binary, .npy), the tolerance, and corner-index errors."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest

from service.api.examples import _CORNERS, _GRID

from example_meshes import MESHES  # noqa: E402  (examples/meshes of the repository)


def _obj_vertices(path: Path) -> np.ndarray:
    return np.array([line.split()[1:4] for line in path.read_text().splitlines() if line.startswith("v ")], float)


def test_flat_and_nested_and_binary_bodies_agree(client):
    want = client.post("/v1/mesh/distribution", json={"vertices": _GRID, "corners": _CORNERS}).json()
    flat = [x for row in _GRID for x in row]
    assert client.post("/v1/mesh/distribution", json={"vertices": flat, "dim": 3, "corners": _CORNERS}).json() == want
    raw = np.asarray(_GRID, dtype="<f8").tobytes()
    r = client.post("/v1/mesh/distribution?corners=0,3,11,8", content=raw,
                    headers={"content-type": "application/octet-stream", "x-shape": "12,3"})
    assert r.status_code == 200, r.text
    assert r.json() == want
    r32 = client.post("/v1/mesh/distribution?corners=0,3,11,8&tolerance=1e-5", content=np.asarray(_GRID, "<f4").tobytes(),
                      headers={"content-type": "application/octet-stream", "x-shape": "12,3", "x-dtype": "float32"})
    assert r32.status_code == 200 and r32.json()["counts"] == want["counts"]
    buf = io.BytesIO()
    np.save(buf, np.asarray(_GRID))
    r = client.post("/v1/mesh/distribution?corners=0,3,11,8&kind=sn&m=5", content=buf.getvalue(),
                    headers={"content-type": "application/x-npy"})
    assert r.status_code == 200 and r.json() == want


@pytest.mark.parametrize(
    "query, headers, body, detail",
    [
        ("corners=0,3,11,8", {}, b"\0" * 288, "header.x-shape: an application/octet-stream body needs the header X-Shape: N,2 or N,3 (N,4 with row_format=xyzw)"),
        ("corners=0,3,11,8", {"x-shape": "12,3"}, b"\0" * 100,
         "header.x-shape: X-Shape 12,3 with float64 needs 288 bytes (d = 2, 3 or 4); the body has 100"),
        ("", {"x-shape": "12,3"}, b"\0" * 288, "query.corners: field required: corners=c1,c2,c3,c4 (0-based)"),
        ("corners=0,3,11", {"x-shape": "12,3"}, b"\0" * 288, "query.corners: corners needs 4 vertex indices; got 3"),
        ("corners=0,3,11,8&m=five", {"x-shape": "12,3"}, b"\0" * 288, "query.m: m='five' is not a number"),
        ("corners=0,3,11,8&colour=red", {"x-shape": "12,3"}, b"\0" * 288, "query.colour: unknown parameter `colour`; the parameters here are `up`, `normal`, `row_format`, `kind`, `m`, `tolerance`, `method`, `samples`, `seed`, `corners`, `format`"),
    ],
)
def test_binary_body_errors(client, query, headers, body, detail):
    r = client.post(f"/v1/mesh/distribution?{query}", content=body,
                    headers={"content-type": "application/octet-stream", **headers})
    assert r.status_code == 422, r.text
    assert r.json()["type"] == "/problems/invalid-request" and r.json()["detail"] == detail


def test_flat_list_needs_dim_and_malformed_json(client):
    r = client.post("/v1/mesh/distribution", json={"vertices": [0.0] * 36, "corners": _CORNERS})
    assert r.status_code == 422 and r.json()["detail"] == "body.vertices: a flat vertices list needs `dim` (2 or 3): the length of each row"
    r = client.post("/v1/mesh/distribution", json={"vertices": [0.0] * 35, "dim": 3, "corners": _CORNERS})
    assert r.json()["detail"] == "body.vertices: a flat vertices list of 35 numbers is not a multiple of dim=3"
    r = client.post("/v1/mesh/distribution", content=b'{"vertices": [[0, 1]', headers={"content-type": "application/json"})
    assert r.status_code == 400 and r.json()["type"] == "/problems/malformed-json"
    r = client.post("/v1/mesh/distribution", json={"vertices": [[0, "1"]] * 6, "corners": _CORNERS})
    assert r.status_code == 422 and r.json()["type"] == "/problems/invalid-request"


def test_tolerance_is_relative_to_the_cloth_size(client):
    """Scaling the cloth (metres -> millimetres) changes no zone: the tolerance scales with it."""
    g = np.asarray(_GRID)
    g[1, 1] = 2e-6  # 2 um inside the bottom edge (the tolerance is 7.2 um here)
    a = client.post("/v1/mesh/distribution", json={"vertices": g.tolist(), "corners": _CORNERS}).json()
    b = client.post("/v1/mesh/distribution", json={"vertices": (g * 1000).tolist(), "corners": _CORNERS}).json()
    assert 1 in a["on_wall"] and a["zones"] == b["zones"] and a["on_wall"] == b["on_wall"]
    assert b["tolerance_absolute"] == pytest.approx(1000 * a["tolerance_absolute"])
    exact = client.post("/v1/mesh/distribution", json={"vertices": g.tolist(), "corners": _CORNERS, "tolerance": 0}).json()
    assert 1 not in exact["on_wall"] and exact["zones"][1] == "+++++++++-"
    r = client.post("/v1/mesh/distribution", json={"vertices": _GRID, "corners": _CORNERS, "tolerance": -1})
    assert r.status_code == 422


def test_flat_cloth_npz_and_obj_agree_under_the_default(client):
    data = np.load(MESHES / "flat.npz")
    corners = data["corners"].tolist()
    obj = _obj_vertices(MESHES / "flat.obj")
    answers = {}
    for name, v in (("npz", data["vertices"]), ("obj", obj)):
        for tol in (None, 0):
            body = {"vertices": v.tolist(), "corners": corners} | ({} if tol is None else {"tolerance": tol})
            answers[name, tol] = client.post("/v1/mesh/distribution", json=body).json()
    npz, objd = answers["npz", None], answers["obj", None]
    # every border vertex (2 x (35 + 15)) and the 5 grid points on the diagonals are on walls
    assert npz["counts"] == objd["counts"] == [0, 520, 0]
    assert npz["on_wall_count"] == objd["on_wall_count"] == 105
    assert npz["zones"] == objd["zones"] and npz["on_wall"] == objd["on_wall"]
    # with exact signs only, float noise decides: the two files hold the same 6-decimal numbers, on walls
    assert answers["npz", 0]["counts"] == answers["obj", 0]["counts"] == [0, 520, 0]
    assert answers["npz", 0]["on_wall_count"] == answers["obj", 0]["on_wall_count"] == 105
    # noise of 1e-9 m: the default tolerance still puts the border on walls, exact signs do not
    noisy = data["vertices"] + np.random.default_rng(0).normal(0, 1e-9, data["vertices"].shape)
    body = {"vertices": noisy.tolist(), "corners": corners}
    assert client.post("/v1/mesh/distribution", json=body).json()["counts"] == [0, 520, 0]
    exact = client.post("/v1/mesh/distribution", json=body | {"tolerance": 0}).json()
    assert exact["on_wall_count"] == 0 and sum(exact["counts"]) == 625


def test_corners_that_look_one_based(client):
    data = np.load(MESHES / "flat.npz")
    v = data["vertices"].tolist()
    one_based = (data["corners"] + 1).tolist()  # [1, 613, 629, 17]: 629 is out of range
    r = client.post("/v1/mesh/distribution", json={"vertices": v, "corners": one_based})
    assert r.status_code == 422
    assert r.json()["detail"] == (
        "corner indices must be in 0..628 (0-based); got 629; indices are 0-based and these look 1-based: "
        "did you mean [0, 612, 628, 16]?"
    )
    r = client.post("/v1/mesh/distribution", json={"vertices": v, "corners": [1, 2, 3, 4]})
    body = r.json()
    assert r.status_code == 200 and body["binned"] == 0 and body["on_wall_count"] == 625
    assert body["warnings"] == [
        "three of the 4 corners lie on a line (or within the tolerance of one), so every vertex is on a wall; "
        "the corner indices look 1-based (indices are 0-based)"
    ]


def test_up_axis_and_softgym_rows(client):
    """The same cloth in a y-up frame (SoftGym: x, y up, z; x, -z is seen from above) and as
    N x 4 particle rows gives the same zones; rows of 4 without row_format are refused."""
    want = client.post("/v1/mesh/distribution", json={"vertices": _GRID, "corners": _CORNERS}).json()
    g = np.asarray(_GRID)
    y_up = np.stack([g[:, 0], g[:, 2], -g[:, 1]], axis=1)
    got = client.post("/v1/mesh/distribution", json={"vertices": y_up.tolist(), "corners": _CORNERS, "up": "y"}).json()
    assert got["zones"] == want["zones"] and got["warnings"] == []
    rows = np.concatenate([y_up, np.ones((len(g), 1))], axis=1)
    got = client.post("/v1/mesh/distribution", json={"vertices": rows.tolist(), "corners": _CORNERS, "up": "y", "row_format": "xyzw"}).json()
    assert got["zones"] == want["zones"]
    r = client.post("/v1/mesh/distribution?corners=0,3,11,8&up=y&row_format=xyzw", content=rows.astype("<f8").tobytes(),
                    headers={"content-type": "application/octet-stream", "x-shape": "12,4"})
    assert r.status_code == 200 and r.json()["zones"] == want["zones"]
    r = client.post("/v1/mesh/distribution", json={"vertices": rows.tolist(), "corners": _CORNERS})
    assert r.status_code == 422 and r.json()["detail"].startswith('rows of 4 numbers: pass "row_format": "xyzw"')
    lumpy = y_up + np.outer(np.arange(len(g)) % 3, [0, 1e-3, 0])  # a few mm of height: no coincident corners from z
    wrong = client.post("/v1/mesh/distribution", json={"vertices": lumpy.tolist(), "corners": _CORNERS}).json()
    assert wrong["warnings"][0].endswith("did you mean up: y (or -y)?")
    r = client.post("/v1/mesh/distribution", json={"vertices": _GRID, "corners": _CORNERS, "up": "y", "normal": [0, 1, 0]})
    assert r.status_code == 422
