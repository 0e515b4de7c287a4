"""POST /v1/mesh/distribution and /v1/mesh/distance over HTTP."""

from __future__ import annotations


import numpy as np
import pytest

from service.api.examples import _CORNERS, _FOLDED, _GRID

from example_meshes import MESHES  # noqa: E402  (examples/meshes of the repository)
SN5 = ["++++++++++", "+++++++++-", "+++++++---"]


def test_flat_grid_exact_body(client):
    r = client.post("/v1/mesh/distribution", json={"vertices": _GRID, "corners": _CORNERS})
    assert r.status_code == 200
    assert r.json() == {
        "kind": "sn",
        "m": 5,
        "n_vertices": 12,
        "corners": [0, 3, 11, 8],
        "method": "exact",
        "subsets": 8,
        "evaluated": 8,
        "binned": 2,
        "labels": SN5,
        "counts": [0, 2, 0],
        "histogram": [0.0, 1.0, 0.0],
        "zones": [None] * 5 + ["+++++++++-", "+++++++++-"] + [None] * 5,
        "on_wall": [1, 2, 4, 7, 9, 10],
        "on_wall_count": 6,
        "tolerance": 1e-05,
        "tolerance_absolute": pytest.approx(1e-5 * np.hypot(0.6, 0.4)),
        "warnings": [],
        "intervals": None,
        "samples": None,
        "seed": None,
        "note": None,
    }


def test_fold_moves_vertices_to_another_state(client):
    flat = client.post("/v1/mesh/distribution", json={"vertices": _GRID, "corners": _CORNERS, "kind": "sigma"}).json()
    fold = client.post("/v1/mesh/distribution", json={"vertices": _FOLDED, "corners": _CORNERS, "kind": "sigma"}).json()
    assert len(flat["labels"]) == 23 and flat["labels"] == fold["labels"] == sorted(flat["labels"])
    assert fold["on_wall"] != flat["on_wall"]
    assert fold["zones"] != flat["zones"]
    assert sum(fold["counts"]) == fold["binned"] == 12 - 4 - len(fold["on_wall"])


def test_2d_vertices_and_normal(client):
    v2 = [p[:2] for p in _GRID]
    a = client.post("/v1/mesh/distribution", json={"vertices": v2, "corners": _CORNERS}).json()
    b = client.post("/v1/mesh/distribution", json={"vertices": _GRID, "corners": _CORNERS, "normal": [0, 0, 1]}).json()
    assert a == b
    r = client.post("/v1/mesh/distribution", json={"vertices": v2, "corners": _CORNERS, "normal": [0, 0, 1]})
    assert r.status_code == 422 and r.json()["detail"] == "'up' and 'normal' apply to 3D points; 2D points are already in the table plane"


def test_distance(client):
    r = client.post(
        "/v1/mesh/distance",
        json={"meshes": [{"vertices": _GRID, "corners": _CORNERS}, {"vertices": _FOLDED, "corners": _CORNERS}]},
    )
    body = r.json()
    h = np.array(body["histograms"])
    assert body["labels"] == SN5 and h.shape == (2, 3)
    assert body["distances"][0][0] == 0.0 and body["distances"][0][1] == body["distances"][1][0]
    assert body["distances"][0][1] == pytest.approx(float(np.linalg.norm(h[0] - h[1])))
    assert body["binned"][0] == 2 and body["on_wall"][0] == 6


def test_example_meshes_over_http(client):
    meshes = []
    for pose in ("flat", "half_fold"):
        data = np.load(MESHES / f"{pose}.npz")
        meshes.append({"vertices": data["vertices"].tolist(), "corners": data["corners"].tolist()})
    one = client.post("/v1/mesh/distribution", json=meshes[0]).json()
    assert one["n_vertices"] == 629 and one["binned"] + len(one["on_wall"]) == 625
    d = client.post("/v1/mesh/distance", json={"meshes": meshes}).json()
    assert d["histograms"][0] == one["histogram"] and d["distances"][0][1] > 0.5


@pytest.mark.parametrize(
    "body, status, slug, detail",
    [
        ({"vertices": _GRID, "corners": [0, 3, 3, 8]}, 422, "invalid-input", "the 4 corner indices must be distinct; got [0, 3, 3, 8]"),
        ({"vertices": _GRID, "corners": [0, 3, 11, 12]}, 422, "invalid-input", "corner indices must be in 0..11 (0-based); got 12"),
        ({"vertices": _GRID, "corners": [0, 3, 11, -1]}, 422, "invalid-input", "corner indices must be in 0..11 (0-based); got -1"),
        ({"vertices": _GRID, "corners": [0, 3, 11]}, 422, "invalid-request", None),
        ({"vertices": _GRID, "corners": [0, 3, 11, 8.0]}, 422, "invalid-request", None),
        ({"vertices": _GRID, "corners": [0, 3, 11, True]}, 422, "invalid-request", None),
        ({"vertices": _GRID, "corners": _CORNERS, "m": 8}, 422, "invalid-input", None),
        ({"vertices": _GRID, "corners": _CORNERS, "kind": "gamma_mn_5"}, 422, "invalid-input", None),
        ({"vertices": _GRID[:4], "corners": [0, 1, 2, 3]}, 422, "invalid-input",
         "a mesh needs the 4 corners and at least one more vertex; got 4"),
        ({"vertices": [[0, 0], [1, 0], [1, 1], [0, 1, 0], [0.5, 0.5]], "corners": [0, 1, 2, 3]}, 422, "invalid-request", None),
        ({"vertices": [[0, 0], [0, 0], [1, 1], [0, 1], [0.5, 0.5]], "corners": [0, 1, 2, 3]}, 422, "coincident-points",
         "coincident corners: vertices 0 and 1"),
    ],
)
def test_errors(client, body, status, slug, detail):
    r = client.post("/v1/mesh/distribution", json=body)
    assert r.status_code == status, r.text
    assert r.json()["type"] == f"/problems/{slug}"
    if detail:
        assert r.json()["detail"] == detail


def test_distance_error_names_the_mesh(client):
    r = client.post(
        "/v1/mesh/distance",
        json={"meshes": [{"vertices": _GRID, "corners": _CORNERS}, {"vertices": _GRID, "corners": [0, 0, 1, 2]}]},
    )
    assert r.status_code == 422 and r.json()["detail"].startswith("meshes[1]: the 4 corner indices must be distinct")
    assert client.post("/v1/mesh/distance", json={"meshes": []}).status_code == 422
