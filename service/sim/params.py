"""The simulator's parameters (material, time step, motion, settling) and its result.

Every default is documented on its field; units are SI (metres, kilograms, seconds). The
defaults describe a light cotton towel of about 0.6 m x 0.4 m: nearly inextensible, limp,
with a high friction against itself and the table.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

__all__ = ["Material", "SimParams", "SimResult"]


@dataclass(frozen=True)
class Material:
    """The cloth's material, as MuJoCo flex parameters.

    - ``mass``: total mass in kg, spread equally over the vertices (default 0.1).
    - ``stretch``: time constant in s of the edge-length constraints (MuJoCo ``solref``); the
      smaller, the stiffer; at least twice the time step (default 0.004, a stretch of a few
      per cent at most under a one-point grasp).
    - ``edge_damping``: damping of the edges' length changes (default 0.001).
    - ``bending``: Young's modulus in Pa of the bending model (``elastic2d="bend"``), with the
      shell ``thickness`` below (default 2e3: limp, a fold stays folded).
    - ``bending_damping``: Rayleigh damping of the bending forces, in s (default 0.002).
    - ``contact``: time constant in s of the contacts (MuJoCo ``solref``, at least twice the
      time step): the smaller, the less a heap sinks into the table or itself (default 0.005).
    - ``friction``: sliding friction of cloth on cloth and on the table (default 0.8).
    - ``thickness``: in m; the flex radius (collision margin of vertices and triangles) is half
      of it, and two layers lie one thickness apart (default 0.004).
    - ``air_damping``: in 1/s, a crude air drag: each vertex feels ``-air_damping * m * v``
      (m its mass, v its velocity), which helps the cloth settle (default 2.0).
    """

    mass: float = 0.1
    stretch: float = 0.004
    edge_damping: float = 0.001
    bending: float = 2e3
    bending_damping: float = 0.002
    contact: float = 0.005
    friction: float = 0.8
    thickness: float = 0.004
    air_damping: float = 2.0

    def __post_init__(self):
        for name in ("mass", "stretch", "bending", "contact", "friction", "thickness"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"material {name} must be a positive number, got {value!r}")
        for name in ("edge_damping", "bending_damping", "air_damping"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"material {name} must be >= 0, got {value!r}")


@dataclass(frozen=True)
class SimParams:
    """How to simulate: the material, the integration, the grasp motions and settling.

    - ``timestep``: s (default 0.002; Euler integration, CG solver).
    - ``solver_tolerance``, ``solver_iterations``: MuJoCo's constraint solver (1e-4, 100).
    - ``noslip_iterations``: MuJoCo's no-slip friction pass (default 3), used only when a
      cloth is still moving ``noslip_after`` (0.5) simulated seconds into settling: without it
      soft friction lets a heap creep for seconds and many drops never settle; with it a
      step costs up to 20 times more on a folded cloth, so it is off while grasps move
      (unless ``noslip_while_moving``, default False).
    - ``lift_height``: least height in m a carried vertex is lifted over its straight path
      (default 0.05); the arc is at least ``lift_ratio`` (0.5) of the distance carried high,
      so a corner fold's corner moves on about the semicircle of the ideal fold.
    - ``speed``: m/s, the fastest grasped vertex's peak speed along its path (default 1.0).
    - ``hold``: s held still at the end of a motion before release (default 0.1).
    - ``settle_speed``: m/s; the cloth has settled when no vertex moved faster than this on
      average (its net displacement, see ``ClothSim.settle``) ...
    - ``settle_hold``: ... over the last this many simulated seconds (default 0.01 m/s, 0.2 s).
    - ``settle_time``: simulated seconds allowed for settling after the release (default 3.0);
      a cloth still moving then is returned with ``settled=False``.
    - ``gravity``: m/s^2 along -z (default 9.81).
    """

    material: Material = field(default_factory=Material)
    timestep: float = 0.002
    solver_tolerance: float = 1e-4
    solver_iterations: int = 100
    noslip_iterations: int = 3
    noslip_after: float = 0.5
    noslip_while_moving: bool = False
    lift_height: float = 0.05
    lift_ratio: float = 0.5
    speed: float = 1.0
    hold: float = 0.1
    settle_speed: float = 0.01
    settle_hold: float = 0.2
    settle_time: float = 3.0
    gravity: float = 9.81

    def __post_init__(self):
        for name in ("timestep", "solver_tolerance", "speed", "settle_speed", "gravity"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, got {value!r}")
        for name in ("lift_height", "lift_ratio", "hold", "settle_hold", "settle_time", "noslip_after"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be >= 0, got {value!r}")
        if self.timestep > 0.01:
            raise ValueError(f"timestep must be at most 0.01 s, got {self.timestep!r}")
        for name in ("stretch", "contact"):
            if getattr(self.material, name) < 2 * self.timestep:
                raise ValueError(
                    f"material {name} ({getattr(self.material, name)}) must be at least twice the "
                    f"timestep ({self.timestep})")
        if int(self.solver_iterations) < 1:
            raise ValueError("solver_iterations must be >= 1")
        if int(self.noslip_iterations) < 0:
            raise ValueError("noslip_iterations must be >= 0")

    def with_(self, **changes: Any) -> "SimParams":
        """A copy with some fields changed (``material`` may be a dict of its fields)."""
        if isinstance(changes.get("material"), dict):
            changes["material"] = replace(self.material, **changes["material"])
        return replace(self, **changes)

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass
class SimResult:
    """What a simulation gives: the pose (``vertices``, in the input's vertex order and frame),
    whether it settled, and ``info`` (``approximate``: True, ``model``: "mujoco", the mujoco
    version, the parameters used, simulated seconds, steps, wall seconds, and more)."""

    vertices: np.ndarray
    settled: bool
    info: dict[str, Any]
