"""The project's example meshes (``examples/meshes/``), made by the simulator.

``python -m service.sim.examples --out examples/meshes`` (what ``scripts/make-example-meshes``
runs) writes, for the default 0.6 m x 0.4 m, 37 x 17 = 629-vertex grid cloth on a table at
z = 0 (vertex centres one flex radius above it), each pose as ``<name>.npz`` (``vertices``,
``faces``, ``corners``, ``grid_shape``, ``rest_vertices``) and some as ``<name>.obj``:

- ``flat``: laid flat and settled;
- ``corner_fold_1``, ``corner_fold_2``: corner p1 laid 20 % and 40 % of the way along the
  diagonal p1 -> p3 (``corner-fold``);
- ``half_fold``: the half x < 0 folded over the line x = 0 onto the other (short side onto
  short side);
- ``diagonal_fold``: the p1 side folded over the diagonal p2 -> p4;
- ``crumple``: the ``crumple`` scenario's episode of seed 0.

Every pose must have settled; the run fails otherwise. The result depends on the MuJoCo
version and on the parameters, :data:`EXAMPLE_PARAMS`: the defaults except ``speed`` 0.5 m/s
and the no-slip friction pass all the time (``noslip_after`` 0, ``noslip_while_moving``), the
defaults when the committed poses were made, kept so that the script makes those very files
again.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from .apply import apply_mujoco
from .cloth import ClothSim, mujoco_version
from .mesh import grid_cloth
from .params import SimParams
from .scenarios import run_episode

__all__ = ["EXAMPLE_PARAMS", "example_poses", "write_npz", "write_obj", "main"]

#: the parameters of the committed example poses
EXAMPLE_PARAMS = SimParams(speed=0.5, noslip_after=0.0, noslip_while_moving=True)

OBJ = ("flat", "corner_fold_1", "corner_fold_2", "half_fold")


def example_poses(params: SimParams | None = None) -> dict[str, np.ndarray]:
    """name -> vertices (V,3) of every example pose (see the module docstring)."""
    p = params or EXAMPLE_PARAMS
    g = grid_cloth()
    radius = p.material.thickness / 2
    sim = ClothSim(g.rest_vertices, g.faces, p)
    sim.set_pose(g.rest_vertices + [0, 0, radius])
    if not sim.settle():
        raise RuntimeError("the flat cloth did not settle")
    flat = sim.positions()
    poses = {"flat": flat}
    p1, p3 = g.rest_vertices[g.corners[0], :2], g.rest_vertices[g.corners[2], :2]
    prims = {
        "corner_fold_1": {"type": "corner-fold", "corner": 1, "to": (p1 + 0.2 * (p3 - p1)).tolist()},
        "corner_fold_2": {"type": "corner-fold", "corner": 1, "to": (p1 + 0.4 * (p3 - p1)).tolist()},
        "half_fold": {"type": "fold", "line": [[0.0, -1.0], [0.0, 1.0]]},
        "diagonal_fold": {"type": "fold", "line": [g.rest_vertices[g.corners[1], :2].tolist(),
                                                   g.rest_vertices[g.corners[3], :2].tolist()]},
    }
    for name, prim in prims.items():
        r = apply_mujoco(flat, g.faces, g.rest_vertices, g.corners, prim, p)
        if not r.settled:
            raise RuntimeError(f"{name} did not settle")
        poses[name] = r.vertices
    crumple = run_episode("crumple", 0, p.as_dict())[-1]
    if not crumple.settled:
        raise RuntimeError("crumple did not settle")
    poses["crumple"] = crumple.vertices
    return poses


def write_npz(path: Path, vertices: np.ndarray) -> None:
    g = grid_cloth()
    np.savez_compressed(path, vertices=np.round(vertices, 6), faces=g.faces, corners=g.corners,
                        grid_shape=np.array(g.grid_shape, dtype=np.int64), rest_vertices=g.rest_vertices)


def write_obj(path: Path, vertices: np.ndarray) -> None:
    g = grid_cloth()
    lines = [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in vertices]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in g.faces]
    path.write_text("\n".join(lines) + "\n")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description="write the example meshes")
    ap.add_argument("--out", default="examples/meshes")
    out = Path(ap.parse_args(argv).out)
    out.mkdir(parents=True, exist_ok=True)
    for name, v in example_poses().items():
        write_npz(out / f"{name}.npz", v)
        if name in OBJ:
            write_obj(out / f"{name}.obj", v)
        print(f"{name}: z {v[:, 2].min():.4f}..{v[:, 2].max():.4f}")
    print(f"mujoco {mujoco_version()}, {EXAMPLE_PARAMS}")


if __name__ == "__main__":
    main()
