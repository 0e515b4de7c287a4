"""POST /v1/mesh/apply and /v1/mesh/apply/file: primitives on a mesh, over HTTP and in process."""

from __future__ import annotations

import io
import sys
import types

import numpy as np
import pytest

from cloth_grid import grid_cloth
from example_meshes import MESHES, SHARED

V, F, C = grid_cloth()
BODY = {"vertices": V.tolist(), "faces": F.tolist(), "corners": C, "kind": "sigma"}
CORNER_FOLD = {"type": "corner-fold", "corner": 1, "to": [-0.06, -0.04]}  # p1 40 % along the diagonal


def _problem(r, status: int, slug: str, detail: str | None = None) -> dict:
    assert r.status_code == status, r.text
    assert r.headers["content-type"] == "application/problem+json"
    body = r.json()
    assert body["type"] == f"/problems/{slug}"
    if detail is not None:
        assert detail in body["detail"], body["detail"]
    return body


def test_corner_fold_over_http_is_the_in_process_answer(client, svc):
    r = client.post("/v1/mesh/apply", json={**BODY, "primitive": CORNER_FOLD})
    assert r.status_code == 200, r.text
    got = r.json()
    want = svc.apply_primitive(V, C, CORNER_FOLD, kind="sigma", faces=F)
    assert got["distribution"]["counts"] == want["distribution"]["counts"]
    assert got["before"] == want["before"] and got["distance"] == pytest.approx(want["distance"])
    assert np.allclose(got["vertices"], want["vertices"])
    # the corner lies where it was laid, one layer up; 66 vertices turned over, 22 crease edges
    assert np.allclose(got["vertices"][C[0]][:2], [-0.06, -0.04]) and got["vertices"][C[0]][2] > V[0, 2]
    assert got["moved"] == 66 and got["crease_edges"] == 22
    assert got["degenerate"] == [] and got["nearby"] is None and got["warnings"] == []
    before = np.array(got["before"])
    after = np.array(got["distribution"]["counts"])
    assert got["distance"] == pytest.approx(float(np.linalg.norm(after - before)))
    assert [c["label"] for c in got["changes"]] == got["distribution"]["labels"]
    assert [c["before"] for c in got["changes"]] == got["before"] and [c["after"] for c in got["changes"]] == after.tolist()
    assert got["details"]["model"] == "ideal" and got["details"]["thickness"] == pytest.approx(0.005 * np.hypot(0.6, 0.4))
    # the new pose's distribution is what /v1/mesh/distribution says of it
    d = client.post("/v1/mesh/distribution", json={"vertices": got["vertices"], "corners": C, "kind": "sigma"}).json()
    assert d["counts"] == got["distribution"]["counts"] and d["zones"] == got["distribution"]["zones"]


def test_half_fold_is_degenerate_and_says_what_is_just_off_it(client):
    r = client.post("/v1/mesh/apply", json={**BODY, "kind": "sn", "primitive": {"type": "fold", "line": [[0, -0.2], [0, 0.2]]},
                                           "noise": {"samples": 100, "seed": 1}})
    got = r.json()
    assert got["degenerate"] == ["p1 lands on p2", "p3 lands on p4"]
    assert got["distribution"]["binned"] == 0  # every vertex is on a wall at the degenerate point
    assert "the prediction is unstable: p1 lands on p2, p3 lands on p4" in got["warnings"][0]
    near = got["nearby"]
    assert near["samples"] == 100 and near["seed"] == 1 and near["sigma"] == pytest.approx(1e-3 * np.hypot(0.6, 0.4))
    assert sum(o["p"] for o in near["outcomes"]) == pytest.approx(1.0)
    assert [o["p"] for o in near["outcomes"]] == sorted((o["p"] for o in near["outcomes"]), reverse=True)
    assert len(near["outcomes"]) >= 2  # just off the point the corners end in several strata
    for o in near["outcomes"]:
        assert o["interval"][0] <= o["p"] <= o["interval"][1] and len(o["corner_signs"]) == 4
    mix = np.average([o["histogram"] for o in near["outcomes"]], axis=0, weights=[o["p"] for o in near["outcomes"]])
    assert near["histogram"] == pytest.approx(mix.tolist())
    again = client.post("/v1/mesh/apply", json={**BODY, "kind": "sn", "primitive": {"type": "fold", "line": [[0, -0.2], [0, 0.2]]},
                                               "noise": {"samples": 100, "seed": 1}}).json()
    assert again["nearby"] == near


