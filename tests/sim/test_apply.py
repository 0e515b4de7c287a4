"""apply_mujoco on a small 9 x 9 cloth: the model builds, primitives move what they should,
settling is detected, the answer is reproducible, and bad input or a missing extra is refused."""

from __future__ import annotations

import importlib
import sys
import time

import numpy as np
import pytest

from service.core.errors import ClothstrataError, InvalidInput
from service.sim import INSTALL_HINT, SimParams, SimTimeout, apply_mujoco, grid_cloth
from service.sim.apply import edge_strain
from service.sim.cloth import ClothSim
from service.sim.mesh import boundary_vertices

SMALL = grid_cloth(size=(0.24, 0.24), grid=(9, 9))


def _apply(primitive, vertices=None, rest=None, params=None, deadline=None):
    v = SMALL.rest_vertices if vertices is None else vertices
    return apply_mujoco(v, SMALL.faces, rest, SMALL.corners, primitive, params, deadline)


def test_grid_layout_is_that_of_the_example_meshes():
    g = grid_cloth()
    assert g.rest_vertices.shape == (629, 3) and g.faces.shape == (1152, 3)
    assert g.corners.tolist() == [0, 612, 628, 16]
    assert g.faces[:2].tolist() == [[0, 17, 1], [17, 18, 1]]
    np.testing.assert_allclose(g.rest_vertices[g.corners, :2], [[-0.3, -0.2], [0.3, -0.2], [0.3, 0.2], [-0.3, 0.2]])
    # every triangle counter-clockwise seen from above
    a, b, c = (g.rest_vertices[g.faces[:, k], :2] for k in range(3))
    cross = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]
    assert (cross > 0).all()
    assert len(boundary_vertices(g.faces)) == 2 * (37 + 17) - 4


def test_model_builds_and_keeps_the_pose():
    sim = ClothSim(SMALL.rest_vertices, SMALL.faces, SimParams(), graspable=[0, 8])
    assert sim.model.nv == 3 * 81 and sim.model.nmocap == 2
    pose = SMALL.rest_vertices + [0.01, -0.02, 0.05]
    sim.set_pose(pose)
    np.testing.assert_allclose(sim.positions(), pose, atol=1e-12)
    np.testing.assert_allclose(sim.data.flexvert_xpos, pose, atol=1e-12)


def test_corner_fold_lays_the_corner_at_its_target_and_keeps_edge_lengths():
    r = _apply({"type": "corner-fold", "corner": 1, "to": [0.0, 0.0]})
    assert r.settled is True
    assert r.vertices.shape == (81, 3)
    corner = r.vertices[SMALL.corners[0]]
    assert np.linalg.norm(corner[:2]) < 0.02
    assert corner[2] > r.vertices[40, 2]  # on top of the centre it was laid on
    for k in (1, 2, 3):  # the other corners stay where they were
        np.testing.assert_allclose(r.vertices[SMALL.corners[k], :2], SMALL.rest_vertices[SMALL.corners[k], :2], atol=0.01)
    assert edge_strain(r.vertices, SMALL.rest_vertices, SMALL.faces) < 0.03
    info = r.info
    assert info["approximate"] is True and info["model"] == "mujoco"
    assert info["mujoco"] == importlib.import_module("mujoco").__version__
    assert info["params"]["timestep"] == 0.002 and info["params"]["material"]["mass"] == 0.1
    assert info["steps"] > 0 and info["simulated_seconds"] == pytest.approx(info["steps"] * 0.002)
    assert info["wall_seconds"] > 0 and info["grasped"] == [0] and info["warnings"] == []


def test_half_fold_mirrors_the_left_half():
    r = _apply({"type": "fold", "line": [[0.0, -1.0], [0.0, 1.0]]})
    assert r.settled
    left = SMALL.rest_vertices[:, 0] < -1e-9
    # the left half lies on the right, near its mirror image, above the right half
    np.testing.assert_allclose(r.vertices[left, 0], -SMALL.rest_vertices[left, 0], atol=0.03)
    assert r.vertices[:, 0].min() > -0.02
    assert r.vertices[left, 2].mean() > r.vertices[~left, 2].mean() + 0.002


def test_flip_mirrors_the_cloth():
    r = _apply({"type": "flip", "axis": [[0.0, -1.0], [0.0, 1.0]]})
    assert r.settled
    np.testing.assert_allclose(r.vertices[:, 0], -SMALL.rest_vertices[:, 0], atol=0.01)
    np.testing.assert_allclose(r.vertices[:, 1], SMALL.rest_vertices[:, 1], atol=0.01)


def test_a_cloth_that_has_no_time_to_settle_is_marked_unsettled():
    # tilted: one edge on the table, the other 20 cm up; 0.05 s is too short to fall flat
    tilted = SMALL.rest_vertices.copy()
    tilted[:, 2] = 0.2 * (tilted[:, 0] + 0.12) / 0.24
    tilted[:, 0] *= np.sqrt(1 - (0.2 / 0.24) ** 2)
    nothing = {"type": "fold", "line": [[1.0, 1.0], [1.0, -1.0]]}
    r = _apply(nothing, vertices=tilted, rest=SMALL.rest_vertices, params=SimParams(settle_time=0.05))
    assert r.settled is False
    assert any("did not settle" in w for w in r.info["warnings"])
    r = _apply(nothing, vertices=tilted, rest=SMALL.rest_vertices)
    assert r.settled is True and r.vertices[:, 2].max() < 0.02


