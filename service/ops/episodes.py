"""The closed loop, in process: observe with noise, believe a stratum, plan, move one point, repeat.

An *episode* has a true configuration of n points (never shown to the robot) and a target
stratum. Each round the robot

1. observes every point with Gaussian noise (``perception``, a standard deviation);
2. classifies the observation under that noise (classify's Monte-Carlo, :mod:`service.core.
   perception.noise`) and believes the most likely stratum (the observation itself when it is in
   it, else the sample of that stratum nearest the observation);
3. stops if it believes it is in the target; otherwise plans from what it believes;
4. executes the plan's first step: the moved point lands at ``to`` plus Gaussian noise
   (``actuation``) in the true configuration;

until it stops or has made ``budget`` times the first plan's number of steps. The episode
succeeds when the true configuration is in the target when the robot stops. The planners:
``plain`` (the default placements), ``clearance`` (every placement keeps twice the noise level
as relative clearance, less when no such plan exists) and ``robust`` (each point placed where it
most likely lands, knowing the actuation and the perception noise).

:class:`World` is the simulated table; the Gymnasium environment (:mod:`service.envs`) runs the
same loop with a policy in the robot's place.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..core.errors import InvalidInput, NoPlan
from ..core.geometry.orientation import orientation_signs
from ..core.geometry.signs import encode, encode_many
from ..core.motion.plan import crossing_distances
from ..core.motion.robust import Uncertainty, step_success
from ..core.perception.noise import sample
from .base import ServiceBase

__all__ = ["World", "EpisodeOps", "PLANNERS", "random_instance", "believe"]

#: the planners an episode can use
PLANNERS = ("plain", "clearance", "robust")


def _general(rng, n: int) -> np.ndarray:
    while True:
        X = rng.normal(size=(n, 2))
        if (orientation_signs(X) != 0).all():
            return X


def random_instance(atlas, rng, max_distance: int = 4) -> tuple[np.ndarray, int, int]:
    """(X, target index, distance): a random configuration in general position and a target
    stratum drawn uniformly from those 1..max_distance wall crossings away."""
    while True:
        X = _general(rng, atlas.n)
        src = atlas.index_of(encode(orientation_signs(X)))
        dist = crossing_distances(atlas, [src])
        pool = np.flatnonzero((dist >= 1) & (dist <= max_distance))
        if pool.size:
            t = int(pool[rng.integers(pool.size)])
            return X, t, int(dist[t])


def believe(atlas, Y: np.ndarray, factors: np.ndarray | None, samples: int, seed: int) -> tuple[np.ndarray, int]:
    """(configuration, stratum index) the robot believes from an observation ``Y``: the most
    likely stratum under the noise (sampled), represented by ``Y`` itself when it is in it, else
    by the sample of that stratum nearest ``Y``."""
    s = orientation_signs(Y)
    own = atlas.index_of(encode(s)) if (s != 0).all() else -1
    if factors is None or not np.any(factors):
        return Y, own
    S = sample(Y, factors, samples, seed)
    sg = orientation_signs(S)
    ok = (sg != 0).all(axis=1)
    codes = encode_many(sg[ok])
    uniq, counts = np.unique(codes, return_counts=True)
    best = int(uniq[np.argmax(counts)])
    if own >= 0 and int(atlas.codes[own]) == best:
        return Y, own
    pick = np.flatnonzero(codes == best)
    cand = S[ok][pick]
    j = int(np.argmin(((cand - Y) ** 2).sum(axis=(1, 2))))
    return cand[j].copy(), atlas.index_of(best)


@dataclass
class World:
    """The true configuration of an episode: seen with noise, moved with actuation noise."""

    X: np.ndarray
    targets: frozenset
    atlas: object
    perception: float
    actuation: float
    rng: np.random.Generator
    moves: int = 0

    @property
    def stratum(self) -> int:
        return self.atlas.index_of(encode(orientation_signs(self.X)))

    @property
    def done(self) -> bool:
        return self.stratum in self.targets

    def observe(self) -> np.ndarray:
        return self.X + self.rng.normal(size=self.X.shape) * self.perception

    def move(self, m: int, to) -> None:
        """Place point m at ``to`` plus actuation noise (redrawn in the probability-0 event of a
        landing exactly on a wall)."""
        for _ in range(100):
            X = self.X.copy()
            X[m] = np.asarray(to, dtype=np.float64) + self.rng.normal(size=2) * self.actuation
            if (orientation_signs(X) != 0).all():
                self.X = X
                break
        self.moves += 1


@dataclass
class Episode:
    success: bool
    steps: int
    replans: int
    deviations: int
    first_length: int
    budget: int
    p_steps: list = field(default_factory=list)  # predicted p_success of each executed step
    landed: list = field(default_factory=list)  # whether each executed step landed as planned
    failure: str | None = None
    plan_ms: list = field(default_factory=list)


class EpisodeOps(ServiceBase):
    def _episode_planner(self, n: int):
        return self.planner(n)  # PlanOps

    def episode(self, world: World, planner: str, samples: int = 1000, budget: float = 2.0,
                seed: int = 0, replan: str = "always") -> Episode:
        """Run one closed-loop episode in ``world`` with one of :data:`PLANNERS`. ``replan``:
        ``always`` plans again after every step; ``deviation`` keeps the current plan while the
        believed stratum is the one it expects and its next ``to`` still has the planned signs
        against the believed configuration (checked exactly), and plans again otherwise."""
        atlas = world.atlas
        n = atlas.n
        P = self._episode_planner(n)
        sp, sa = world.perception, world.actuation
        factors = np.repeat((sp * np.eye(2))[None], n, axis=0) if sp > 0 else None
        unc = Uncertainty(actuation=sa * sa * np.eye(2) if sa > 0 else None, factors=factors)
        targets = np.asarray(sorted(world.targets), dtype=np.int64)
        steps = plans = deviations = 0
        limit = None
        pending, expect = [], None
        out = Episode(False, 0, 0, 0, 0, 0)
        while True:
            Y = world.observe()
            Z, believed = believe(atlas, Y, factors, samples, seed + 7919 * (plans + steps))
            if believed in world.targets:
                break
            if limit is not None and steps >= limit:
                out.failure = "budget"
                break
            if replan == "deviation" and pending and believed == expect:
                s, _ = pending.pop(0)
                Wb = Z.copy()
                Wb[s.move] = s.end
                if encode(orientation_signs(Wb)) == s.code:  # the next step still does what it says
                    out.p_steps.append(step_success(Wb, s.move, unc)[0])
                    world.move(s.move, s.end)
                    steps += 1
                    landed = _landed(world.X, Wb, s.move)
                    out.landed.append(landed)
                    deviations += not landed
                    expect = atlas.index_of(s.code)
                    continue
            kwargs = {"uncertainty": unc}
            if planner == "robust" and unc.any:
                kwargs["objective"] = "robust"
            t0 = time.perf_counter()
            plan = None
            clear = 2.0 * max(sp, sa) / _diag(Z) if planner == "clearance" else 0.0
            for _ in range(3):
                try:
                    plan = P.plan(Z, targets, clearance=clear, **kwargs)
                    break
                except NoPlan as exc:
                    if planner != "clearance" or exc.reason not in ("clearance", "not-found") or clear == 0:
                        break
                    clear = 0.0 if clear < 1e-3 else clear / 4
                except InvalidInput:  # the belief lies on a wall (probability 0): observe again
                    break
            out.plan_ms.append((time.perf_counter() - t0) * 1e3)
            plans += 1
            if plan is None or not plan.steps:
                out.failure = "no-plan"
                break
            if limit is None:
                out.first_length = len(plan.steps)
                limit = max(1, int(np.ceil(budget * len(plan.steps))))
            pending = list(zip(plan.steps[1:], plan.waypoints[1:]))
            expect = atlas.index_of(plan.steps[0].code)
            s, W = plan.steps[0], plan.waypoints[0]
            p = plan.success[0][0] if plan.success else step_success(W, s.move, unc)[0]
            out.p_steps.append(p)
            world.move(s.move, s.end)
            steps += 1
            # the executed step landed as planned when the true signs of m's triples are W's
            landed = _landed(world.X, W, s.move)
            out.landed.append(landed)
            deviations += not landed
        out.success = world.done
        out.steps, out.replans, out.deviations, out.budget = steps, max(0, plans - 1), deviations, limit or 0
        return out

    def episodes(self, n: int, episodes: int = 100, level: float = 0.01, planner: str = "robust", seed: int = 0,
                 perception: float | None = None, actuation: float | None = None, max_distance: int = 4,
                 samples: int = 1000, budget: float = 2.0, replan: str = "always") -> dict:
        """``episodes`` seeded closed-loop episodes of random n-point instances (see the module
        docstring). ``level``: the perception and actuation standard deviations relative to each
        instance's bounding-box diagonal (``perception`` / ``actuation`` override either, also
        relative); ``replan``: ``always`` or ``deviation`` (see :meth:`episode`). Returns the success rate, mean steps, re-plans and the mean predicted and
        realised step success, with one record per episode under ``"episodes"``."""
        if replan not in ("always", "deviation"):
            raise InvalidInput(f"replan must be always or deviation; got {replan!r}")
        if planner not in PLANNERS:
            raise InvalidInput(f"planner must be one of {', '.join(PLANNERS)}; got {planner!r}")
        for name, v in (("level", level), ("perception", perception), ("actuation", actuation)):
            if v is not None and not (isinstance(v, (int, float)) and np.isfinite(v) and v >= 0):
                raise InvalidInput(f"{name} must be a finite number >= 0 (relative to the diagonal); got {v!r}")
        if not (isinstance(episodes, int) and 1 <= episodes <= 100_000):
            raise InvalidInput(f"episodes must be an integer in 1..100000; got {episodes!r}")
        atlas = self.atlas(n)
        rel_p = level if perception is None else perception
        rel_a = level if actuation is None else actuation
        records = []
        for i in range(episodes):
            rng = np.random.default_rng([seed, n, i])
            X, t, d = random_instance(atlas, rng, max_distance)
            diag = _diag(X)
            world = World(X, frozenset([t]), atlas, rel_p * diag, rel_a * diag, rng)
            ep = self.episode(world, planner, samples=samples, budget=budget, seed=int(rng.integers(1 << 31)),
                              replan=replan)
            ep.distance = d
            records.append(ep)
        return _summary(records, n, planner, rel_p, rel_a, budget, replan)


def _diag(X) -> float:
    X = np.asarray(X, dtype=np.float64)
    return float(np.hypot(*(X.max(axis=0) - X.min(axis=0))))


def _landed(X_true: np.ndarray, W: np.ndarray, m: int) -> bool:
    from ..core.motion.movecells import incident

    inc = [q for q, _, _ in incident(len(W), m)]
    return bool((orientation_signs(X_true)[inc] == orientation_signs(W)[inc]).all())


def _summary(records, n, planner, rel_p, rel_a, budget, replan) -> dict:
    ok = [r for r in records if r.success]
    p_steps = [p for r in records for p in r.p_steps]
    landed = [x for r in records for x in r.landed]
    ms = [x for r in records for x in r.plan_ms]
    fails: dict = {}
    for r in records:
        if not r.success:
            fails[r.failure or "wrong-belief"] = fails.get(r.failure or "wrong-belief", 0) + 1
    return {
        "n": n,
        "planner": planner,
        "perception": rel_p,
        "actuation": rel_a,
        "budget": budget,
        "replan": replan,
        "episodes": len(records),
        "success": len(ok) / len(records),
        "mean_steps": float(np.mean([r.steps for r in ok])) if ok else None,
        "mean_first_length": float(np.mean([r.first_length for r in records])),
        "mean_distance": float(np.mean([r.distance for r in records])),
        "mean_replans": float(np.mean([r.replans for r in records])),
        "mean_deviations": float(np.mean([r.deviations for r in records])),
        "mean_p_step": float(np.mean(p_steps)) if p_steps else None,
        "landed_rate": float(np.mean(landed)) if landed else None,
        "plan_ms_p50": float(np.percentile(ms, 50)) if ms else None,
        "failures": fails,
        "records": records,
    }