def test_flip_and_pick_place_of_a_corner(client):
    flip = client.post("/v1/mesh/apply", json={**BODY, "primitive": {"type": "flip", "axis": [[0, 0], [1, 0]]}}).json()
    v = np.array(flip["vertices"])
    assert np.allclose(v[:, 1], -V[:, 1]) and flip["moved"] == V.shape[0] and flip["crease_edges"] == 0
    pp = client.post("/v1/mesh/apply", json={**BODY, "primitive": {"type": "pick-place", "vertex": C[0], "to": [-0.06, -0.04]}}).json()
    cf = client.post("/v1/mesh/apply", json={**BODY, "primitive": CORNER_FOLD}).json()
    assert pp["vertices"] == cf["vertices"] and pp["distribution"] == cf["distribution"]


def test_fold_line_missing_the_cloth_warns(client):
    r = client.post("/v1/mesh/apply", json={**BODY, "primitive": {"type": "fold", "line": [[1, 0], [1, -1]]}}).json()
    assert r["warnings"] == ["the fold line misses the cloth: no vertex lies left of it, so nothing moved"]
    assert r["distance"] == 0.0 and r["moved"] == 0


def test_y_up_frame_comes_back_in_its_frame(client):
    vy = np.c_[V[:, 0], V[:, 2], -V[:, 1]]  # the same cloth with y up (SoftGym): (x, -z) is the table plane
    r = client.post("/v1/mesh/apply", json={"vertices": vy.tolist(), "corners": C, "up": "y", "kind": "sigma", "primitive": CORNER_FOLD})
    z = client.post("/v1/mesh/apply", json={**BODY, "primitive": CORNER_FOLD}).json()
    got = r.json()
    assert got["distribution"]["counts"] == z["distribution"]["counts"]
    back = np.array(got["vertices"])
    assert np.allclose(back[:, [0, 2, 1]] * [1, -1, 1], z["vertices"])


@pytest.mark.parametrize("primitive, detail", [
    ({"type": "fold", "line": [[0.1, 0.1], [0.1, 0.1]]}, "fold line is two equal points [0.1, 0.1]: a line needs two distinct points"),
    ({"type": "corner-fold", "corner": 5, "to": [0, 0]}, "corner is 1, 2, 3 or 4"),
    ({"type": "corner-fold", "corner": 2, "to": [9.0, 0.0]}, "`to` [9.0, 0.0] is 8.7 off the cloth's bounding box"),
    ({"type": "pick-place", "vertex": 300, "to": [0, 0]}, "pick-place of vertex 300, which is not a corner, needs a physical model"),
    ({"type": "pick-place", "vertex": 5000, "to": [0, 0]}, "vertex must be a vertex index in 0..628"),
])
def test_bad_primitives_are_422_saying_what_to_change(client, primitive, detail):
    _problem(client.post("/v1/mesh/apply", json={**BODY, "primitive": primitive}), 422, "invalid-input", detail)


def test_schema_errors_are_422(client):
    body = _problem(client.post("/v1/mesh/apply", json={**BODY, "primitive": {"type": "fold", "line": [[0, 0]]}}), 422, "invalid-request")
    assert body["errors"][0]["loc"][:3] == ["body", "primitive", "fold"]
    _problem(client.post("/v1/mesh/apply", json={**BODY, "primitive": CORNER_FOLD, "model": "bullet"}), 422, "invalid-request")
    _problem(client.post("/v1/mesh/apply", json=BODY), 422, "invalid-request")


