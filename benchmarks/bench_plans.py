"""Motion plans side by side with shortest transitions, in process (not a test; one run).

1. n = 6, every point movable, a random configuration (normal coordinates) and a random target
   stratum: ``Service.plan`` (the whole answer) against ``Service.shortest`` for the same source
   points and target, alternating query by query. Targets: plan p50 <= 20 ms, p99 <= 100 ms.
2. The same with a state target (a random kind and a random label of it).
3. How often a single-point plan of minimal length is found when only 1, 2 or 4 of the 6 points
   may move: random configuration, random movable set, and a target drawn uniformly from the
   strata that the movable points can reach combinatorially (so `shortest` answers); outcomes:
   minimal plan, longer plan, proven impossible for these fixed points (no-cell), or not found
   within the search budget.

Usage: python benchmarks/bench_plans.py [--database-url PATH] [--queries 300] [--movable-queries 150]
(without a store at PATH one is built into a temporary directory first).
"""

from __future__ import annotations

import argparse
import time
from collections import Counter

import numpy as np

from common import store_url  # noqa: E402 - first: puts the repository on sys.path

from service.core.errors import NoPlan  # noqa: E402
from service.core.geometry.orientation import orientation_signs  # noqa: E402
from service.core.motion.plan import crossing_distances  # noqa: E402
from service.core.geometry.signs import encode  # noqa: E402
from service.ops import Service  # noqa: E402


def _stats(ms: list[float]) -> str:
    a = np.asarray(ms)
    return f"p50 {np.percentile(a, 50):7.2f} ms  p99 {np.percentile(a, 99):7.2f} ms  max {a.max():7.2f} ms"


def _config(rng, n=6) -> list[list[float]]:
    while True:
        X = rng.normal(size=(n, 2))
        if (orientation_signs(X) != 0).all():
            return X.tolist()


def side_by_side(svc: Service, queries: int, state: bool, seed: int) -> None:
    rng = np.random.default_rng(seed)
    atlas = svc.atlas(6)
    kinds = atlas.kinds()
    plan_ms, short_ms, minimal, lengths = [], [], 0, []
    for _ in range(queries):
        pts = _config(rng)
        if state:
            kind = kinds[int(rng.integers(len(kinds)))]
            labels = atlas.state_labels(kind)
            target = {"state": svc._signs(labels[int(rng.integers(labels.size))], 6), "kind": kind}
        else:
            target = {"signs": svc._signs(atlas.codes[int(rng.integers(atlas.n_strata))], 6)}
        t = time.perf_counter()
        body = svc.plan(pts, target)
        plan_ms.append((time.perf_counter() - t) * 1e3)
        t = time.perf_counter()
        short = svc.shortest({"points": pts}, target)
        short_ms.append((time.perf_counter() - t) * 1e3)
        assert body["shortest"] == short["length"], (body["shortest"], short["length"])
        minimal += body["minimal"]
        lengths.append(body["length"])
    what = "state target " if state else "random stratum"
    print(f"n=6 to a {what} ({queries} queries, all points movable; mean length {np.mean(lengths):.1f}):")
    print(f"  Service.plan      {_stats(plan_ms)}")
    print(f"  Service.shortest  {_stats(short_ms)}")
    print(f"  plan / shortest   p50 x{np.percentile(plan_ms, 50) / np.percentile(short_ms, 50):.1f}; "
          f"minimal plans {minimal}/{queries}", flush=True)


def movable_subsets(svc: Service, queries: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    atlas = svc.atlas(6)
    print(f"n=6 with k movable points ({queries} queries each; target reachable combinatorially):")
    for k in (1, 2, 4):
        out: Counter = Counter()
        ms = []
        for _ in range(queries):
            pts = _config(rng)
            mov = sorted(int(x) for x in rng.choice(6, k, replace=False))
            src = atlas.index_of(encode(orientation_signs(np.asarray(pts))))
            dist = crossing_distances(atlas, [src], mov)
            t_index = int(rng.choice(np.flatnonzero(dist > 0)))
            target = {"signs": svc._signs(atlas.codes[t_index], 6)}
            t = time.perf_counter()
            try:
                body = svc.plan(pts, target, movable=[m + 1 for m in mov])
                out["minimal" if body["minimal"] else "longer"] += 1
            except NoPlan as exc:
                out[exc.reason] += 1
            ms.append((time.perf_counter() - t) * 1e3)
        share = {key: f"{100.0 * v / queries:.0f}%" for key, v in sorted(out.items())}
        print(f"  k={k}: {share}  ({_stats(ms)})", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--database-url", default=None)
    ap.add_argument("--queries", type=int, default=300)
    ap.add_argument("--movable-queries", type=int, default=150)
    ap.add_argument("--seed", type=int, default=2026)
    args = ap.parse_args()
    svc = Service.from_store(store_url(args.database_url))
    svc.plan([[0, 0], [4, 0], [4, 3], [0, 3], [2, 1], [1, 2.5]], {"signs": "+" * 20})  # warm-up
    side_by_side(svc, args.queries, False, args.seed)
    side_by_side(svc, args.queries, True, args.seed + 1)
    movable_subsets(svc, args.movable_queries, args.seed + 2)


if __name__ == "__main__":
    main()
