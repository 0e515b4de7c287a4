"""The plan search between distributions (service.core.mesh.planning)."""

from __future__ import annotations

import numpy as np
import pytest

from service.core.errors import InvalidInput
from service.core.mesh.batch import batch_counts
from service.core.mesh.distribution import zone_table
from service.core.mesh.planning import (
    GOALS,
    candidates,
    convex_hull,
    distances_to,
    goal_poses,
    hull_points,
    search,
)
from service.core.mesh.primitives import apply_ideal, degeneracies

from cloth_grid import grid_cloth

V, _F, C = grid_cloth()

XY = V[:, :2]


def _scorer(strat, kind, targets):
    labels, table = zone_table(strat, kind)
    calls = []

    def score(poses):
        calls.append(poses.shape[0])
        bc = batch_counts(poses, C, 1e-5, labels, table)
        return bc.counts, distances_to(bc.counts, targets)

    return score, labels, table, calls


def test_candidate_set_is_the_documented_one():
    cand = candidates(XY, C, ("fold", "corner-fold", "flip"))
    kinds = [p.type for p in cand.prims]
    assert kinds.count("fold") == 16 * 15 and kinds.count("flip") == 4
    assert kinds.count("corner-fold") == 4 * 11 * 11 - 4  # a corner's own position is no placement
    assert len(kinds) >= 500
    only = candidates(XY, C, ("pick-place",))
    assert {p.type for p in only.prims} == {"pick-place"} and {p.vertex for p in only.prims} == set(C)
    with pytest.raises(InvalidInput, match="no primitive type to plan with"):
        candidates(XY, C, ())


def test_hull_points_lie_on_the_rectangle():
    hull = convex_hull(XY)
    assert hull.shape == (4, 2)
    pts, perimeter = hull_points(XY, 24)
    assert perimeter == pytest.approx(2.0)
    on_side = np.isclose(np.abs(pts[:, 0]), 0.3) | np.isclose(np.abs(pts[:, 1]), 0.2)
    assert on_side.all()


def test_one_step_finds_a_candidates_own_distribution_exactly(stratifications_n5):
    """The target is what one grid corner fold gives: the exhaustive first step must reach it."""
    labels, table = zone_table(stratifications_n5[5], "sigma")
    to = XY[C[0]] + 0.3 * (XY[C[2]] - XY[C[0]])
    from service.core.mesh.primitives import parse_primitive

    pose = apply_ideal(V, parse_primitive({"type": "corner-fold", "corner": 1, "to": to.tolist()}), C, 0.0).local[:, :2]
    target = batch_counts(pose[None], C, 1e-5, labels, table).counts
    score, _, _, calls = _scorer(stratifications_n5[5], "sigma", target)
    start = batch_counts(XY[None], C, 1e-5, labels, table).counts
    d0 = float(distances_to(start, target)[0])
    plan = search(XY, C, score, d0, ("corner-fold",), max_steps=3, beam=2)
    assert plan.reached and plan.distances == [0.0] and len(plan.prims) == 1
    assert plan.per_step[0] >= 480 and sum(calls) >= plan.evaluated


def test_longer_plans_never_lose_to_shorter_ones(stratifications_n5):
    labels, table = zone_table(stratifications_n5[5], "sn")
    target = np.array([[100, 300, 200]])
    score, *_ = _scorer(stratifications_n5[5], "sn", target)
    start = batch_counts(XY[None], C, 1e-5, labels, table).counts
    d0 = float(distances_to(start, target)[0])
    one = search(XY, C, score, d0, ("fold", "corner-fold"), max_steps=1, beam=2)
    two = search(XY, C, score, d0, ("fold", "corner-fold"), max_steps=2, beam=2)
    assert one.distances[-1] < d0
    assert two.distances[-1] <= one.distances[-1]
    assert two.distances == sorted(two.distances, reverse=True)


def test_goals_are_the_documented_folds():
    for goal in GOALS:
        prims, pose, noisy = goal_poses(XY, C, goal, sigma=1e-4, samples=5, seed=1)
        reasons = degeneracies(pose[C], 1e-9)
        assert bool(reasons) == (goal in ("half-fold", "quarter-fold")), goal
        assert noisy.shape == (5,) + XY.shape
    _, pose, _ = goal_poses(XY, C, "corner-fold")
    assert np.allclose(pose[C[0]], XY[C[0]] + 0.4 * (XY[C[2]] - XY[C[0]]))
    _, pose, _ = goal_poses(XY, C, "diagonal-fold")  # p1 mirrored over the diagonal p2 p4
    p2, p4 = XY[C[1]], XY[C[3]]
    assert np.isclose(np.linalg.norm(pose[C[0]] - p2), np.linalg.norm(XY[C[0]] - p2))
    assert np.isclose(np.linalg.norm(pose[C[0]] - p4), np.linalg.norm(XY[C[0]] - p4))
    sv, _, sc = grid_cloth(nx=9, ny=9, w=0.4, h=0.4)
    _, pose, _ = goal_poses(sv[:, :2], sc, "diagonal-fold")  # a square: p1 onto p3, degenerate
    assert degeneracies(pose[sc], 1e-9) == ["p1 lands on p3"]
    _, pose, _ = goal_poses(XY, C, "quarter-fold")
    assert np.allclose(pose[C], XY[C[2]], atol=1e-12)  # all four corners onto p3
    with pytest.raises(InvalidInput, match="goal must be one of half-fold, quarter-fold, diagonal-fold, corner-fold"):
        goal_poses(XY, C, "fold-in-three")
