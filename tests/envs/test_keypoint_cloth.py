"""service.envs.KeypointCloth: gymnasium's environment checker, and the planner playing it."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from service.envs import KeypointCloth


@pytest.fixture(scope="module")
def svc(store_path_n6):
    from service.ops import Service

    return Service.from_store(store_path_n6)


def test_the_environment_checker_passes(svc):
    env = KeypointCloth(svc, n=5)
    check_env(env, skip_render_check=True)


def test_spaces_and_seeding(svc):
    env = KeypointCloth(svc, n=6, perception=0.02)
    a, info = env.reset(seed=3)
    b, _ = env.reset(seed=3)
    assert (a["points"] == b["points"]).all() and (a["target"] == b["target"]).all()
    assert a["points"].shape == (6, 2) and a["target"].shape == (20,) and env.observation_space.contains(a)
    assert 1 <= info["distance"] <= 4 and info["limit"] == int(np.ceil(2 * info["distance"])) + 2
    with pytest.raises(ValueError, match="an action is"):
        env.step({"point": 9, "to": [0.0, 0.0]})
    with pytest.raises(ValueError, match="perception must be a finite number >= 0"):
        KeypointCloth(svc, n=5, perception=-1)


def test_the_robust_planner_reaches_the_target(svc):
    env = KeypointCloth(svc, n=5, perception=0.005, actuation=0.005)
    wins = 0
    for seed in range(5):
        obs, info = env.reset(seed=seed)
        reward = 0.0
        for _ in range(info["limit"]):
            action = env.planner_action("robust")
            if action is None:  # believes it is there: observe again with a null move of a point
                action = {"point": 0, "to": obs["points"][0]}
            obs, reward, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                break
        wins += reward == 1.0
    assert wins >= 4
