"""The dataset pipeline end to end: ``clothstrata simulate`` of 200 poses, then ``clothstrata learn``.

1. ``simulate`` (MuJoCo episodes of every scenario: drops, folds, a flip, crumples; 64 x 64 depth;
   sn and sigma labels) with a process pool of ``--workers`` (default 2). Goal: 200 poses in
   <= 15 min on this 2-core machine. Printed: the wall time, the CPU time of the workers, and
   per pose the share of each stage, measured again side by side on the poses it wrote: the
   simulation (the dataset's own ``sim`` seconds), rendering (``service.sim.render``) and
   labelling (``frame_rows``, the code of ``clothstrata label``).
2. ``learn`` on it: the held-out L1 error of the sn distribution against the constant predictor
   trained on the same split. Goal: at most half the constant's.

    python benchmarks/bench_dataset.py [--episodes 200] [--workers 2] [--out poses.parquet] [--reuse]
        [--database-url data/clothstrata.sqlite]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import tempfile
import time
from pathlib import Path

import numpy as np

from common import store_url  # noqa: F401 - puts the repository on sys.path

from service.io.meshes import MeshData  # noqa: E402
from service.label.run import _service, frame_rows  # noqa: E402
from service.label.simulate import SCENARIOS, simulate  # noqa: E402
from service.learn.model import train  # noqa: E402
from service.sim import load  # noqa: E402
from service.sim.render import render  # noqa: E402


def children_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    s = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime + s.ru_utime + s.ru_stime


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=200)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--size", type=int, default=64)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=None)
    ap.add_argument("--grid", default=None, metavar="NX,NY", help="the cloth's grid (default the simulator's 37,17)")
    ap.add_argument("--reuse", action="store_true", help="learn on --out as it is (no simulation)")
    ap.add_argument("--database-url", default=None)
    args = ap.parse_args()
    url = store_url(args.database_url)
    out = Path(args.out or Path(tempfile.mkdtemp(prefix="clothstrata-dataset-")) / "poses.parquet")
    if not args.reuse:
        print(f"simulate: {args.episodes} episodes of {', '.join(SCENARIOS)}; {args.size} x {args.size}; "
              f"grid {args.grid or '37,17'}; {args.workers} workers; {os.cpu_count()} CPUs; "
              f"load average {os.getloadavg()[0]:.1f}", flush=True)
        cpu0, t0 = children_cpu(), time.perf_counter()
        params = {"grid": [int(x) for x in args.grid.split(",")]} if args.grid else None
        info = simulate(list(SCENARIOS), args.episodes, str(out), seed=args.seed, size=args.size, workers=args.workers,
                        database_url=url, params=params, progress=True)
        wall, cpu = time.perf_counter() - t0, children_cpu() - cpu0
        print(f"  {info['rows']} poses in {wall:.1f} s wall ({wall / 60:.2f} min; goal <= 15 min: "
              f"{'met' if wall <= 900 else 'NOT met'}), {cpu:.1f} s CPU; {info['unsettled']} did not settle")
        print(f"  per pose: {wall / info['rows']:.2f} s wall, {cpu / info['rows']:.2f} s CPU; 200 poses on 2 free "
              f"cores would take about {200 * cpu / info['rows'] / 2 / 60:.1f} min")
    rows = list(load(out, ["vertices", "faces", "corners", "rest_vertices", "params", "settled", "scenario"]))
    sim_s = [json.loads(r["params"]).get("sim", {}).get("simulated_seconds", float("nan")) for r in rows]
    svc = _service(url)
    t = time.perf_counter()
    for r in rows:
        render(r["vertices"], r["faces"], r["corners"], args.size)
    render_s = (time.perf_counter() - t) / len(rows)
    t = time.perf_counter()
    for r in rows:
        frame_rows(svc, MeshData(r["vertices"], r["faces"], r["corners"], r["rest_vertices"]), r["corners"],
                   ["sn", "sigma"], [5], 1e-5, None, None, 0, 0)
    label_s = (time.perf_counter() - t) / len(rows)
    print(f"  stages per pose, side by side on these poses: render {render_s * 1e3:.2f} ms, label (sn + sigma) "
          f"{label_s * 1e3:.2f} ms; simulated time {np.nanmean(sim_s):.2f} s a pose (simulation is the rest)")
    by = {}
    for r in rows:
        by.setdefault(r["scenario"], []).append(r["settled"])
    print("  settled per scenario: " + ", ".join(f"{k} {sum(v)}/{len(v)}" for k, v in sorted(by.items())))
    t = time.perf_counter()
    m = train(out, str(out) + ".model")
    print(f"learn: {m['n_train']} training poses, {m['n_test']} held out ({time.perf_counter() - t:.1f} s)")
    ratio = m["l1_model"] / m["l1_constant"] if m["l1_constant"] else float("nan")
    print(f"  sn distribution, held-out mean L1: model {m['l1_model']:.4f}, constant {m['l1_constant']:.4f}, "
          f"ratio {ratio:.2f} (goal <= 0.5: {'met' if ratio <= 0.5 else 'NOT met'})")
    print(f"  sigma: model {m['kinds']['sigma']['l1_model']:.4f}, constant {m['kinds']['sigma']['l1_constant']:.4f}")
    print(f"  most populated sn state, accuracy: model {m['accuracy_model']:.3f}, constant {m['accuracy_constant']:.3f}")
    print(f"dataset: {out}")


if __name__ == "__main__":
    main()
