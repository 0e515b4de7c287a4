"""``apply_mujoco``: one manipulation primitive on a cloth mesh, simulated in MuJoCo.

The answer is approximate (a simulated cloth); its ``info`` says so and carries the MuJoCo
version, every parameter used and the simulated and wall-clock time.

Frames: the input's z is up. The table is the plane one flex radius (half
``Material.thickness``) below the lowest input vertex, so the lowest vertex rests on it (a
cloth given at z = 0, or at z = radius above a table at z = 0, both lie on the table); the
answer is in the input's frame and vertex order.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from .cloth import ClothSim, mujoco_version
from .errors import mujoco_module
from .mesh import check_mesh, mesh_edges
from .params import SimParams, SimResult
from .primitives import plan

__all__ = ["apply_mujoco", "simulate_stages", "edge_strain"]


def edge_strain(vertices: np.ndarray, rest: np.ndarray, faces: np.ndarray) -> float:
    """The largest relative change of an edge's length from its rest length."""
    edges, _ = mesh_edges(faces)
    l0 = np.linalg.norm(rest[edges[:, 0]] - rest[edges[:, 1]], axis=1)
    l1 = np.linalg.norm(vertices[edges[:, 0]] - vertices[edges[:, 1]], axis=1)
    return float(np.abs(l1 / l0 - 1).max())


def _params(params) -> SimParams:
    if params is None:
        return SimParams()
    if isinstance(params, SimParams):
        return params
    if isinstance(params, dict):
        try:
            return SimParams().with_(**params)
        except (TypeError, ValueError) as exc:
            from service.core.errors import InvalidInput
            raise InvalidInput(f"bad simulator parameters: {exc}") from exc
    raise TypeError("params must be a SimParams, a dict of its fields, or None")


def simulate_stages(sim: ClothSim, stages) -> bool:
    """Run the stages on ``sim`` one after the other, then settle; True when it settled."""
    for stage in stages:
        sim.move(stage.vertices, stage.segments)
    return sim.settle()


def apply_mujoco(vertices, faces, rest_vertices, corners, primitive: dict,
                 params: SimParams | dict | None = None, deadline: float | None = None) -> SimResult:
    """Simulate ``primitive`` on the cloth and return the settled (or not) pose.

    ``vertices`` (V,3) is the pose, ``faces`` (F,3) its triangles, ``rest_vertices`` (V,3) the
    flat cloth whose edge lengths are natural (None: the pose's own), ``corners`` the 4 corner
    indices p1..p4 (needed by ``corner-fold``), ``primitive`` as in the API contract,
    ``params`` a :class:`SimParams` (or a dict of its fields), ``deadline`` a
    ``time.monotonic()`` value after which :class:`SimTimeout` is raised. Raises
    :class:`SimUnavailable` without the ``mujoco`` package and ``InvalidInput`` for bad input.
    A result with ``settled=False`` did not come to rest within ``params.settle_time``: do not
    use it as a resting pose.
    """
    mujoco_module()
    started = time.perf_counter()
    p = _params(params)
    v, f, rest, c = check_mesh(vertices, faces, rest_vertices, corners)
    radius = p.material.thickness / 2
    table = float(v[:, 2].min()) - radius
    shift = np.array([0.0, 0.0, table])
    pos = v - shift
    stages, warnings = plan(pos, f, c, primitive, p)
    sim = ClothSim(rest, f, p, graspable=[i for s in stages for i in s.vertices], deadline=deadline)
    sim.set_pose(pos)
    settled = simulate_stages(sim, stages)
    out = sim.positions() + shift
    if not settled:
        warnings.append(f"the cloth did not settle within {p.settle_time} simulated seconds"
                        + (" (the simulation went unstable)" if sim.unstable else ""))
    info: dict[str, Any] = {
        "approximate": True,
        "model": "mujoco",
        "mujoco": mujoco_version(),
        "params": p.as_dict(),
        "primitive": primitive,
        "grasped": sorted({i for s in stages for i in s.vertices}),
        "table_z": table,
        "simulated_seconds": sim.time,
        "steps": sim.steps,
        "wall_seconds": time.perf_counter() - started,
        "compile_seconds": sim.compile_seconds,
        "unstable": sim.unstable,
        "max_edge_strain": edge_strain(out, rest, f),
        "warnings": warnings,
    }
    return SimResult(vertices=out, settled=settled, info=info)
