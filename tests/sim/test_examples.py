"""examples/meshes: the repository's simulated example poses, in the project's mesh format."""

from __future__ import annotations

import numpy as np
import pytest
from example_meshes import MESHES, SHARED

from service.sim import grid_cloth
from service.sim.apply import edge_strain

POSES = ["flat", "corner_fold_1", "corner_fold_2", "half_fold", "diagonal_fold", "crumple"]


@pytest.mark.parametrize("pose", POSES)
def test_example_mesh_fields(pose):
    g = grid_cloth()
    with np.load(MESHES / f"{pose}.npz") as d:
        assert sorted(d.files) == ["corners", "faces", "grid_shape", "rest_vertices", "vertices"]
        v = d["vertices"]
        assert v.shape == (629, 3) and d["faces"].shape == (1152, 3)
        assert np.array_equal(d["faces"], g.faces) and np.array_equal(d["rest_vertices"], g.rest_vertices)
        assert d["corners"].tolist() == [0, 612, 628, 16] and d["grid_shape"].tolist() == [37, 17]
        assert -0.001 < v[:, 2].min() and v[:, 2].max() < 0.1  # resting on the table at z = 0
        # a heap holds a few edges squeezed or pulled by up to some per cent (mean 0.5 %)
        assert edge_strain(v, d["rest_vertices"], d["faces"]) < (0.08 if pose == "crumple" else 0.05)
    obj = MESHES / f"{pose}.obj"
    if pose in ("flat", "corner_fold_1", "corner_fold_2", "half_fold"):
        rows = [line.split() for line in obj.read_text().splitlines()]
        verts = np.array([[float(x) for x in r[1:]] for r in rows if r[0] == "v"])
        faces = np.array([[int(x) - 1 for x in r[1:]] for r in rows if r[0] == "f"])
        assert np.array_equal(verts, v) and np.array_equal(faces, g.faces)


def test_poses_do_what_their_names_say():
    def load(name):
        return np.load(MESHES / f"{name}.npz")["vertices"]

    p1, p3 = np.array([-0.3, -0.2]), np.array([0.3, 0.2])
    for name, t in (("corner_fold_1", 0.2), ("corner_fold_2", 0.4)):
        assert np.linalg.norm(load(name)[0, :2] - (p1 + t * (p3 - p1))) < 0.02
    half = load("half_fold")
    assert half[:, 0].min() > -0.02 and half[0, 2] > half[612, 2]  # p1 lies on top, over p2
    if SHARED is not None:  # the same poses as the shared set, to a few millimetres
        for name in ("flat", "corner_fold_1", "corner_fold_2"):
            theirs = np.load(SHARED / f"{name}.npz")["vertices"]
            assert np.linalg.norm(load(name)[:, :2] - theirs[:, :2], axis=1).mean() < 0.005