def _fake_sim(monkeypatch, apply_mujoco=None):
    mod = types.ModuleType("service.sim")

    class SimUnavailable(Exception):
        pass

    class SimTimeout(Exception):
        pass

    mod.SimUnavailable, mod.SimTimeout = SimUnavailable, SimTimeout
    if apply_mujoco is not None:
        mod.apply_mujoco = lambda *a, **k: apply_mujoco(mod, *a, **k)
    monkeypatch.setitem(sys.modules, "service.sim", mod)
    import service

    monkeypatch.setattr(service, "sim", mod, raising=False)
    return mod


def test_mujoco_without_the_simulator_is_501_saying_how_to_install(client, monkeypatch):
    def missing(mod, *args, **kwargs):
        raise mod.SimUnavailable("the mujoco package is not installed")

    _fake_sim(monkeypatch, missing)
    body = _problem(client.post("/v1/mesh/apply", json={**BODY, "primitive": CORNER_FOLD, "model": "mujoco"}), 501,
                    "simulator-unavailable", "pip install 'clothstrata[sim]'")
    assert "the mujoco package is not installed" in body["detail"]
    _fake_sim(monkeypatch)  # a service.sim without apply_mujoco at all
    _problem(client.post("/v1/mesh/apply", json={**BODY, "primitive": CORNER_FOLD, "model": "mujoco"}), 501,
             "simulator-unavailable", "pip install 'clothstrata[sim]'")


def test_mujoco_needs_faces(client):
    no_faces = {k: v for k, v in BODY.items() if k != "faces"}
    _problem(client.post("/v1/mesh/apply", json={**no_faces, "primitive": CORNER_FOLD, "model": "mujoco"}), 422, "invalid-input",
             "model mujoco simulates the cloth's triangles, and this mesh has none: send `faces`")


def test_mujoco_result_and_timeout_are_mapped(client, svc, monkeypatch):
    seen = {}

    def settle(mod, vertices, faces, rest, corners, primitive, params=None, deadline=None):
        seen.update(corners=corners, primitive=primitive, params=params, deadline=deadline, rest=rest)
        out = np.array(vertices, dtype=np.float64)
        out[corners[0], :2] = primitive["to"]
        return types.SimpleNamespace(vertices=out, settled=True, info={"mujoco_version": "test", "params": params or {},
                                                                         "warnings": ["a grasp slipped"]})

    _fake_sim(monkeypatch, settle)
    r = client.post("/v1/mesh/apply", json={**BODY, "primitive": CORNER_FOLD, "model": "mujoco", "params": {"timestep": 0.002}})
    got = r.json()
    assert r.status_code == 200, r.text
    assert got["details"]["approximate"] is True and got["details"]["settled"] is True
    assert got["details"]["simulator"] == {"mujoco_version": "test", "params": {"timestep": 0.002}, "warnings": ["a grasp slipped"]}
    assert got["warnings"] == ["simulator: a grasp slipped"]
    assert seen["corners"] == C and seen["primitive"] == CORNER_FOLD and seen["deadline"] is not None and seen["rest"] is None
    assert np.allclose(got["vertices"][C[0]], [-0.06, -0.04, V[0, 2]])
    in_process = svc.apply_primitive(V, C, CORNER_FOLD, model="mujoco", faces=F, kind="sigma")
    assert seen["deadline"] is None and in_process["distribution"]["counts"] == got["distribution"]["counts"]

    def late(mod, *args, **kwargs):
        raise mod.SimTimeout("past the deadline")

    _fake_sim(monkeypatch, late)
    _problem(client.post("/v1/mesh/apply", json={**BODY, "primitive": CORNER_FOLD, "model": "mujoco"}), 504, "deadline-exceeded")