def test_a_fold_line_that_misses_the_cloth_folds_nothing_and_says_so():
    r = _apply({"type": "fold", "line": [[1.0, 1.0], [1.0, -1.0]]})  # the cloth is right of it
    assert r.settled and r.info["grasped"] == []
    assert r.info["warnings"] == ["the fold line misses the cloth: no boundary vertex lies to its left, so nothing was folded"]
    np.testing.assert_allclose(r.vertices, SMALL.rest_vertices, atol=0.002)


def test_same_input_same_output():
    prim = {"type": "pick-place", "vertex": 40, "to": [0.05, 0.08]}
    a, b = _apply(prim), _apply(prim)
    assert np.array_equal(a.vertices, b.vertices) and a.info["steps"] == b.info["steps"]


def test_natural_lengths_come_from_the_rest_vertices():
    # a pose stretched by 10 %: with the flat rest it shrinks back, with none it keeps its size
    stretched = SMALL.rest_vertices * [1.1, 1.1, 1.0]
    prim = {"type": "fold", "line": [[1.0, 1.0], [1.0, -1.0]]}  # misses: nothing is grasped
    back = _apply(prim, vertices=stretched, rest=SMALL.rest_vertices)
    assert np.ptp(back.vertices[:, 0]) == pytest.approx(0.24, abs=0.006)
    kept = _apply(prim, vertices=stretched, rest=None)
    assert np.ptp(kept.vertices[:, 0]) == pytest.approx(0.264, abs=0.006)


def test_deadline_raises_sim_timeout():
    with pytest.raises(SimTimeout, match="deadline"):
        _apply({"type": "corner-fold", "corner": 2, "to": [0.0, 0.0]}, deadline=time.monotonic() - 1)


@pytest.mark.parametrize("primitive, message", [
    ({"type": "twist"}, "primitive type must be one of fold, corner-fold, flip, pick-place"),
    ({"type": "corner-fold", "corner": 5, "to": [0, 0]}, "corner must be 1, 2, 3 or 4"),
    ({"type": "corner-fold", "corner": 1, "to": [0, "a"]}, "to must be a point"),
    ({"type": "corner-fold", "corner": 1, "to": [9.0, 0.0]}, "'to' lies"),
    ({"type": "fold", "line": [[0, 0], [0, 0]]}, "line must be two different points"),
    ({"type": "pick-place", "vertex": 81, "to": [0, 0]}, "vertex must be a vertex index in 0..80"),
])
def test_bad_primitives_are_refused(primitive, message):
    with pytest.raises(InvalidInput, match=message.replace("(", r"\(")):
        _apply(primitive)


def test_bad_meshes_are_refused():
    with pytest.raises(InvalidInput, match="triangle faces"):
        apply_mujoco(SMALL.rest_vertices, np.zeros((0, 3)), None, SMALL.corners, {"type": "flip", "axis": [[0, 0], [1, 0]]})
    with pytest.raises(InvalidInput, match="rest_vertices"):
        apply_mujoco(SMALL.rest_vertices, SMALL.faces, np.zeros((3, 3)), SMALL.corners, {"type": "flip", "axis": [[0, 0], [1, 0]]})


def test_without_mujoco_import_works_and_calls_say_how_to_install(monkeypatch):
    import service
    monkeypatch.setattr(service, "sim", service.sim)  # restored afterwards, like sys.modules
    monkeypatch.setitem(sys.modules, "mujoco", None)  # makes `import mujoco` fail
    for name in [m for m in sys.modules if m == "service.sim" or m.startswith("service.sim.")]:
        monkeypatch.delitem(sys.modules, name)
    sim = importlib.import_module("service.sim")
    assert sim.available() is False
    with pytest.raises(sim.SimUnavailable) as err:
        sim.apply_mujoco(SMALL.rest_vertices, SMALL.faces, None, SMALL.corners, {"type": "flip", "axis": [[0, 0], [1, 0]]})
    assert str(err.value) == "install the simulator extra: pip install 'clothstrata[sim]'" == INSTALL_HINT
    assert issubclass(sim.SimUnavailable, ClothstrataError)


def test_a_second_fold_lands_on_top_of_the_first():
    first = _apply({"type": "corner-fold", "corner": 1, "to": [0.0, 0.0]})
    second = apply_mujoco(first.vertices, SMALL.faces, SMALL.rest_vertices, SMALL.corners,
                          {"type": "corner-fold", "corner": 3, "to": [0.0, 0.0]})
    assert second.settled
    p1, p3 = second.vertices[SMALL.corners[[0, 2]]]
    assert np.linalg.norm(p3[:2]) < 0.02 and np.linalg.norm(p1[:2]) < 0.03
    assert p3[2] > p1[2] + 0.002  # the second corner lies over the first


def test_smoke_a_corner_fold_of_the_629_vertex_cloth():
    """The full-size cloth (about 2 s of CPU): near the ideal corner fold, edges at rest length."""
    g = grid_cloth()
    r = apply_mujoco(g.rest_vertices, g.faces, None, g.corners, {"type": "corner-fold", "corner": 1, "to": [0.0, 0.0]})
    assert r.settled and r.info["steps"] < 2000
    assert np.linalg.norm(r.vertices[0, :2]) < 0.01
    assert edge_strain(r.vertices, g.rest_vertices, g.faces) < 0.01
    # the ideal fold: reflect across the perpendicular bisector of p1 -> (0, 0)
    n = -g.rest_vertices[0, :2] / np.linalg.norm(g.rest_vertices[0, :2])
    s = (g.rest_vertices[:, :2] - g.rest_vertices[0, :2] / 2) @ n
    ideal = g.rest_vertices[:, :2] - 2 * np.minimum(s, 0)[:, None] * n
    assert np.linalg.norm(r.vertices[:, :2] - ideal, axis=1).mean() < 0.003
