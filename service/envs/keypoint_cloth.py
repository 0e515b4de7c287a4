"""``KeypointCloth``: the closed loop of :mod:`service.ops.episodes` as a Gymnasium environment.

An episode is a random n-point configuration (the cloth's keypoints, never shown exactly) and a
target stratum 1..``max_distance`` wall crossings away. Each step the agent sees

- ``points`` (n, 2): every point observed with Gaussian noise (``perception`` times the
  instance's bounding-box diagonal, a standard deviation);
- ``target`` (C(n, 3),): the target's sign vector, 1 where it has ``-`` (triple order as
  everywhere in clothstrata);

and acts with ``{"point": i (0-based), "to": [x, y]}``: point i is placed at ``to`` plus Gaussian
actuation noise (``actuation`` times the diagonal) while the others stand still. The reward is 1
when the true configuration reaches the target stratum (the episode terminates), else 0; the
episode is truncated after ``budget`` times the target's crossing distance plus 2 steps. The
planner plays the same game through :meth:`KeypointCloth.planner_action` (observe, believe the
most likely stratum, plan, first step), so a learned policy and the planner are compared on the
same footing.
"""

from __future__ import annotations

from math import ceil, comb

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..core.geometry.signs import decode
from ..ops import Service
from ..ops.episodes import World, believe, random_instance

__all__ = ["KeypointCloth"]

#: where actions and observations live (instances are standard-normal coordinates)
EXTENT = 16.0


class KeypointCloth(gym.Env):
    """Move one keypoint at a time, under perception and actuation noise, into a target stratum."""

    metadata = {"render_modes": []}

    def __init__(self, service: Service | None = None, store: str | None = None, n: int = 5,
                 perception: float = 0.01, actuation: float = 0.01, max_distance: int = 4,
                 budget: float = 2.0, samples: int = 500):
        if service is None:
            service = Service.from_store(store)
        self.svc = service
        self.atlas = service.atlas(n)
        self.n = n
        for name, v in (("perception", perception), ("actuation", actuation), ("budget", budget)):
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a finite number >= 0; got {v!r}")
        self.perception, self.actuation = float(perception), float(actuation)
        self.max_distance, self.budget, self.samples = int(max_distance), float(budget), int(samples)
        self.observation_space = spaces.Dict({
            "points": spaces.Box(-EXTENT, EXTENT, shape=(n, 2), dtype=np.float64),
            "target": spaces.MultiBinary(comb(n, 3)),
        })
        self.action_space = spaces.Dict({
            "point": spaces.Discrete(n),
            "to": spaces.Box(-EXTENT, EXTENT, shape=(2,), dtype=np.float64),
        })
        self.world: World | None = None
        self._target = None
        self._last = None

    def _obs(self) -> dict:
        Y = np.clip(self.world.observe(), -EXTENT, EXTENT)
        self._last = Y
        return {"points": Y, "target": self._target.copy()}

    def _info(self) -> dict:
        return {"moves": self.world.moves, "distance": self.distance, "limit": self.limit}

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        rng = self.np_random
        X, t, d = random_instance(self.atlas, rng, self.max_distance)
        diag = float(np.hypot(*(X.max(axis=0) - X.min(axis=0))))
        self.world = World(X, frozenset([t]), self.atlas, self.perception * diag, self.actuation * diag, rng)
        self.distance = d
        self.limit = int(ceil(self.budget * d)) + 2
        self._target = (decode(int(self.atlas.codes[t]), self.n) < 0).astype(np.int8)
        return self._obs(), self._info()

    def step(self, action):
        if self.world is None:
            raise RuntimeError("call reset() first")
        m = int(action["point"])
        to = np.asarray(action["to"], dtype=np.float64).reshape(2)
        if not (0 <= m < self.n) or not np.isfinite(to).all():
            raise ValueError(f"an action is {{'point': 0..{self.n - 1}, 'to': [x, y]}} (finite); got {action!r}")
        self.world.move(m, to)
        terminated = self.world.done
        truncated = not terminated and self.world.moves >= self.limit
        return self._obs(), float(terminated), terminated, truncated, self._info()

    def planner_action(self, planner: str = "robust") -> dict | None:
        """What the planner does with the last observation: believe the most likely stratum,
        plan to the target (``plain``, ``clearance`` or ``robust``), and take the first step;
        None when it believes it is there already or finds no plan."""
        from ..core.errors import NoPlan
        from ..core.motion.robust import Uncertainty

        w = self.world
        n = self.n
        factors = np.repeat((w.perception * np.eye(2))[None], n, axis=0) if w.perception > 0 else None
        Z, idx = believe(self.atlas, self._last, factors, self.samples, int(self.np_random.integers(1 << 31)))
        if idx in w.targets:
            return None
        unc = Uncertainty(actuation=w.actuation**2 * np.eye(2) if w.actuation > 0 else None, factors=factors)
        diag = float(np.hypot(*(Z.max(axis=0) - Z.min(axis=0))))
        kwargs = {"uncertainty": unc}
        if planner == "robust" and unc.any:
            kwargs["objective"] = "robust"
        if planner == "clearance":
            kwargs["clearance"] = 2 * max(w.perception, w.actuation) / diag
        try:
            plan = self.svc.planner(n).plan(Z, sorted(w.targets), **kwargs)
        except NoPlan:
            return None
        if not plan.steps:
            return None
        s = plan.steps[0]
        return {"point": s.move, "to": np.clip(np.asarray(s.end, dtype=np.float64), -EXTENT, EXTENT)}
