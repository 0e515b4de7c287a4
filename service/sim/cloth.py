"""A cloth on a table in MuJoCo: the model, its pose, grasps that follow paths, settling.

The cloth is one MuJoCo *flexcomp* (``type="direct"``: any triangle mesh, a grid or not) of
point masses with three slide joints each. Its edges keep their rest lengths through flex
edge equality constraints (``Material.stretch``), it bends through MuJoCo's flex bending model
(``Material.bending``), collides with itself and with the table (an infinite plane at z = 0 of
the simulation frame) with ``Material.friction``. Natural edge lengths (and the flat bending
reference) come from the rest vertices; the pose is set separately, so a folded pose can be
simulated with the lengths of its flat cloth.

A grasp is a mocap body per grasped vertex joined to it by a ``connect`` equality that is off
until the grasp; the mocap bodies follow paths (see :mod:`service.sim.motions`), hold, and let
go. Settling is detected, never assumed: after the last release the simulation runs until no
vertex moved faster than ``SimParams.settle_speed`` for ``SimParams.settle_hold`` simulated
seconds, within ``SimParams.settle_time``; :meth:`ClothSim.settle` says whether it did. (See :meth:`ClothSim.settle`
for the exact test.) A MuJoCo instability (bad accelerations, which make MuJoCo reset the state) is recorded and
makes a pose unsettled too.

Everything here is approximate: a model of a cloth, not the cloth.
"""

from __future__ import annotations

import math
import time
from typing import Callable, Iterable, Sequence

import numpy as np

from .errors import SimTimeout, mujoco_module
from .params import SimParams

__all__ = ["ClothSim", "Segment", "mujoco_version"]

# A path segment: given the grasped vertices' start positions (K,3), a function of the time
# since the segment's start giving their positions, and the segment's duration.
Segment = Callable[[np.ndarray], tuple[Callable[[float], np.ndarray], float]]

_DEADLINE_EVERY = 20  # steps between two looks at the wall clock


def mujoco_version() -> str:
    """The installed MuJoCo's version (raises SimUnavailable without it)."""
    return mujoco_module().__version__


def _fmt(values: np.ndarray) -> str:
    return " ".join(f"{x:.9g}" for x in np.asarray(values).ravel())


def model_xml(rest: np.ndarray, faces: np.ndarray, graspable: Sequence[int], params: SimParams) -> str:
    """The MJCF text of the cloth (bodies at ``rest``), the table and one mocap per graspable."""
    mat = params.material
    radius = mat.thickness / 2
    mass = mat.mass
    bodies = "\n".join(
        f'    <body name="grip{k}" mocap="true" pos="{_fmt(rest[v])}"/>' for k, v in enumerate(graspable))
    connects = "\n".join(
        f'    <connect name="grasp{k}" body1="cloth_{v}" body2="grip{k}" anchor="0 0 0" '
        f'active="false" solref="{2 * params.timestep:.9g} 1"/>' for k, v in enumerate(graspable))
    # the inertia box only matters for MuJoCo's bookkeeping (point masses on slide joints)
    return f"""<mujoco model="clothstrata-cloth">
  <option timestep="{params.timestep:.9g}" gravity="0 0 {-params.gravity:.9g}" integrator="Euler"
          solver="CG" tolerance="{params.solver_tolerance:.9g}" iterations="{int(params.solver_iterations)}"
          cone="pyramidal" noslip_iterations="0"/>
  <size memory="{max(64, 1 + len(rest) // 4)}M"/>
  <worldbody>
    <geom name="table" type="plane" size="0 0 1" friction="{mat.friction:.9g} 0.005 0.0001"/>
{bodies}
    <flexcomp name="cloth" type="direct" dim="2" radius="{radius:.9g}" mass="{mass:.9g}"
              inertiabox="{max(radius, 1e-4):.9g}" point="{_fmt(rest)}" element="{_fmt(faces)}">
      <edge equality="true" damping="{mat.edge_damping:.9g}" solref="{mat.stretch:.9g} 1"/>
      <elasticity young="{mat.bending:.9g}" poisson="0" thickness="{mat.thickness:.9g}"
                  elastic2d="bend" damping="{mat.bending_damping:.9g}"/>
      <contact selfcollide="auto" friction="{mat.friction:.9g} 0.005 0.0001" condim="3"
               solref="{mat.contact:.9g} 1"/>
    </flexcomp>
  </worldbody>
  <equality>
{connects}
  </equality>
</mujoco>"""


