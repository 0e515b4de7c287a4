"""Mesh distributions against a brute-force oracle (Fraction signs, one vertex at a time)."""

from __future__ import annotations

from fractions import Fraction
from itertools import permutations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from service.core.errors import InvalidInput
from service.core.mesh.distribution import distance_matrix, distribution, mesh_signs, project
from service.core.geometry.signs import encode, triples
from service.core.build.stratify import build_stratification

from example_meshes import MESHES  # noqa: E402  (examples/meshes of the repository)


@pytest.fixture(scope="module")
def strat5():
    return build_stratification(5)


def _oracle(points, corners, strat5, kind):
    """zone label code per vertex (-1 for corners/walls), by exact Fractions, one at a time."""
    out = []
    labels = strat5.states[kind]
    for v in range(len(points)):
        if v in corners:
            out.append(-1)
            continue
        cfg = [points[c] for c in corners] + [points[v]]
        signs = []
        for i, j, k in triples(5):
            (ax, ay), (bx, by), (cx, cy) = ([Fraction(float(t)) for t in cfg[x]] for x in (i, j, k))
            d = (ax - cx) * (by - cy) - (ay - cy) * (bx - cx)
            signs.append((d > 0) - (d < 0))
        if 0 in signs:
            out.append(-1)
        else:
            out.append(int(labels[strat5.index_of(encode(np.array(signs)))]))
    return out


def _grid(nx_, ny_, jitter=0.0, seed=0):
    rng = np.random.default_rng(seed)
    xs, ys = np.meshgrid(np.linspace(0, 0.6, nx_), np.linspace(0, 0.4, ny_))
    v = np.stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)], axis=1)
    v[:, :2] += rng.normal(scale=jitter, size=(v.shape[0], 2))
    corners = [0, nx_ - 1, nx_ * ny_ - 1, nx_ * (ny_ - 1)]
    return v, corners


def test_projection():
    v = np.array([[1.0, 2.0, 3.0], [-1.0, 0.5, 0.0]])
    assert project(v).tolist() == [[1.0, 2.0], [-1.0, 0.5]]
    assert project(v, normal=(0, 0, 2)).tolist() == [[1.0, 2.0], [-1.0, 0.5]]
    assert project(v[:, :2]).tolist() == [[1.0, 2.0], [-1.0, 0.5]]
    # the plane x = 0 seen from +x: a right-handed frame (u, v, normal)
    p = project(np.array([[5.0, 1.0, 0.0], [5.0, 0.0, 1.0]]), normal=(1, 0, 0))
    cross = p[0, 0] * p[1, 1] - p[0, 1] * p[1, 0]
    assert cross == pytest.approx(1.0)  # y then z counter-clockwise, as seen from +x
    for bad in ([[1, 2, 3, 4]], [[np.nan, 0, 0]]):
        with pytest.raises(InvalidInput):
            project(np.array(bad, dtype=float))
    with pytest.raises(InvalidInput):
        project(v, normal=(0, 0, 0))
    with pytest.raises(InvalidInput):
        project(v[:, :2], normal=(0, 0, 1))


def test_corner_checks():
    pts = np.zeros((6, 2))
    with pytest.raises(InvalidInput, match="distinct"):
        mesh_signs(pts, [0, 1, 1, 2])
    with pytest.raises(InvalidInput, match=r"in 0\.\.5.*got 9"):
        mesh_signs(pts, [0, 1, 2, 9])
    with pytest.raises(InvalidInput, match="4 vertex indices"):
        mesh_signs(pts, [0, 1, 2])


@pytest.mark.parametrize("kind", ["sn", "sigma", "gamma_mn_4", "gamma_nm_4", "cyclic"])
def test_distribution_matches_oracle(strat5, kind):
    v, corners = _grid(9, 6, jitter=0.02, seed=3)
    d = distribution(v, corners, strat5, kind, tolerance=0.0)
    want = _oracle(project(v), corners, strat5, kind)
    got = [-1 if z < 0 else int(d.labels[z]) for z in d.zones.tolist()]
    assert got == want
    assert d.labels.tolist() == sorted(set(strat5.states[kind].tolist()))
    assert d.counts.sum() == d.binned == sum(1 for z in want if z >= 0)
    assert d.counts.tolist() == [want.count(int(c)) for c in d.labels]
    assert d.histogram.sum() == pytest.approx(1.0)


def test_flat_grid_border_is_on_wall(strat5):
    v, corners = _grid(5, 4)
    d = distribution(v, corners, strat5, "sn", tolerance=0.0)
    border = sorted(
        i for i, (x, y, _) in enumerate(v.tolist()) if (x in (0.0, 0.6) or y in (0.0, 0.4)) and i not in corners
    )
    assert set(border) <= set(d.on_wall.tolist())
    assert (d.zones[corners] == -1).all() and (d.zones[d.on_wall] == -1).all()
    # interior vertices of a flat rectangle: p5 inside the convex quadrilateral of the corners
    inside = [i for i in range(len(v)) if i not in corners and i not in d.on_wall.tolist()]
    assert {int(d.labels[d.zones[i]]) for i in inside} == {int("0000000001", 2)}


