"""corners "auto": the boundary loop's 4 corners, ordered along it from the smallest index."""

from __future__ import annotations


import numpy as np
import pytest

from service.core.errors import InvalidInput
from service.core.mesh.topology import angle_sums, auto_corners, boundary_loops

from example_meshes import MESHES  # noqa: E402  (examples/meshes of the repository)


def _grid(nx, ny):
    xs, ys = np.meshgrid(np.arange(nx, dtype=float), np.arange(ny, dtype=float))
    v = np.stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)], axis=1)
    f = []
    for j in range(ny - 1):
        for i in range(nx - 1):
            a, b, c, d = j * nx + i, j * nx + i + 1, (j + 1) * nx + i + 1, (j + 1) * nx + i
            f += [[a, b, c], [a, c, d]]  # counter-clockwise seen from above
    return v, np.asarray(f)


def test_grid_corners_in_boundary_order():
    v, f = _grid(5, 3)
    assert auto_corners(v, f).tolist() == [0, 4, 14, 10]  # counter-clockwise from above, from 0
    assert auto_corners(v, f[:, ::-1]).tolist() == [0, 10, 14, 4]  # the other face orientation
    loops = boundary_loops(f, len(v))
    assert len(loops) == 1 and len(loops[0]) == 12
    assert angle_sums(v, f)[[0, 4, 14, 10, 2, 7]].round(6).tolist() == [round(np.pi / 2, 6)] * 4 + [round(np.pi, 6), round(2 * np.pi, 6)]


def test_pose_does_not_change_the_corners():
    """Relabelling is by topology and intrinsic angles: a rigid motion and a fold keep them."""
    v, f = _grid(6, 4)
    want = auto_corners(v, f).tolist()
    rot = v @ np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1.0]]).T + [3, -2, 1]
    folded = v.copy()
    right = folded[:, 0] > 2.5
    folded[right, 0] = 5 - folded[right, 0]  # folded over x = 2.5, lifted
    folded[right, 2] = 0.01
    assert auto_corners(rot, f).tolist() == want == auto_corners(folded, f, rest_vertices=v).tolist()


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda v, f: (v, None), 'corners "auto" needs the mesh\'s faces; this mesh has none'),
        (lambda v, f: (v, np.concatenate([f, f + 12])), 'corners "auto": the mesh has 2 boundary loops (of 10, 10 vertices), not one'),
        (lambda v, f: (v, np.concatenate([f[:1], f[1:, ::-1]])), "the faces are not consistently oriented"),
        (lambda v, f: (v, f[:10]), 'corners "auto": the boundary has 5 corners'),  # an L shape
    ],
)
def test_refusals(make, message):
    v, f = _grid(4, 3)
    v2 = np.concatenate([v, v + [10, 0, 0]])
    vv, ff = make(v2 if "loops" in message else v, f)
    with pytest.raises(InvalidInput) as e:
        auto_corners(vv, ff)
    assert str(e.value).startswith(message)


@pytest.mark.parametrize("pose", ["flat", "corner_fold_1", "corner_fold_2", "half_fold"])
def test_shared_meshes_find_their_named_corners(pose):
    data = np.load(MESHES / f"{pose}.npz")
    assert auto_corners(data["vertices"], data["faces"]).tolist() == data["corners"].tolist()
