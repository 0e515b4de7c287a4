"""The ideal model of the manipulation primitives (service.core.mesh.primitives) and the batch kernel."""

from __future__ import annotations

import numpy as np
import pytest

from service.core.errors import InvalidInput
from service.core.mesh.batch import batch_counts
from service.core.mesh.distribution import absolute_tolerance, bin_zones, vertex_signs, zone_table
from service.core.mesh.primitives import (
    apply_ideal,
    bisector,
    crease_edges,
    degeneracies,
    edge_lengths,
    fold_points,
    parse_primitive,
    perturbed_lines,
    reflect,
)

from cloth_grid import grid_cloth


V, F, C = grid_cloth()


def _isometric(before, after, faces, moved):
    edges, l0 = edge_lengths(before, faces)
    _, l1 = edge_lengths(after, faces)
    keep = moved[edges[:, 0]] == moved[edges[:, 1]]
    return edges, np.abs(l1 - l0)[keep].max(), keep


@pytest.mark.parametrize("prim", [
    {"type": "fold", "line": [[0.05, -0.3], [-0.1, 0.3]]},
    {"type": "fold", "line": [[0.3, 0.13], [-0.3, -0.2]]},
    {"type": "corner-fold", "corner": 1, "to": [-0.06, -0.04]},
    {"type": "corner-fold", "corner": 3, "to": [0.01, 0.02]},
    {"type": "pick-place", "vertex": 16, "to": [0.1, -0.1]},
    {"type": "flip", "axis": [[0.0, 0.0], [1.0, 0.7]]},
])
def test_flat_cloth_keeps_every_edge_not_straddling_the_line(prim):
    out = apply_ideal(V, parse_primitive(prim), C, thickness=0.002)
    edges, err, keep = _isometric(V, out.local, F, out.moved)
    assert err < 1e-15
    assert 0 < out.moved.sum() <= V.shape[0]
    assert (~keep).sum() == crease_edges(F, out.moved).shape[0]
    if prim["type"] != "flip":
        assert (~keep).sum() > 0  # the crease: these and only these edges change
    else:
        assert keep.all()


def test_fold_reflects_the_left_part_and_lays_it_one_thickness_up():
    line = np.array([[0.0, -0.2], [0.0, 0.2]])  # going up: x < 0 is on its left
    out = apply_ideal(V, parse_primitive({"type": "fold", "line": line.tolist()}), C, thickness=0.002)
    left = V[:, 0] < 0
    assert (out.moved == left).all()
    assert np.allclose(out.local[left, 0], -V[left, 0], atol=1e-15) and np.allclose(out.local[left, 1], V[left, 1], atol=1e-15)
    assert np.array_equal(out.local[~left], V[~left])
    assert np.allclose(out.local[left, 2], 0.003 + 0.002)
    # p1 and p4 now lie exactly on p2 and p3: the half fold is degenerate
    assert degeneracies(out.local[C, :2], 1e-9) == ["p1 lands on p2", "p3 lands on p4"]


def test_a_second_fold_reverses_the_layer_order_of_what_it_turns():
    half = apply_ideal(V, parse_primitive({"type": "fold", "line": [[0, -0.2], [0, 0.2]]}), C, 0.002).local
    # fold the two-layer right half again, its top part over onto the rest
    out = apply_ideal(half, parse_primitive({"type": "fold", "line": [[0.3, 0.0], [0.0, 0.0]]}), C, 0.002)
    moved = out.moved
    top, bottom = moved & (half[:, 2] > 0.004), moved & (half[:, 2] < 0.004)
    assert top.any() and bottom.any()
    # what was on top is now the lower of the turned layers, and both rest above the stationary two
    assert out.local[top, 2].max() < out.local[bottom, 2].min()
    assert out.local[moved, 2].min() == pytest.approx(half[~moved, 2].max() + 0.002)


def test_corner_fold_lays_the_corner_on_to():
    for corner, to in [(1, (-0.06, -0.04)), (2, (0.0, 0.0)), (4, (-0.25, 0.1))]:
        out = apply_ideal(V, parse_primitive({"type": "corner-fold", "corner": corner, "to": list(to)}), C, 0.0)
        assert np.allclose(out.local[C[corner - 1], :2], to, atol=1e-15)
        assert out.grasped == C[corner - 1]


def test_bisector_and_reflection_agree_for_stacks():
    rng = np.random.default_rng(3)
    start, to = rng.normal(size=(50, 2)), rng.normal(size=(50, 2))
    lines = bisector(start, to)
    assert np.allclose(reflect(start[:, None], lines)[:, 0], to, atol=1e-12)
    xy = V[:, :2]
    stacked, moved = fold_points(xy, lines)
    for k in (0, 17, 49):  # a stack's rows are bit for bit the one-line answers
        one, m1 = fold_points(xy, lines[k])
        assert np.array_equal(stacked[k], one) and np.array_equal(moved[k], m1)