class ClothSim:
    """One cloth in MuJoCo, in the *simulation frame* (table plane at z = 0).

    ``rest`` (V,3) and ``faces`` (F,3) define the cloth; ``graspable`` lists every vertex that a
    later :meth:`move` may grasp (a mocap body is made for each); ``deadline`` is a
    ``time.monotonic()`` value after which any stepping raises :class:`SimTimeout`.
    """

    def __init__(self, rest: np.ndarray, faces: np.ndarray, params: SimParams | None = None,
                 graspable: Iterable[int] = (), deadline: float | None = None):
        mujoco = mujoco_module()
        self.params = params or SimParams()
        self.rest = np.asarray(rest, dtype=np.float64)
        self.faces = np.asarray(faces, dtype=np.int64)
        self.graspable = [int(v) for v in dict.fromkeys(int(v) for v in graspable)]
        self.deadline = deadline
        self._mj = mujoco
        started = time.perf_counter()
        try:
            self.model = mujoco.MjModel.from_xml_string(model_xml(self.rest, self.faces, self.graspable, self.params))
        except ValueError as exc:  # MuJoCo's compiler refuses the mesh
            from service.core.errors import InvalidInput
            raise InvalidInput(f"MuJoCo cannot build this cloth: {exc}") from exc
        self.data = mujoco.MjData(self.model)
        self.compile_seconds = time.perf_counter() - started
        m = self.model
        flex_bodies = m.flex_vertbodyid[m.flex_vertadr[0]: m.flex_vertadr[0] + m.flex_vertnum[0]]
        if len(flex_bodies) != len(self.rest):
            raise RuntimeError("MuJoCo's flex has another vertex count than the mesh")
        qadr = m.jnt_qposadr[m.body_jntadr[flex_bodies]]
        dadr = m.body_dofadr[flex_bodies]
        self._q = (qadr[:, None] + np.arange(3)).ravel()
        self._d = (dadr[:, None] + np.arange(3)).ravel()
        # air drag as an applied force: -air_damping * vertex mass * velocity
        self._drag = self.params.material.air_damping * self.params.material.mass / len(self.rest)
        self._grip = {v: k for k, v in enumerate(self.graspable)}
        self.steps = 0
        self.unstable = False
        #: called after every step with this ClothSim (e.g. to record frames), or None
        self.observer: Callable[["ClothSim"], None] | None = None
        self._bad = int(mujoco.mjtWarning.mjWARN_BADQACC)
        self._noslip_moving = int(self.params.noslip_iterations) if self.params.noslip_while_moving else 0
        m.opt.noslip_iterations = self._noslip_moving

    # -- pose ---------------------------------------------------------------------------------
    @property
    def time(self) -> float:
        return self.steps * self.params.timestep

    def set_pose(self, vertices: np.ndarray) -> None:
        """Put the vertices at ``vertices`` (V,3), at rest (zero velocity)."""
        v = np.asarray(vertices, dtype=np.float64)
        self.data.qpos[self._q] = (v - self.rest).ravel()
        self.data.qvel[:] = 0
        self._mj.mj_forward(self.model, self.data)

    def positions(self) -> np.ndarray:
        """The vertices' positions (V,3) now."""
        return self.rest + self.data.qpos[self._q].reshape(-1, 3)

    def max_speed(self) -> float:
        return float(np.sqrt((self.data.qvel[self._d].reshape(-1, 3) ** 2).sum(axis=1).max()))

    # -- stepping -----------------------------------------------------------------------------
    def _step(self) -> None:
        if self.deadline is not None and self.steps % _DEADLINE_EVERY == 0 \
                and time.monotonic() > self.deadline:
            raise SimTimeout(
                f"the simulation passed its deadline after {self.time:.3f} simulated seconds "
                f"({self.steps} steps)", simulated=self.time, steps=self.steps)
        if self._drag:
            self.data.qfrc_applied[self._d] = -self._drag * self.data.qvel[self._d]
        self._mj.mj_step(self.model, self.data)
        self.steps += 1
        if self.data.warning[self._bad].number:
            self.unstable = True
        if self.observer is not None:
            self.observer(self)

    def run(self, seconds: float) -> None:
        """Step for ``seconds`` of simulated time with whatever is grasped held still."""
        for _ in range(int(math.ceil(seconds / self.params.timestep - 1e-9))):
            self._step()

    # -- grasps -------------------------------------------------------------------------------
    def grasp(self, vertices: Sequence[int]) -> np.ndarray:
        """Grasp these vertices where they are; return their positions (K,3)."""
        pos = self.positions()[list(vertices)]
        for v, p in zip(vertices, pos):
            k = self._grip[int(v)]
            self.data.mocap_pos[k] = p
            self.data.eq_active[k] = 1
        return pos

    def release(self, vertices: Sequence[int] | None = None) -> None:
        for v in (self.graspable if vertices is None else vertices):
            self.data.eq_active[self._grip[int(v)]] = 0

    def move(self, vertices: Sequence[int], segments: Sequence[Segment], hold: float | None = None,
             release: bool = True) -> np.ndarray:
        """Grasp ``vertices``, carry them along ``segments`` one after the other, hold them still
        for ``hold`` seconds (default ``params.hold``) and release them (unless ``release`` is
        False). Return where the path ended (K,3)."""
        vertices = [int(v) for v in vertices]
        ids = [self._grip[v] for v in vertices]
        target = self.grasp(vertices)
        dt = self.params.timestep
        for segment in segments:
            at, duration = segment(target)
            n = max(1, int(math.ceil(duration / dt - 1e-9)))
            for i in range(1, n + 1):
                self.data.mocap_pos[ids] = at(min(i * dt, duration))
                self._step()
            target = np.asarray(at(duration), dtype=np.float64)
        self.run(self.params.hold if hold is None else hold)
        if release:
            self.release(vertices)
        return target

    # -- settling -----------------------------------------------------------------------------
    def settle(self, budget: float | None = None) -> bool:
        """Step until the cloth has settled (True) or ``budget`` simulated seconds (default
        ``params.settle_time``) have passed (False); an instability is never settled.

        Settled means: over the last ``settle_hold`` seconds no vertex strayed farther than
        ``settle_speed * settle_hold`` from where it is now (sampled 8 times in that window),
        i.e. no vertex moved faster than ``settle_speed`` on average. A net displacement, not an
        instantaneous speed, so that a vertex buzzing in place between two contacts does not
        hide a cloth at rest, while a slow creep (a fold unrolling) is still caught."""
        p = self.params
        budget = p.settle_time if budget is None else budget
        # first without MuJoCo's no-slip pass (its cost grows with the square of the contacts);
        # a cloth still creeping after ``noslip_after`` seconds gets it for the rest of the budget
        first = min(budget, p.noslip_after) if p.noslip_iterations else budget
        if self._settle(first):
            return True
        if first >= budget:
            return False
        self.model.opt.noslip_iterations = int(p.noslip_iterations)
        try:
            return self._settle(budget - first)
        finally:
            self.model.opt.noslip_iterations = self._noslip_moving

    def _settle(self, budget: float) -> bool:
        p = self.params
        every = max(1, int(round(p.settle_hold / 8 / p.timestep)))
        window = int(math.ceil(p.settle_hold / (every * p.timestep) - 1e-9))
        tol = p.settle_speed * p.settle_hold
        snapshots: list[np.ndarray] = [self.positions()]
        for i in range(1, int(math.ceil(budget / p.timestep - 1e-9)) + 1):
            self._step()
            if i % every:
                continue
            now = self.positions()
            snapshots.append(now)
            snapshots = snapshots[-(window + 1):]
            if len(snapshots) == window + 1 and max(
                    float(((s - now) ** 2).sum(axis=1).max()) for s in snapshots[:-1]) < tol * tol:
                return not self.unstable and bool(np.isfinite(now).all())
        return False
