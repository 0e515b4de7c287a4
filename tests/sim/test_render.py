"""Depth images agree with the mesh they are made from; keypoints, visibility and zone images."""

from __future__ import annotations


import numpy as np
import pytest

from service.core.errors import InvalidInput
from render_checks import vertex_pixels_hold_their_depth
from service.sim.render import CAMERA_HEIGHT, NO_ZONE, TABLE, render, window

from example_meshes import MESHES  # noqa: E402  (examples/meshes of the repository)


def grid(nx=37, ny=17, lx=0.6, ly=0.4, z=0.003):
    xs, ys = np.meshgrid(np.linspace(-lx / 2, lx / 2, nx), np.linspace(-ly / 2, ly / 2, ny))
    v = np.stack([xs.ravel(), ys.ravel(), np.full(xs.size, z)], axis=1)
    i, j = np.meshgrid(np.arange(nx - 1), np.arange(ny - 1))
    a = (j * nx + i).ravel()
    f = np.concatenate([np.stack([a, a + 1, a + nx + 1], 1), np.stack([a, a + nx + 1, a + nx], 1)])
    return v, f, np.array([0, nx - 1, nx * ny - 1, nx * (ny - 1)])


def folded(lift=0.01):
    """The grid with its right half turned over onto the left (x -> -x), ``lift`` higher."""
    v, f, c = grid()
    right = v[:, 0] > 1e-9
    v[right, 0] = -v[right, 0]
    v[right, 2] += lift
    return v, f, c


def crumpled(seed=0):
    v, f, c = grid()
    rng = np.random.default_rng(seed)
    v = v + rng.normal(0, [0.02, 0.02, 0.01], v.shape)
    v[:, 2] = np.abs(v[:, 2])
    return v, f, c


def poses():
    out = [("flat", *grid()), ("folded", *folded()), ("crumpled", *crumpled())]
    for p in sorted(MESHES.glob("*.npz")) if MESHES.is_dir() else []:
        with np.load(p) as d:
            out.append((p.stem, d["vertices"], d["faces"], d["corners"]))
    return out


def dense_depth(v, f, size, origin, side):
    """Every pixel centre against every triangle: the highest surface, or the table."""
    x0, y0 = origin
    cc, rr = np.meshgrid(np.arange(size), np.arange(size))
    qx = x0 + (cc.ravel() + 0.5) * side / size
    qy = y0 + side - (rr.ravel() + 0.5) * side / size
    a, b, c = (v[f[:, k]] for k in range(3))
    den = (b[:, 1] - c[:, 1]) * (a[:, 0] - c[:, 0]) + (c[:, 0] - b[:, 0]) * (a[:, 1] - c[:, 1])
    keep = den != 0
    a, b, c, den = a[keep], b[keep], c[keep], den[keep]
    l0 = ((b[:, 1] - c[:, 1]) * (qx[:, None] - c[:, 0]) + (c[:, 0] - b[:, 0]) * (qy[:, None] - c[:, 1])) / den
    l1 = ((c[:, 1] - a[:, 1]) * (qx[:, None] - c[:, 0]) + (a[:, 0] - c[:, 0]) * (qy[:, None] - c[:, 1])) / den
    l2 = 1 - l0 - l1
    z = np.where((l0 >= -1e-9) & (l1 >= -1e-9) & (l2 >= -1e-9), l0 * a[:, 2] + l1 * b[:, 2] + l2 * c[:, 2], -np.inf)
    top = z.max(axis=1)
    return np.where(top >= 0, CAMERA_HEIGHT - top, CAMERA_HEIGHT).reshape(size, size)


@pytest.mark.parametrize("name,v,f,c", poses(), ids=lambda x: x if isinstance(x, str) else "")
def test_depth_is_the_top_surface(name, v, f, c):
    r = render(v, f, c, size=48)
    assert r.depth.dtype == np.float32 and r.depth.shape == (48, 48)
    np.testing.assert_allclose(r.depth, dense_depth(v, f, 48, r.origin, r.side), atol=1e-6)
    assert (r.depth[r.face < 0] == CAMERA_HEIGHT).all() and (r.vertex[r.face < 0] == -1).all()
    assert (r.vertex[r.face >= 0] >= 0).all()
    # every pixel's top triangle holds its vertex
    cloth = r.face >= 0
    assert (f[r.face[cloth]] == r.vertex[cloth][:, None]).any(axis=1).all()


