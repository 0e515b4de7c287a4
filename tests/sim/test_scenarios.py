"""Seeded episodes on a small 9 x 9 cloth: every scenario runs and settles, a seed gives the
same poses, frames come every k steps, bad names and parameters are refused."""

from __future__ import annotations

import numpy as np
import pytest

from service.core.errors import InvalidInput
from service.sim.apply import edge_strain
from service.sim.scenarios import SCENARIOS, run_episode

SMALL = {"grid": [9, 9], "size": [0.24, 0.24]}


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_every_scenario_settles_on_the_table(scenario):
    poses = run_episode(scenario, 5, SMALL, episode=3)
    assert len(poses) == 1
    p = poses[0]
    assert p.settled is True and p.scenario == scenario and p.episode == 3
    assert p.vertices.shape == (81, 3) and p.faces.shape == (128, 3) and p.corners.tolist() == [0, 72, 80, 8]
    assert p.frame == p.params["sim"]["steps"] > 0
    assert p.params["sim"]["approximate"] is True and p.params["seed"] == 5
    assert p.vertices[:, 2].min() > -0.004 and p.vertices[:, 2].max() < 0.1  # on the table
    assert edge_strain(p.vertices, p.rest_vertices, p.faces) < 0.06
    assert np.allclose(p.rest_vertices[:, 2], 0)


def test_folds_do_what_they_say():
    half = run_episode("half-fold", 2, SMALL)[-1]
    # half the cloth lies on the other: its footprint is about half the flat one's
    xy = half.vertices[:, :2] - half.vertices[:, :2].mean(axis=0)
    extent = np.sort(np.linalg.svd(xy, compute_uv=False))
    flat = np.sort(np.linalg.svd(half.rest_vertices[:, :2], compute_uv=False))
    assert extent[0] == pytest.approx(flat[0] / 2, rel=0.25)
    corner = run_episode("corner-fold", 4, SMALL)[-1]
    c = corner.corners[corner.params["corner"] - 1]
    assert np.linalg.norm(corner.vertices[c, :2] - corner.params["to"]) < 0.02


def test_same_seed_same_poses_other_seed_other_poses():
    a = run_episode("drop", 11, SMALL)[-1]
    b = run_episode("drop", 11, SMALL)[-1]
    c = run_episode("drop", 12, SMALL)[-1]
    assert np.array_equal(a.vertices, b.vertices)
    drawn = [{k: v for k, v in x.params.items() if k != "sim"} for x in (a, b, c)]
    assert drawn[0] == drawn[1] != drawn[2] and drawn[0]["height"] != drawn[2]["height"]
    assert not np.allclose(a.vertices, c.vertices, atol=0.01)


def test_frames_every_k_steps_then_the_last():
    poses = run_episode("corner-fold", 1, dict(SMALL, frames=100))
    steps = poses[-1].frame
    assert [p.frame for p in poses] == list(range(0, steps, 100)) + [steps]
    assert [p.settled for p in poses] == [False] * (len(poses) - 1) + [True]
    assert poses[0].params["frames"] == 100
    assert not np.array_equal(poses[0].vertices, poses[-1].vertices)


def test_an_episode_without_time_to_settle_is_marked():
    p = run_episode("drop", 0, dict(SMALL, settle_time=0.02))[-1]
    assert p.settled is False


@pytest.mark.parametrize("args, message", [
    (("twirl", 0, None), "unknown scenario 'twirl'; the scenarios are drop, corner-fold"),
    (("drop", -1, None), "seed must be an integer >= 0"),
    (("drop", 0, {"frames": 0}), "frames must be an integer >= 1"),
    (("drop", 0, {"grid": [1, 9]}), "a grid needs at least 2 x 2 vertices"),
    (("drop", 0, {"speed": -1}), "bad simulator parameters: speed must be a positive number"),
    (("drop", 0, {"colour": "red"}), "bad simulator parameters"),
])
def test_bad_arguments_are_refused(args, message):
    with pytest.raises(InvalidInput, match=message):
        run_episode(*args)
