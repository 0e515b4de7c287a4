"""POST /v1/mesh/plans and /v1/pictures/mesh-plan: plans between distributions (Fig 14)."""

from __future__ import annotations

import numpy as np
import pytest

from cloth_grid import grid_cloth
from example_meshes import MESHES, SHARED

V, F, C = grid_cloth()
BODY = {"vertices": V.tolist(), "faces": F.tolist(), "corners": C, "kind": "sigma"}


def _target_of_corner_fold_2(svc, folder):
    """corner_fold_2's distribution (a simulated cloth: p1 carried 40 % along the diagonal), and
    how far the ideal 40 % corner fold of the generated flat cloth is from it."""
    ideal = svc.apply_primitive(V, C, {"type": "corner-fold", "corner": 1, "to": [-0.06, -0.04]}, kind="sigma", faces=F)
    real = svc.mesh_distribution(str(folder / "corner_fold_2.npz"), None, kind="sigma")
    counts = {lab: n for lab, n in zip(real["labels"], real["counts"]) if n}
    ideal_distance = float(np.linalg.norm(np.subtract(ideal["distribution"]["counts"], real["counts"])))
    return counts, ideal_distance


@pytest.fixture(params=["examples", "shared"])
def folder(request):
    """The repository's own simulated poses (always there), and ../shared/meshes when it exists."""
    if request.param == "examples":
        return MESHES
    if SHARED is None:
        pytest.skip("no ../shared/meshes beside the repository (examples/meshes is always checked)")
    return SHARED


def test_plan_to_a_corner_fold_finds_one_corner_fold_at_least_as_close_as_the_ideal_one(client, svc, folder):
    counts, ideal_distance = _target_of_corner_fold_2(svc, folder)
    r = client.post("/v1/mesh/plans", json={**BODY, "target": {"counts": counts}, "max_steps": 1, "primitives": ["corner-fold"]})
    assert r.status_code == 200, r.text
    plan = r.json()
    assert len(plan["steps"]) == 1 and plan["steps"][0]["primitive"]["type"] == "corner-fold"
    assert plan["steps"][0]["primitive"]["corner"] == 1
    assert plan["distance"] <= ideal_distance
    assert plan["search"]["candidates_per_step"][0] >= 480
    step = plan["steps"][0]
    assert step["distance"] == plan["distance"]
    got = np.array(step["distribution"]["counts"])
    want = np.zeros(len(step["distribution"]["labels"]))
    for lab, n in counts.items():
        want[step["distribution"]["labels"].index(lab)] = n
    assert float(np.linalg.norm(got - want)) == pytest.approx(plan["distance"])
    # the step's pose is what /v1/mesh/apply predicts for its primitive
    again = client.post("/v1/mesh/apply", json={**BODY, "primitive": step["primitive"]}).json()
    assert again["vertices"] == step["vertices"] and again["distribution"]["counts"] == step["distribution"]["counts"]
    # with every primitive type and more steps, never farther
    more = client.post("/v1/mesh/plans", json={**BODY, "target": {"counts": counts}, "max_steps": 2}).json()
    assert more["distance"] <= plan["distance"]


def test_goals(client):
    r = client.post("/v1/mesh/plans", json={**BODY, "target": {"goal": "corner-fold"}, "max_steps": 2}).json()
    assert r["reached"] and r["distance"] == 0.0 and len(r["steps"]) == 1  # one grid corner fold is the goal itself
    assert r["target"]["primitives"] == [{"type": "corner-fold", "corner": 1, "to": pytest.approx([-0.06, -0.04])}]
    half = client.post("/v1/mesh/plans", json={**BODY, "target": {"goal": "half-fold"}, "max_steps": 1}).json()
    assert half["target"]["degenerate"] and half["target"]["alternatives"] >= 2
    assert "the goal half-fold lays a corner exactly on a corner or a wall" in half["warnings"][-1]
    assert half["distance"] < half["start_distance"]


