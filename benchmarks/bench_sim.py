"""One MuJoCo corner fold of a 629-vertex cloth, timed, beside its baselines (one run).

``service.sim.apply_mujoco`` with its defaults (self-collision on) against:

- ``no-self``: the same fold without cloth-cloth contact (the cheapest model that still
  drags the cloth over the table; the top layer then falls through the bottom one);
- ``ideal``: the geometric corner fold (reflection across the perpendicular bisector of
  corner -> to, numpy), the model the simulation approximates.

Printed per run: wall and CPU seconds (the machine is shared: wall time includes waiting for a
core), steps, simulated seconds, ms per step, settled, where the corner landed, the largest edge
strain, and the mean and largest vertex distance to the ideal fold. Target: <= 30 s wall on
this 2-core machine.

    python benchmarks/bench_sim.py [--to 0.0 0.0] [--corner 1] [--grid 37 17]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from common import ROOT  # noqa: F401 - puts the repository on sys.path

import service.sim.cloth as cloth  # noqa: E402
from service.sim import SimParams, apply_mujoco, grid_cloth  # noqa: E402
from service.sim.apply import edge_strain  # noqa: E402


def ideal_corner_fold(v: np.ndarray, corner: int, to: np.ndarray) -> np.ndarray:
    """Reflect every vertex on the corner's side of the perpendicular bisector of corner -> to."""
    c = v[corner, :2]
    n = (to - c) / np.linalg.norm(to - c)
    mid = (c + to) / 2
    s = (v[:, :2] - mid) @ n  # < 0 on the corner's side
    out = v.copy()
    side = s < 0
    out[side, :2] -= 2 * s[side, None] * n
    out[side, 2] += 0.004
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--to", type=float, nargs=2, default=(0.0, 0.0))
    ap.add_argument("--corner", type=int, default=1)
    ap.add_argument("--grid", type=int, nargs=2, default=(37, 17))
    a = ap.parse_args()
    g = grid_cloth(grid=tuple(a.grid))
    to = np.array(a.to)
    prim = {"type": "corner-fold", "corner": a.corner, "to": list(to)}
    corner = int(g.corners[a.corner - 1])

    t0, c0 = time.perf_counter(), time.process_time()
    ideal = ideal_corner_fold(g.rest_vertices, corner, to)
    t_ideal = time.perf_counter() - t0

    rows = []
    for name in ("mujoco", "no-self"):
        original = cloth.model_xml
        if name == "no-self":
            cloth.model_xml = lambda *args: original(*args).replace('selfcollide="auto"', 'selfcollide="none"')
        try:
            t0, c0 = time.perf_counter(), time.process_time()
            r = apply_mujoco(g.rest_vertices, g.faces, None, g.corners, prim, SimParams())
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        finally:
            cloth.model_xml = original
        d = np.linalg.norm(r.vertices[:, :2] - ideal[:, :2], axis=1)
        rows.append((name, wall, cpu, r, d))

    print(f"corner fold of a {len(g.rest_vertices)}-vertex cloth, corner p{a.corner} -> {to.tolist()}, "
          f"mujoco {rows[0][3].info['mujoco']}")
    print(f"{'model':8s} {'wall s':>7s} {'cpu s':>7s} {'steps':>6s} {'sim s':>6s} {'ms/step':>7s} "
          f"{'settled':>7s} {'corner lands at':>17s} {'strain':>7s} {'mean d':>7s} {'max d':>7s}")
    for name, wall, cpu, r, d in rows:
        i = r.info
        print(f"{name:8s} {wall:7.2f} {cpu:7.2f} {i['steps']:6d} {i['simulated_seconds']:6.2f} "
              f"{1000 * cpu / i['steps']:7.2f} {str(r.settled):>7s} "
              f"{np.array2string(r.vertices[corner, :2], precision=3):>17s} {i['max_edge_strain']:7.4f} "
              f"{d.mean():7.4f} {d.max():7.4f}")
    print(f"{'ideal':8s} {t_ideal:7.4f}   (the reference of 'mean d' / 'max d': xy distance per vertex, m)")
    wall = rows[0][1]
    print(f"mujoco / no-self wall: {wall / rows[1][1]:.2f}x; target <= 30 s: "
          f"{'met' if wall <= 30 else 'MISSED'} ({wall:.1f} s)")


if __name__ == "__main__":
    main()
