"""Service.episodes: the closed loop of observe, believe, plan, move, in process."""

from __future__ import annotations

import numpy as np
import pytest

from service.core.errors import InvalidInput
from service.core.geometry.orientation import orientation_signs
from service.core.geometry.signs import encode
from service.ops.episodes import World, believe, random_instance


def test_episodes_are_seeded_and_summarised(svc):
    a = svc.episodes(5, episodes=6, level=0.01, planner="robust", seed=4)
    b = svc.episodes(5, episodes=6, level=0.01, planner="robust", seed=4)
    assert [(r.success, r.steps, r.replans) for r in a["records"]] == [(r.success, r.steps, r.replans) for r in b["records"]]
    assert a["episodes"] == 6 and 0 <= a["success"] <= 1
    for r in a["records"]:
        assert r.steps <= r.budget == max(1, int(np.ceil(2 * r.first_length)))
        assert len(r.p_steps) == len(r.landed) == r.steps and all(0 <= p <= 1 for p in r.p_steps)
        assert r.success or r.failure in ("budget", "no-plan", None)
    assert set(a) >= {"success", "mean_steps", "mean_replans", "mean_p_step", "landed_rate", "failures"}


def test_without_noise_every_episode_succeeds_in_its_plans_length(svc):
    out = svc.episodes(5, episodes=5, level=0.0, planner="plain", seed=1)
    assert out["success"] == 1.0 and out["mean_deviations"] == 0 and out["mean_p_step"] == 1.0
    assert all(r.steps == r.first_length for r in out["records"])


def test_robust_steps_are_more_likely_than_plain_ones(svc):
    plain = svc.episodes(6, episodes=8, level=0.01, planner="plain", seed=2)
    robust = svc.episodes(6, episodes=8, level=0.01, planner="robust", seed=2)
    assert robust["mean_p_step"] > plain["mean_p_step"]
    assert robust["success"] >= plain["success"]


def test_replanning_only_on_deviation_keeps_the_plan(svc):
    out = svc.episodes(5, episodes=5, level=0.0, planner="plain", seed=1, replan="deviation")
    assert out["success"] == 1.0 and out["mean_replans"] == 0 and out["replan"] == "deviation"
    noisy = svc.episodes(5, episodes=5, level=0.01, planner="robust", seed=3, replan="deviation")
    for r in noisy["records"]:
        assert r.steps <= r.budget and len(r.p_steps) == r.steps
    with pytest.raises(InvalidInput, match="replan must be always or deviation"):
        svc.episodes(5, 1, replan="never")


def test_world_and_belief(svc):
    atlas = svc.atlas(5)
    rng = np.random.default_rng(0)
    X, t, d = random_instance(atlas, rng, 3)
    assert 1 <= d <= 3 and atlas.index_of(encode(orientation_signs(X))) != t
    w = World(X.copy(), frozenset([t]), atlas, 0.0, 0.0, rng)
    assert (w.observe() == X).all() and not w.done
    w.move(0, X[0] + 0.25)
    assert (w.X[0] == X[0] + 0.25).all() and w.moves == 1
    # the belief: the observation itself when it is in the most likely stratum
    Z, idx = believe(atlas, X, np.repeat((0.001 * np.eye(2))[None], 5, axis=0), 500, 0)
    assert (Z == X).all() and idx == atlas.index_of(encode(orientation_signs(X)))
    # a point right by a wall under large noise: the belief is a sample of the likelier side
    Y = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 3.0], [2.0, 1e-9]])
    Z, idx = believe(atlas, Y, np.repeat((0.5 * np.eye(2))[None], 5, axis=0), 2000, 1)
    assert idx == atlas.index_of(encode(orientation_signs(Z)))


def test_bad_arguments(svc):
    with pytest.raises(InvalidInput, match="planner must be one of plain, clearance, robust"):
        svc.episodes(5, 1, planner="greedy")
    with pytest.raises(InvalidInput, match="level must be a finite number >= 0"):
        svc.episodes(5, 1, level=-0.01)
    with pytest.raises(InvalidInput, match="episodes must be an integer"):
        svc.episodes(5, 0)