def test_nothing_binned_gives_zero_histogram(strat5):
    v = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0]], dtype=float)
    d = distribution(v, [0, 1, 2, 3], strat5, "sn")
    assert d.on_wall.tolist() == [4] and d.binned == 0
    assert d.histogram.tolist() == [0.0, 0.0, 0.0]


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000), st.sampled_from(list(permutations(range(4)))), st.integers(-50, 50), st.integers(-50, 50))
def test_sn_zones_invariant_under_corner_order_and_motions(strat5, seed, perm, dx, dy):
    """S_n-states forget labels: reordering the corners, translating by integers or rotating by
    90 degrees (exact in floats) never changes a vertex's S_n zone."""
    rng = np.random.default_rng(seed)
    v = np.round(rng.uniform(-20, 20, size=(30, 2))) / 4  # dyadic: motions below are exact
    corners = [0, 1, 2, 3]
    base = distribution(v, corners, strat5, "sn")
    reordered = distribution(v, [corners[p] for p in perm], strat5, "sn")
    moved = distribution(np.stack([-v[:, 1] + dx, v[:, 0] + dy], axis=1), corners, strat5, "sn")
    for other in (reordered, moved):
        assert other.zones.tolist() == base.zones.tolist()
        assert other.on_wall.tolist() == base.on_wall.tolist()


def test_distance_matrix():
    h = np.array([[0.5, 0.5, 0.0], [0.0, 1.0, 0.0], [0.5, 0.5, 0.0]])
    d = distance_matrix(h)
    assert d.shape == (3, 3) and (np.diag(d) == 0).all() and (d == d.T).all()
    assert d[0, 1] == pytest.approx(np.sqrt(0.5)) and d[0, 2] == 0.0
    with pytest.raises(InvalidInput):
        distance_matrix([1.0, 2.0])


def test_example_meshes(strat5):
    """The shared MuJoCo cloths: zones agree with the oracle, and poses differ (Fig 13)."""
    hists = {}
    for pose in ("flat", "corner_fold_1", "corner_fold_2", "half_fold"):
        data = np.load(MESHES / f"{pose}.npz")
        v, corners = data["vertices"], [int(c) for c in data["corners"]]
        d = distribution(v, corners, strat5, "sn", tolerance=0.0)
        want = _oracle(project(v), corners, strat5, "sn")
        assert [-1 if z < 0 else int(d.labels[z]) for z in d.zones.tolist()] == want
        hists[pose] = d.histogram
    m = distance_matrix(np.stack(list(hists.values())))
    assert (m == m.T).all() and (np.diag(m) == 0).all()
    assert m[0].argmax() == 3  # folded in half is the pose furthest from flat
    assert m[0, 1] > 0 and m[0, 2] > 0


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000))
def test_orient_kernel_matches_orientation_signs_near_walls(seed):
    """The per-vertex kernel (float filter + exact fallback) against orientation_signs, on
    vertices placed on and within 1e-15 of the corner-to-corner lines."""
    from service.core.mesh.distribution import CORNER_PAIRS, vertex_signs
    from service.core.geometry.orientation import orientation_signs

    rng = np.random.default_rng(seed)
    corners = rng.uniform(-1, 1, size=(4, 2))
    t = rng.uniform(-0.5, 1.5, size=(40, 1))
    pair = rng.integers(0, 6, size=40)
    a = corners[[CORNER_PAIRS[q][0] for q in pair]]
    b = corners[[CORNER_PAIRS[q][1] for q in pair]]
    on_line = a + t * (b - a) + rng.choice([0.0, 1e-15, -1e-15], size=(40, 1))
    pts = np.concatenate([corners, on_line, rng.uniform(-1, 1, size=(10, 2))])
    vs = vertex_signs(pts, [0, 1, 2, 3], 0.0)
    configs = np.concatenate([np.broadcast_to(corners, (pts.shape[0] - 4, 4, 2)), pts[4:, None, :]], axis=1)
    want = orientation_signs(configs)
    assert (vs.signs == want[:, 4:]).all() and (vs.corner_signs == want[0, :4]).all()
    assert vs.near.tolist() == (want == 0).any(axis=1).tolist()


def test_tolerance_marks_vertices_near_a_corner_line():
    from service.core.mesh.distribution import vertex_signs

    pts = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 1e-4], [0.5, 2e-3], [0.5, 0.5]], dtype=float)
    assert vertex_signs(pts, [0, 1, 2, 3], 1e-3).near.tolist() == [True, False, True]  # 0.5,0.5 is on a diagonal
    assert vertex_signs(pts, [0, 1, 2, 3], 0.0).near.tolist() == [False, False, True]
    d = distribution(pts, [0, 1, 2, 3], build_stratification(5), "sn", tolerance=1e-3 / np.sqrt(2))
    assert d.on_wall.tolist() == [4, 6]