def test_misses_and_whole_cloth_warn():
    out = apply_ideal(V, parse_primitive({"type": "fold", "line": [[1.0, 0.0], [1.0, -1.0]]}), C, 0.0)
    assert not out.moved.any() and np.array_equal(out.local, V)
    assert out.warnings == ["the fold line misses the cloth: no vertex lies left of it, so nothing moved"]
    out = apply_ideal(V, parse_primitive({"type": "fold", "line": [[1.0, -1.0], [1.0, 0.0]]}), C, 0.0)
    assert out.moved.all() and "turned over as a whole" in out.warnings[0]


@pytest.mark.parametrize("spec, message", [
    ({"type": "fold", "line": [[0.1, 0.2], [0.1, 0.2]]}, "fold line is two equal points [0.1, 0.2]: a line needs two distinct points"),
    ({"type": "corner-fold", "corner": 5, "to": [0, 0]}, "corner is 1, 2, 3 or 4 (p1..p4, the corners in the order given); got 5"),
    ({"type": "corner-fold", "corner": True, "to": [0, 0]}, "corner must be an integer; got True"),
    ({"type": "twist"}, "primitive type must be one of fold, corner-fold, flip, pick-place; got 'twist'"),
    ({"type": "flip"}, "a flip primitive needs 'axis'"),
    ({"type": "fold", "line": [[0, 0], [1, float("nan")]]}, "fold line[1] must be a point [x, y] of finite numbers"),
])
def test_bad_primitives_say_what_to_change(spec, message):
    with pytest.raises(InvalidInput) as e:
        parse_primitive(spec)
    assert message in str(e.value)


def test_bad_placements_say_what_to_change():
    with pytest.raises(InvalidInput, match=r"`to` \[5.0, 0.0\] is 4.7 off the cloth's bounding box"):
        apply_ideal(V, parse_primitive({"type": "corner-fold", "corner": 1, "to": [5.0, 0.0]}), C, 0.0)
    with pytest.raises(InvalidInput, match="pick-place of vertex 300, which is not a corner, needs a physical model"):
        apply_ideal(V, parse_primitive({"type": "pick-place", "vertex": 300, "to": [0.0, 0.0]}), C, 0.0)
    with pytest.raises(InvalidInput, match="is where corner p1 .vertex 0. already lies: nothing to fold"):
        apply_ideal(V, parse_primitive({"type": "corner-fold", "corner": 1, "to": V[0, :2].tolist()}), C, 0.0)


def test_degeneracies_name_corners_on_walls():
    sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert degeneracies(sq, 1e-9) == []
    on_edge = sq.copy()
    on_edge[0] = [1.0, 0.5]  # p1 on the line p2 p3
    assert degeneracies(on_edge, 1e-9) == ["p1 lies on the line through p2 and p3 (a wall)"]
    diag = sq.copy()
    diag[0] = [1.0, 1.0]
    assert degeneracies(diag, 1e-9) == ["p1 lands on p3"]


def test_perturbed_lines_are_reproducible_and_near():
    prim = parse_primitive({"type": "corner-fold", "corner": 1, "to": [0.3, 0.2]})
    a = perturbed_lines(prim, V[:, :2], C, 1e-3, 20, seed=4)
    b = perturbed_lines(prim, V[:, :2], C, 1e-3, 20, seed=4)
    assert np.array_equal(a, b) and a.shape == (20, 2, 2)
    landed = reflect(V[C[0], :2][None, None], a)[:, 0]
    assert np.abs(landed - [0.3, 0.2]).max() < 6e-3


@pytest.mark.parametrize("kind", ["sn", "sigma"])
def test_batch_counts_equal_the_one_pose_path(stratifications_n5, kind):
    labels, table = zone_table(stratifications_n5[5], kind)
    xy = V[:, :2]
    rng = np.random.default_rng(7)
    lines = np.concatenate([rng.uniform(-0.35, 0.35, size=(70, 2, 2)),
                            [[[0.0, -0.2], [0.0, 0.2]], [[0.3, -0.2], [-0.3, 0.2]], [[-0.1, -0.2], [-0.1, 0.2]]]])
    poses, _ = fold_points(xy, lines)
    poses = np.concatenate([poses, xy[None]])
    for tol in (1e-5, 0.0, 1e-2):
        got = batch_counts(poses, C, tol, labels, table)
        for k in range(poses.shape[0]):
            vs = vertex_signs(poses[k], C, absolute_tolerance(poses[k], tol))
            d = bin_zones(vs, poses.shape[1], labels, table)
            assert np.array_equal(got.counts[k], d.counts) and got.on_wall[k] == d.on_wall.size
            assert np.array_equal(got.corner_signs[k], vs.corner_signs) and got.corner_near[k] == vs.corner_near
    assert got.corner_near[70]  # the half fold: corners coincide
