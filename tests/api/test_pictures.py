"""Pictures: the SVG is parsed and what it shows is checked (vertices per zone, legend, loops)."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest

from service.api.examples import _CORNERS, _GRID

from example_meshes import MESHES  # noqa: E402  (examples/meshes of the repository)
SVG = "{http://www.w3.org/2000/svg}"


def _groups(svg: bytes) -> dict[str, ET.Element]:
    root = ET.fromstring(svg)
    return {g.get("id"): g for g in root.iter(f"{SVG}g") if g.get("id")}


def _markers(group: ET.Element) -> int:
    """Markers drawn in a scatter's group: matplotlib writes one <use> of a shared marker per
    point, or (for few points) one <path> per point."""
    uses = sum(1 for _ in group.iter(f"{SVG}use"))
    return uses or sum(1 for _ in group.iter(f"{SVG}path"))


def _texts(svg: bytes) -> list[str]:
    return ["".join(t.itertext()).strip() for t in ET.fromstring(svg).iter(f"{SVG}text")]


def test_zone_map_draws_each_vertex_in_its_zone(client):
    data = np.load(MESHES / "corner_fold_1.npz")
    body = {"vertices": data["vertices"].tolist(), "corners": data["corners"].tolist(),
            "rest_vertices": data["rest_vertices"].tolist()}
    d = client.post("/v1/mesh/distribution", json={k: body[k] for k in ("vertices", "corners")}).json()
    r = client.post("/v1/pictures/zones", json=body)
    assert r.status_code == 200 and r.headers["content-type"] == "image/svg+xml"
    groups = _groups(r.content)
    for label, count in zip(d["labels"], d["counts"]):
        if count:
            assert _markers(groups[f"zone-{label}"]) == count, label
        else:
            assert f"zone-{label}" not in groups
    assert _markers(groups["on-wall"]) == d["on_wall_count"] > 0
    assert _markers(groups["corners"]) == 4
    texts = _texts(r.content)
    for label, count in zip(d["labels"], d["counts"]):
        if count:
            assert f"{label} ({count})" in texts
    assert f"on a wall ({d['on_wall_count']})" in texts and {"p1", "p2", "p3", "p4"} <= set(texts)
    assert any(t.endswith("rest layout") for t in texts)
    png = client.post("/v1/pictures/zones?format=png", json=body)
    assert png.status_code == 200 and png.headers["content-type"] == "image/png" and png.content[:8] == b"\x89PNG\r\n\x1a\n"


def test_zone_map_of_the_pose_from_above(client):
    r = client.post("/v1/pictures/zones", json={"vertices": _GRID, "corners": _CORNERS})
    groups = _groups(r.content)
    assert _markers(groups["zone-+++++++++-"]) == 2 and _markers(groups["on-wall"]) == 6
    sigma = _groups(client.post("/v1/pictures/zones", json={"vertices": _GRID, "corners": _CORNERS, "kind": "sigma"}).content)
    assert sorted(g for g in sigma if g.startswith("zone-")) == ["zone-+++++++++-", "zone-+++++--+-+"]
    assert any(t.endswith("pose seen from above") for t in _texts(r.content))
    assert client.post("/v1/pictures/zones?format=gif", json={"vertices": _GRID, "corners": _CORNERS}).status_code == 422


def test_state_graph_with_self_loops(client, svc):
    r = client.get("/v1/pictures/state-graph", params={"n": 5, "kind": "sn"})
    assert r.status_code == 200 and r.headers["content-type"] == "image/svg+xml"
    groups = _groups(r.content)
    states = svc.states(5, "sn")["states"]
    nodes = [g for g in groups if g.startswith("node-")]
    loops = [g for g in groups if g.startswith("self-loop-")]
    assert sorted(nodes) == sorted(f"node-{s['label']}" for s in states)
    assert sorted(loops) == sorted(f"self-loop-{s['label']}" for s in states if s["self_loop"]) and len(loops) == 2
    texts = _texts(r.content)
    assert all(s["label"] in texts for s in states)
    assert "state graph, n = 5, sn: 3 states, 2 edges, 2 self-loops (red)" in texts
    assert client.get("/v1/pictures/state-graph", params={"n": 9}).status_code == 404
    assert client.get("/v1/pictures/state-graph", params={"n": 6, "kind": "sigma", "format": "png"}).content[:4] == b"\x89PNG"


def test_distance_heatmap(client):
    poses = ["flat", "corner_fold_1", "half_fold"]
    meshes = []
    for p in poses:
        data = np.load(MESHES / f"{p}.npz")
        meshes.append({"vertices": data["vertices"].tolist(), "corners": data["corners"].tolist()})
    d = client.post("/v1/mesh/distance", json={"meshes": meshes}).json()
    r = client.post("/v1/pictures/distances", json={"meshes": meshes, "names": poses})
    assert r.status_code == 200
    texts = _texts(r.content)
    for i in range(3):
        for j in range(3):
            assert f"{d['distances'][i][j]:.3f}" in texts
    assert set(poses) <= set(texts)
    groups = _groups(r.content)
    assert sum(1 for g in groups if g.startswith("cell-")) == 9
    bad = client.post("/v1/pictures/distances", json={"meshes": meshes, "names": ["a"]})
    assert bad.status_code == 422 and bad.json()["detail"] == "names has 1 entries for 3 meshes"


def test_a_state_graph_too_large_to_draw_is_refused(client, monkeypatch):
    """n = 7 cyclic has 171228 states; the cap is exercised here on n = 6 cyclic (2000)."""
    from service.ops import pictures

    monkeypatch.setattr(pictures, "MAX_PICTURE_STATES", 1999)
    r = client.get("/v1/pictures/state-graph", params={"n": 6, "kind": "cyclic"})
    assert r.status_code == 422 and r.json()["detail"] == (
        "the cyclic state graph of n=6 has 2000 states; a picture draws at most 1999 "
        "(GET /v1/states/graph gives its data, in pages)")
    monkeypatch.setattr(pictures, "MAX_PICTURE_STATES", 2000)
    r = client.get("/v1/pictures/state-graph", params={"n": 6, "kind": "cyclic"})
    assert r.status_code == 200
    groups = _groups(r.content)  # beyond 200 states: one group of nodes, one of loops
    assert "nodes" in groups and "self-loops" in groups and not any(g.startswith("node-") for g in groups)