def test_target_mesh_is_its_distribution(client, svc):
    fold = svc.apply_primitive(V, C, {"type": "fold", "line": [[0.1, 0.2], [0.15, -0.2]]}, kind="sigma", faces=F)
    r = client.post("/v1/mesh/plans", json={**BODY, "target": {"vertices": fold["vertices"]}, "max_steps": 1}).json()
    assert r["target"] == {"kind": "mesh", "counts": fold["distribution"]["counts"]}
    assert r["distance"] <= r["start_distance"]


@pytest.mark.parametrize("extra, detail", [
    ({"target": {"counts": {"+++": 3}}}, "target label '+++' has 3 signs; a state label of m = 5 has 10 (was the target computed with another m?)"),
    ({"target": {"counts": {"+-+-+-+-+-": 3}}}, "target label '+-+-+-+-+-' is no sigma state of m = 5 (was the target computed with another kind?)"),
    ({"target": {"goal": "half-fold"}, "m": 6}, "plans score the m = 5 distribution (one zone per vertex); got m=6"),
])
def test_bad_targets_are_422_saying_what_to_change(client, extra, detail):
    r = client.post("/v1/mesh/plans", json={**BODY, **extra})
    assert r.status_code == 422 and r.json()["type"] == "/problems/invalid-input"
    assert detail in r.json()["detail"]


@pytest.mark.parametrize("extra", [
    {"target": {"goal": "fold-in-three"}},
    {"target": {"goal": "half-fold"}, "max_steps": 7},
    {"target": {"goal": "half-fold"}, "primitives": ["twist"]},
    {"target": {"goal": "half-fold"}, "model": "mujoco"},
    {"target": {}},
])
def test_schema_errors_are_422(client, extra):
    r = client.post("/v1/mesh/plans", json={**BODY, **extra})
    assert r.status_code == 422 and r.json()["type"] == "/problems/invalid-request"


_SV, _SF, _SC = grid_cloth(nx=13, ny=9)
SMALL = {"vertices": _SV.tolist(), "faces": _SF.tolist(), "corners": _SC, "kind": "sigma"}


def test_plan_picture(client):
    r = client.post("/v1/pictures/mesh-plan", json={**SMALL, "target": {"goal": "corner-fold"}, "max_steps": 1, "title": "towel"})
    assert r.status_code == 200 and r.headers["content-type"] == "image/svg+xml"
    svg = r.text
    for gid in ("histogram-0", "histogram-1", "corner-0-p1", "corner-1-p4", "on-wall-0"):
        assert f'id="{gid}"' in svg, gid
    assert "towel" in svg
    png = client.post("/v1/pictures/mesh-plan?format=png", json={**SMALL, "target": {"goal": "corner-fold"}, "max_steps": 1})
    assert png.status_code == 200 and png.content[:8] == b"\x89PNG\r\n\x1a\n"
    long = client.post("/v1/pictures/mesh-plan", json={**SMALL, "target": {"goal": "corner-fold"}, "title": "x" * 201})
    assert long.status_code == 422


def test_plan_picture_is_bounded(client):
    v, f, c = grid_cloth(nx=100, ny=50)
    r = client.post("/v1/pictures/mesh-plan", json={"vertices": v.tolist(), "corners": c, "target": {"goal": "corner-fold"},
                                                   "max_steps": 6})
    assert r.status_code == 413 and "a plan's picture draws at most 20,000 vertex markers" in r.json()["detail"]
    r = client.post("/v1/pictures/mesh-plan", json={**SMALL, "target": {"goal": "corner-fold"}, "title": "two\nlines"})
    assert r.status_code == 422 and "one printable line" in r.json()["detail"]


def test_plans_refuse_meshes_too_large_to_search(client):
    v, f, c = grid_cloth(nx=101, ny=100)
    r = client.post("/v1/mesh/plans", json={"vertices": v.tolist(), "corners": c, "target": {"goal": "corner-fold"}})
    assert r.status_code == 413 and "a plan scores thousands of poses of the mesh: at most 10,000 vertices" in r.json()["detail"]
