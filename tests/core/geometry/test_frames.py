"""Up axes, normals and row formats: one cloth gives the same signs in any right-handed frame."""

from __future__ import annotations

import numpy as np
import pytest

from service.core.errors import InvalidInput
from service.core.geometry.frames import AXES, check_up, plane_basis, plane_warnings, rows_to_points, to_plane
from service.core.geometry.orientation import orientation_signs

# a lightly folded cloth in a z-up frame: 4 corners counter-clockwise seen from above, 2 inner points
CLOTH = np.array(
    [[0.0, 0.0, 0.0], [0.5, 0.02, 0.01], [0.52, 0.4, 0.03], [0.01, 0.38, 0.0], [0.2, 0.15, 0.05], [0.33, 0.22, 0.02]]
)

_UNIT = {"x": (0, 1), "-x": (0, -1), "y": (1, 1), "-y": (1, -1), "z": (2, 1), "-z": (2, -1)}


def _proper_rotation_taking_z_to(axis: str) -> np.ndarray:
    """A signed permutation matrix R with det R = +1 and R e_z = the axis."""
    col, sign = _UNIT[axis]
    target = np.zeros(3)
    target[col] = sign
    for other in range(3):
        if other == col:
            continue
        a = np.zeros(3)
        a[other] = 1.0
        r = np.stack([a, np.cross(target, a), target], axis=1)  # columns: images of e_x, e_y, e_z
        if np.isclose(np.linalg.det(r), 1.0):
            return r
    raise AssertionError(axis)


def test_axis_bases_are_right_handed_and_exact():
    for axis in AXES:
        b = plane_basis(axis)
        assert (np.cross(b[0], b[1]) == b[2]).all()
        col, sign = _UNIT[axis]
        assert b[2][col] == sign
    p = np.array([[0.1, 0.2, 0.3]])
    assert to_plane(p, up="y").tolist() == [[0.1, -0.3]]
    assert to_plane(p, up="-x").tolist() == [[0.2, -0.3]]
    # a normal along an axis is that axis: an exact coordinate selection
    assert check_up(normal=[0, 2.5, 0]) == "y" and check_up(normal=[0, 0, -1]) == "-z"


@pytest.mark.parametrize("axis", list(AXES))
def test_same_cloth_in_any_frame_gives_the_same_signs(axis):
    reference = orientation_signs(to_plane(CLOTH))
    assert reference[:4].tolist() == [1, 1, 1, 1]
    rotated = CLOTH @ _proper_rotation_taking_z_to(axis).T
    assert (orientation_signs(to_plane(rotated, up=axis)) == reference).all()
    # the same up given as a normal, scaled
    col, sign = _UNIT[axis]
    normal = np.zeros(3)
    normal[col] = 3.0 * sign
    assert (orientation_signs(to_plane(rotated, normal=normal)) == reference).all()


def test_a_proper_rotation_of_the_whole_frame_never_changes_signs():
    rng = np.random.default_rng(7)
    reference = orientation_signs(to_plane(CLOTH))
    for _ in range(50):
        q, r = np.linalg.qr(rng.standard_normal((3, 3)))
        q = q @ np.diag(np.sign(np.diag(r)))
        if np.linalg.det(q) < 0:
            q[:, 0] = -q[:, 0]
        moved = CLOTH @ q.T
        normal = q @ np.array([0.0, 0.0, 1.0])
        assert (orientation_signs(to_plane(moved, normal=normal)) == reference).all()
        # an improper map (a mirror) flips every sign
        mirrored = CLOTH * np.array([1.0, 1.0, -1.0]) @ q.T
        assert (orientation_signs(to_plane(mirrored, normal=-normal)) == -reference).all()


def test_row_formats():
    rows = np.hstack([CLOTH, np.ones((6, 1))])
    assert (rows_to_points(rows, "xyzw") == CLOTH).all()
    with pytest.raises(InvalidInput, match='rows of 4 numbers: pass "row_format": "xyzw"'):
        rows_to_points(rows)
    with pytest.raises(InvalidInput, match="row_format xyz means rows of 3 numbers; got rows of 4"):
        rows_to_points(rows, "xyz")
    with pytest.raises(InvalidInput, match="row_format must be one of xy, xyz, xyzw; got 'xyzq'"):
        rows_to_points(rows, "xyzq")


def test_bad_frames():
    with pytest.raises(InvalidInput, match="up must be one of z, -z, y, -y, x, -x; got 'w'"):
        to_plane(CLOTH, up="w")
    with pytest.raises(InvalidInput, match="give 'up' or 'normal', not both"):
        to_plane(CLOTH, up="y", normal=[0, 1, 0])
    with pytest.raises(InvalidInput, match="nonzero finite 3-vector"):
        to_plane(CLOTH, normal=[0, 0, 0])
    with pytest.raises(InvalidInput, match="2D points are already in the table plane"):
        to_plane(CLOTH[:, :2], up="y")
    assert to_plane(CLOTH[:, :2], up="z").tolist() == CLOTH[:, :2].tolist()


def test_warnings_name_the_likely_up_axis():
    y_up = CLOTH[:, [0, 2, 1]] * np.array([1.0, 1.0, -1.0])  # the cloth as SoftGym holds it
    assert plane_warnings(y_up, up="y") == []
    (w,) = plane_warnings(y_up, up="z")
    assert w == (
        "the points spread 0.4 along the up axis z but only 0.05 along y: they do not lie roughly in the "
        "table plane; did you mean up: y (or -y)?"
    )
    assert plane_warnings(CLOTH) == [] and plane_warnings(CLOTH[:, :2]) == []


def test_huge_normals_do_not_overflow():
    frame = check_up(normal=[1e308, 1e308, 1e308])
    assert np.allclose(frame, [3**-0.5] * 3)
    assert (orientation_signs(to_plane(CLOTH, normal=[1e308, 1e308, 1e308])) == orientation_signs(to_plane(CLOTH, normal=[1, 1, 1]))).all()
