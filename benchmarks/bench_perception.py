"""Side-by-side timings of issue 8's in-process paths (not a test; prints ratios from one run).

1. Noise: n = 6 points with sigma, 10^4 samples, ``Service.classify(points, noise=...)``
   (sampling, exact signs of every sample, strata and state probabilities) against today's
   ``Service.classify(points)`` and ``Service.classify_array`` on 10^4 configurations (the same
   classification work without the sampling). Target: < 10 ms.
2. Trajectories: 10^4 frames of 6 points (a random walk with many crossings)
   ``Service.label_trajectory`` (every frame's stratum and states, every crossing with its exact
   time, alignment, adjacency check) against ``Service.classify_array`` on the same 10^4 frames
   (per-frame strata only) and the core's ``crossings`` alone. Target: < 1 s.

Each figure is the best of ``--repeat`` runs (the machine is shared).
Usage: python benchmarks/bench_perception.py [--database-url PATH] [--repeat 7]
(without a store at PATH one is built into a temporary directory first).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from common import store_url  # noqa: E402 - first: puts the repository on sys.path

from service.core.perception.trajectory import crossings  # noqa: E402
from service.ops import Service  # noqa: E402


def best(fn, repeat: int) -> float:
    out = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        out = min(out, time.perf_counter() - t)
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--database-url")
    ap.add_argument("--repeat", type=int, default=7)
    args = ap.parse_args()
    svc = Service.from_store(store_url(args.database_url))
    r = args.repeat

    pts = [[0, 0], [0.4, 0], [0.4, 0.3], [0, 0.3], [0.1, 0.2], [0.3, 0.02]]
    noise = {"sigma": 0.01, "samples": 10_000, "seed": 0}
    answer = svc.classify(pts, noise=noise)
    batch = np.random.default_rng(0).normal(np.asarray(pts), 0.01, (10_000, 6, 2))
    t_noise = best(lambda: svc.classify(pts, noise=noise), r)
    t_plain = best(lambda: svc.classify(pts), r * 20)
    t_array = best(lambda: svc.classify_array(batch), r)
    p = answer["probabilities"]
    print("noise: n = 6, 10^4 samples, in process")
    print(f"   classify(points)                  {t_plain * 1e3:8.3f} ms   (today's classify)")
    print(f"   classify_array(10^4 configs)      {t_array * 1e3:8.3f} ms   (the same classification, no sampling)")
    print(
        f"   classify(points, noise)           {t_noise * 1e3:8.3f} ms   -> {t_noise / t_array:.2f}x classify_array, "
        f"{t_noise / t_plain:.0f}x one classify (target < 10 ms); {p['strata_count']} strata reached, "
        f"p_wrong {p['p_wrong']:.4f} +- {p['interval']:.4f}"
    )

    rng = np.random.default_rng(0)
    walk = np.cumsum(rng.normal(0, 0.05, (10_000, 6, 2)), axis=0) + rng.random((1, 6, 2)) * 3
    labelled = svc.label_trajectory(walk)
    t_label = best(lambda: svc.label_trajectory(walk), max(3, r // 2))
    t_core = best(lambda: crossings(walk), max(3, r // 2))
    t_frames = best(lambda: svc.classify_array(walk), r)
    s = labelled["summary"]
    print(f"trajectory: 10^4 frames of 6 points, {s['events']} crossings ({s['simultaneous']} simultaneous), in process")
    print(f"   classify_array(10^4 frames)       {t_frames * 1e3:8.1f} ms   (strata per frame only)")
    print(f"   core crossings()                  {t_core * 1e3:8.1f} ms")
    print(
        f"   label_trajectory(frames)          {t_label * 1e3:8.1f} ms   -> {t_label / t_frames:.1f}x classify_array "
        f"(target < 1000 ms)"
    )


if __name__ == "__main__":
    main()
