"""Seeded simulated episodes of a cloth on a table: ``run_episode(scenario, seed, params)``.

Each episode starts from the flat grid cloth (:func:`service.sim.grid_cloth`, by default
0.6 m x 0.4 m, 37 x 17 = 629 vertices) turned about the vertical by a yaw drawn uniformly in
[0, 2 pi) and moved by up to 5 cm in x and y, lying on the table (z = 0; vertex centres one
flex radius above it). Then one scenario runs, with its parameters drawn from the ranges below,
and the cloth settles. The same (scenario, seed, params) gives the same poses, bit for bit, on
the same machine and MuJoCo version.

=============== =====================================================================
scenario        what happens (parameter ranges, drawn uniformly)
=============== =====================================================================
drop            a random vertex is grasped, lifted to ``height`` in [0.15, 0.40] m while
                moved by ``shift`` (a random direction, length in [0, 0.10] m), held
                0.3 s so the cloth hangs from it, and let go: the cloth falls in a heap
corner-fold     corner ``corner`` in 1..4 is laid at a random point ``to`` of the cloth,
                at rest coordinates ``(u, v)`` in [0.15, 0.85] of its sides (the
                ``corner-fold`` primitive)
half-fold       folded in half across its long side (p = 0.5) or its short side, along
                the midline moved by ``offset`` in [-5, 5] % of that side, either half
                onto the other (the ``fold`` primitive)
diagonal-fold   folded along the diagonal p1-p3 or p2-p4, either half onto the other,
                its ends moved by up to 1 cm (``jitter``)
flip            turned over about an axis through the centre (moved by up to 5 cm) at
                an ``angle`` in [0, pi) (the ``flip`` primitive)
crumple         two vertices at least 0.15 m apart are grasped, lifted by ``height`` in
                [0.08, 0.20] m, twisted about the vertical through their midpoint by
                ``twist`` in +-[90, 270] degrees, brought together to ``squeeze`` in
                [0.3, 0.8] of their distance, lowered to the table and let go
=============== =====================================================================

``params`` (a dict, all optional): ``frames`` = k records a pose every k steps from the
start (``settled`` False: they are moving) and the last pose; ``size`` [lx, ly] and ``grid``
[nx, ny] of the cloth; ``material`` (a dict of :class:`Material` fields) and any other
:class:`SimParams` field. Without ``frames`` the answer is one pose, the last.

Each :class:`Pose` has ``vertices`` (V,3), ``faces``, ``corners``, ``rest_vertices`` (the flat
grid, centred, unturned), ``settled``, ``frame`` (the step it was taken at), ``scenario``,
``episode`` (as given, else None) and ``params``: what was drawn, plus ``sim`` (approximate:
true, the MuJoCo version, simulated seconds, steps, wall seconds, every SimParams field).
A last pose that did not settle within ``settle_time`` has ``settled`` False: keep it marked,
do not use it as a resting pose.

Importing this module needs MuJoCo: without the ``[sim]`` extra it raises
:class:`SimUnavailable` (an ImportError) saying how to install it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from service.core.errors import InvalidInput

from . import motions
from .apply import _params, simulate_stages
from .cloth import ClothSim, mujoco_version
from .errors import mujoco_module
from .mesh import ClothMesh, grid_cloth
from .primitives import Stage, plan

__all__ = ["SCENARIOS", "Pose", "run_episode"]

mujoco_module()  # an episode function that cannot run is no use: fail at import, with the hint

SCENARIOS = ("drop", "corner-fold", "half-fold", "diagonal-fold", "flip", "crumple")
_OWN = ("frames", "size", "grid")


@dataclass
class Pose:
    """One simulated pose of an episode (see the module docstring)."""

    vertices: np.ndarray
    faces: np.ndarray
    corners: np.ndarray
    rest_vertices: np.ndarray
    settled: bool
    frame: int
    scenario: str
    episode: int | None = None
    params: dict[str, Any] = field(default_factory=dict)


def _start(mesh: ClothMesh, rng: np.random.Generator, radius: float) -> tuple[np.ndarray, dict]:
    yaw = float(rng.uniform(0, 2 * math.pi))
    shift = rng.uniform(-0.05, 0.05, 2)
    c, s = math.cos(yaw), math.sin(yaw)
    v = mesh.rest_vertices.copy()
    v[:, :2] = v[:, :2] @ np.array([[c, s], [-s, c]]) + shift
    v[:, 2] = radius
    return v, {"yaw": yaw, "offset": shift.tolist()}


def _at(pos: np.ndarray, corners: np.ndarray, u: float, v: float) -> np.ndarray:
    """The point at rest coordinates (u, v) in [0, 1]^2 of the flat (turned) cloth."""
    p1, p2, _, p4 = (pos[int(k), :2] for k in corners)
    return p1 + u * (p2 - p1) + v * (p4 - p1)


def _stages(scenario: str, pos: np.ndarray, mesh: ClothMesh, rng: np.random.Generator, p, radius: float):
    c = mesh.corners
    drawn: dict[str, Any] = {}
    if scenario == "corner-fold":
        corner = int(rng.integers(1, 5))
        u, v = rng.uniform(0.15, 0.85, 2)
        to = _at(pos, c, u, v)
        drawn.update(corner=corner, to=to.tolist(), uv=[float(u), float(v)])
        return plan(pos, mesh.faces, c, {"type": "corner-fold", "corner": corner, "to": to.tolist()}, p)[0], drawn
    if scenario == "half-fold":
        long = bool(rng.random() < 0.5)
        offset = float(rng.uniform(-0.05, 0.05))
        forward = bool(rng.random() < 0.5)
        side = 0.5 + offset
        # across the long side (p1p2, the x side of the grid): the line u = side
        a, b = (_at(pos, c, side, 0), _at(pos, c, side, 1)) if long else (_at(pos, c, 0, side), _at(pos, c, 1, side))
        if not forward:
            a, b = b, a
        drawn.update(across="long" if long else "short", offset=offset, line=[a.tolist(), b.tolist()])
        return plan(pos, mesh.faces, c, {"type": "fold", "line": [a.tolist(), b.tolist()]}, p)[0], drawn
    if scenario == "diagonal-fold":
        first = bool(rng.random() < 0.5)
        i, j = (0, 2) if first else (1, 3)
        a, b = pos[int(c[i]), :2], pos[int(c[j]), :2]
        jitter = rng.uniform(-0.01, 0.01, (2, 2))
        a, b = a + jitter[0], b + jitter[1]
        if rng.random() < 0.5:
            a, b = b, a
        drawn.update(diagonal="p1-p3" if first else "p2-p4", line=[a.tolist(), b.tolist()])
        return plan(pos, mesh.faces, c, {"type": "fold", "line": [a.tolist(), b.tolist()]}, p)[0], drawn
    if scenario == "flip":
        angle = float(rng.uniform(0, math.pi))
        centre = pos[:, :2].mean(axis=0) + rng.uniform(-0.05, 0.05, 2)
        d = np.array([math.cos(angle), math.sin(angle)])
        axis = [centre.tolist(), (centre + d).tolist()]
        drawn.update(angle=angle, axis=axis)
        return plan(pos, mesh.faces, c, {"type": "flip", "axis": axis}, p)[0], drawn
    if scenario == "drop":
        vertex = int(rng.integers(len(pos)))
        height = float(rng.uniform(0.15, 0.40))
        phi = rng.uniform(0, 2 * math.pi)
        shift = float(rng.uniform(0, 0.10)) * np.array([math.cos(phi), math.sin(phi)])
        goal = np.array([[pos[vertex, 0] + shift[0], pos[vertex, 1] + shift[1], height]])
        drawn.update(vertex=vertex, height=height, shift=shift.tolist())
        return [Stage([vertex], [motions.arc(goal, 0.0, p.speed), _hold(0.3)])], drawn
    if scenario == "crumple":
        for _ in range(1000):
            a, b = (int(x) for x in rng.choice(len(pos), 2, replace=False))
            if np.linalg.norm(pos[a, :2] - pos[b, :2]) >= 0.15:
                break
        else:
            raise InvalidInput("the cloth is too small for a crumple: no two vertices 0.15 m apart")
        height = float(rng.uniform(0.08, 0.20))
        twist = float(rng.uniform(math.pi / 2, 3 * math.pi / 2)) * (1 if rng.random() < 0.5 else -1)
        squeeze = float(rng.uniform(0.3, 0.8))
        mid = np.append((pos[a, :2] + pos[b, :2]) / 2, radius + height)
        rot = motions.rotation_matrix(np.array([0.0, 0.0, 1.0]), twist)
        lifted = pos[[a, b]] + [0, 0, height]
        ends = mid + (lifted - mid) @ rot.T
        goal = mid + (ends - mid) * [squeeze, squeeze, 0]
        goal[:, 2] = 3.5 * radius
        drawn.update(vertices=[a, b], height=height, twist=twist, squeeze=squeeze)
        segments = [motions.translate(np.array([0.0, 0.0, height]), p.speed),
                    motions.rotate(mid, np.array([0.0, 0.0, 1.0]), twist, p.speed),
                    motions.arc(goal, 0.0, p.speed)]
        return [Stage([a, b], segments)], drawn
    raise InvalidInput(f"unknown scenario {scenario!r}; the scenarios are {', '.join(SCENARIOS)}")


def _hold(seconds: float):
    def segment(start):
        start = np.asarray(start, dtype=np.float64)
        return (lambda t: start), seconds
    return segment


def run_episode(scenario: str, seed: int, params: dict | None = None, episode: int | None = None,
                deadline: float | None = None) -> list[Pose]:
    """The poses of one seeded episode: the last (settled or marked not), or with
    ``params["frames"]`` = k one every k steps and the last. See the module docstring."""
    mujoco_module()
    started = time.perf_counter()
    if scenario not in SCENARIOS:
        raise InvalidInput(f"unknown scenario {scenario!r}; the scenarios are {', '.join(SCENARIOS)}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InvalidInput(f"seed must be an integer >= 0; got {seed!r}")
    given = dict(params or {})
    frames = given.pop("frames", None)
    if frames is not None and (isinstance(frames, bool) or not isinstance(frames, (int, np.integer)) or frames < 1):
        raise InvalidInput(f"frames must be an integer >= 1 (a pose every that many steps); got {frames!r}")
    size = tuple(given.pop("size", (0.6, 0.4)))
    grid = tuple(given.pop("grid", (37, 17)))
    p = _params(given)
    mesh = grid_cloth(size, grid)
    radius = p.material.thickness / 2
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), SCENARIOS.index(scenario)]))
    pos, drawn = _start(mesh, rng, radius)
    stages, more = _stages(scenario, pos, mesh, rng, p, radius)
    drawn.update(more)

    sim = ClothSim(mesh.rest_vertices, mesh.faces, p, graspable=[i for s in stages for i in s.vertices],
                   deadline=deadline)
    sim.set_pose(pos)
    recorded: list[tuple[int, np.ndarray]] = []
    if frames:
        recorded.append((0, sim.positions()))

        def observe(s: ClothSim) -> None:
            if s.steps % frames == 0:
                recorded.append((s.steps, s.positions()))

        sim.observer = observe
    settled = simulate_stages(sim, stages)
    info = {
        "approximate": True, "model": "mujoco", "mujoco": mujoco_version(), "simulated_seconds": sim.time,
        "steps": sim.steps, "wall_seconds": time.perf_counter() - started, "unstable": sim.unstable,
        "params": p.as_dict(), "size": list(size), "grid": list(grid),
    }
    out = dict(drawn, seed=int(seed), sim=info)
    if frames:
        out["frames"] = int(frames)

    def pose(v, ok, step):
        return Pose(v, mesh.faces, mesh.corners, mesh.rest_vertices, ok, step, scenario, episode, out)

    poses = [pose(v, False, step) for step, v in recorded if step != sim.steps]
    poses.append(pose(sim.positions(), settled, sim.steps))
    return poses