@pytest.mark.parametrize("name,v,f,c", poses(), ids=lambda x: x if isinstance(x, str) else "")
def test_a_vertex_pixel_holds_its_depth_or_something_above(name, v, f, c):
    """Where a vertex's pixel centre lies on one of its own triangles, the pixel holds that
    triangle's depth there, or less (something above it)."""
    r = render(v, f, c, size=64)
    checked = vertex_pixels_hold_their_depth(v, f, r.depth, r.origin, r.pixel)
    assert checked > v.shape[0] // 4  # most vertices have a pixel centre on their own triangles


def test_flat_cloth_depth_and_keypoints():
    v, f, c = grid()
    r = render(v, f, c, size=64)
    cloth = r.face >= 0
    assert np.allclose(r.depth[cloth], CAMERA_HEIGHT - 0.003)
    assert abs(cloth.mean() - 0.6 * 0.4 / 0.8**2) < 0.03  # the cloth's share of the window
    # corners: (-0.3, -0.2) is the lower left; the window is centred on the cloth, 0.8 m wide
    assert np.allclose(r.keypoints[0], [0.1 / 0.8 * 64, (0.8 - 0.2) / 0.8 * 64], atol=1e-4)
    assert r.visible.tolist() == [True] * 4
    assert window(v) == ((-0.4, -0.4), 0.8)


def test_folded_corners_hide_those_below():
    v, f, c = folded()
    r = render(v, f, c, size=64)
    # the right corners (1, 2) now lie on the left ones (0, 3), 1 cm higher
    assert r.visible.tolist() == [False, True, True, False]
    assert np.allclose(r.keypoints[0], r.keypoints[1])
    top = r.depth[r.face >= 0]
    assert np.isclose(top, CAMERA_HEIGHT - 0.013).mean() > 0.9  # the upper layer, but along the fold line
    assert (top >= CAMERA_HEIGHT - 0.013 - 1e-6).all() and (top <= CAMERA_HEIGHT - 0.003 + 1e-6).all()
    # lifted by less than a layer: both are the top layer where they lie
    v, f, c = folded(lift=0.0005)
    assert render(v, f, c, size=64).visible.tolist() == [True] * 4


def test_corners_outside_the_window_or_under_the_table_are_not_visible():
    v, f, c = grid()
    r = render(v, f, c, size=32, origin=(0.0, -0.4), side=0.8)
    assert r.visible.tolist() == [False, True, True, False]
    v2 = v.copy()
    v2[:, 2] = -0.01
    r = render(v2, f, c, size=32)
    assert (r.face == -1).all() and (r.depth == CAMERA_HEIGHT).all() and not r.visible.any()


def test_zone_image():
    v, f, c = folded()
    r = render(v, f, c, size=32)
    zones = np.arange(v.shape[0]) % 7
    zones[c] = -1
    img = r.zone_image(zones)
    assert img.dtype == np.int16
    assert (img[r.face < 0] == TABLE).all()
    cloth = r.face >= 0
    want = np.where(zones[r.vertex[cloth]] >= 0, zones[r.vertex[cloth]], NO_ZONE)
    assert (img[cloth] == want).all()
    with pytest.raises(InvalidInput, match="one integer per vertex"):
        r.zone_image(np.zeros(v.shape[0]))


def test_up_axes_give_the_same_image():
    v, f, c = folded()
    ref = render(v, f, c, size=32)
    y_up = np.stack([v[:, 0], v[:, 2], -v[:, 1]], axis=1)  # right-handed, y up
    r = render(y_up, f, c, size=32, up="y")
    assert np.array_equal(r.depth, ref.depth) and np.array_equal(r.face, ref.face)


@pytest.mark.parametrize(
    "kwargs,match",
    [({"size": 0}, "size must be an integer number of pixels in 1..1024; got 0"), ({"size": 2.5}, "size must be"),
     ({"side": -1}, "side must be a positive"), ({"up": "w"}, "up must be one of")],
)
def test_bad_input(kwargs, match):
    v, f, c = grid()
    with pytest.raises(InvalidInput, match=match):
        render(v, f, c, **kwargs)


def test_bad_mesh():
    v, f, c = grid()
    with pytest.raises(InvalidInput, match="face indices must be in 0..628"):
        render(v, f + 1, c)
    with pytest.raises(InvalidInput, match=r"\(N, 3\)"):
        render(v[:, :2], f, c)
    with pytest.raises(InvalidInput, match="corners must be 4"):
        render(v, f, [0, 1, 2])
    bad = v.copy()
    bad[3, 0] = np.nan
    with pytest.raises(InvalidInput, match="finite"):
        render(bad, f, c)


def test_doctests():
    import doctest

    import service.sim.render as module

    assert doctest.testmod(module).failed == 0