def test_file_variant(client):
    buf = io.BytesIO()
    np.savez(buf, vertices=V, faces=F, corners=np.array(C))
    files = {"file": ("flat.npz", buf.getvalue(), "application/octet-stream")}
    r = client.post("/v1/mesh/apply/file", files=files, data={"primitive": '{"type": "corner-fold", "corner": 1, "to": [-0.06, -0.04]}',
                                                              "kind": "sigma"})
    assert r.status_code == 200, r.text
    j = client.post("/v1/mesh/apply", json={**BODY, "primitive": CORNER_FOLD}).json()
    assert r.json()["distribution"]["counts"] == j["distribution"]["counts"]
    _problem(client.post("/v1/mesh/apply/file", files=files, data={"primitive": "{not json"}), 422, "invalid-request")
    _problem(client.post("/v1/mesh/apply/file", files=files, data={"kind": "sn"}), 422, "invalid-request")


@pytest.mark.parametrize("where", ["examples", "shared"])
def test_ideal_corner_folds_against_the_simulated_poses(svc, where):
    """The ideal corner folds predict most of the change of a simulated one: closer to it than
    the flat cloth is (examples/meshes always; ../shared/meshes when it is beside the repository)."""
    folder = MESHES if where == "examples" else SHARED
    if folder is None:
        pytest.skip("no ../shared/meshes beside the repository (examples/meshes is always checked)")
    flat = np.load(folder / "flat.npz")
    c = flat["corners"].tolist()
    p1, p3 = flat["vertices"][c[0], :2], flat["vertices"][c[2], :2]
    for name, frac in (("corner_fold_1", 0.2), ("corner_fold_2", 0.4)):
        real = svc.mesh_distribution(str(folder / f"{name}.npz"), None, kind="sigma")
        ideal = svc.apply_primitive(str(folder / "flat.npz"), None, {"type": "corner-fold", "corner": 1,
                                                                     "to": (p1 + frac * (p3 - p1)).tolist()}, kind="sigma")
        d = float(np.linalg.norm(np.subtract(ideal["distribution"]["counts"], real["counts"])))
        flat_d = float(np.linalg.norm(np.subtract(ideal["before"], real["counts"])))
        assert 0 < d < 0.5 * flat_d, (name, d, flat_d)


def test_m6_counts_pairs_of_vertices_and_keeps_before_aligned(client):
    v, f, c = grid_cloth(nx=9, ny=5)
    body = {"vertices": v.tolist(), "faces": f.tolist(), "corners": c, "m": 6}
    r = client.post("/v1/mesh/apply", json={**body, "primitive": {"type": "corner-fold", "corner": 1, "to": [-0.1, -0.05]}})
    got = r.json()
    assert r.status_code == 200, r.text
    d = got["distribution"]
    assert d["m"] == 6 and d["subsets"] == 41 * 40 // 2 and len(got["before"]) == len(d["labels"]) == len(d["counts"])
    assert sum(got["before"]) + client.post("/v1/mesh/distribution", json=body).json()["on_wall_count"] == d["subsets"]
    half = client.post("/v1/mesh/apply", json={**body, "primitive": {"type": "fold", "line": [[0, -0.2], [0, 0.2]]}}).json()
    assert half["nearby"] is None and "ask with m = 5 for the distribution just off this point" in half["warnings"][-1]


def test_noise_work_is_bounded(client):
    v, _, c = grid_cloth(nx=100, ny=50)
    r = client.post("/v1/mesh/apply", json={"vertices": v.tolist(), "corners": c, "noise": {"samples": 2000},
                                           "primitive": {"type": "fold", "line": [[0, -0.2], [0, 0.2]]}})
    assert r.status_code == 413, r.status_code
    _problem(r, 413, "payload-too-large", "noise.samples x vertices may be at most 4,000,000; 2000 x 5,000 is more")
