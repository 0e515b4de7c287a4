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

Every plan is re-checked by the exact verifier (``verify_plan``, untimed), and its ``shortest``
against ``Service.shortest`` (or, with fixed points, a breadth-first search over the allowed walls).

Usage: python benchmarks/bench_plans.py [--database-url PATH] [--queries 300] [--movable-queries 150]
       [--n 6|7] [--skip stratum,state,movable]
(without a store at PATH one is built into a temporary directory first; n = 7 needs a store
built with ``clothstrata build --n-max 7``).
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
from service.core.motion.planverify import verify_plan  # noqa: E402
from service.core.geometry.signs import encode, triples  # noqa: E402
from service.ops import Service  # noqa: E402


def _stats(ms: list[float]) -> str:
    a = np.asarray(ms)
    return f"p50 {np.percentile(a, 50):7.2f} ms  p99 {np.percentile(a, 99):7.2f} ms  max {a.max():7.2f} ms"


def _config(rng, n=6) -> list[list[float]]:
    while True:
        X = rng.normal(size=(n, 2))
        if (orientation_signs(X) != 0).all():
            return X.tolist()


def _verify(svc: Service, atlas, q, plan, target, mov) -> None:
    """The exact verifier on every plan (not timed): rational arithmetic only."""
    targets = svc._plan_targets(atlas, target)[0]
    fixed = [] if mov is None else [i for i in range(atlas.n) if i not in mov]
    verify_plan(q, plan.waypoints, [s.triple for s in plan.steps], fixed=fixed, targets=atlas.codes[targets])


def side_by_side(svc: Service, queries: int, state: bool, seed: int, n: int = 6) -> None:
    rng = np.random.default_rng(seed)
    atlas = svc.atlas(n)
    kinds = atlas.kinds()
    plan_ms, short_ms, minimal, lengths = [], [], 0, []
    for _ in range(queries):
        pts = _config(rng, n)
        if state:
            kind = kinds[int(rng.integers(len(kinds)))]
            labels = atlas.state_labels(kind)
            target = {"state": svc._signs(labels[int(rng.integers(labels.size))], n), "kind": kind}
        else:
            target = {"signs": svc._signs(atlas.codes[int(rng.integers(atlas.n_strata))], n)}
        t = time.perf_counter()
        body, q, plan, _ = svc.plan(pts, target, _table=True)
        plan_ms.append((time.perf_counter() - t) * 1e3)
        _verify(svc, atlas, q, plan, target, None)
        t = time.perf_counter()
        short = svc.shortest({"points": pts}, target)
        short_ms.append((time.perf_counter() - t) * 1e3)
        assert body["shortest"] == short["length"], (body["shortest"], short["length"])
        minimal += body["minimal"]
        lengths.append(body["length"])
    what = "state target " if state else "random stratum"
    print(f"n={n} to a {what} ({queries} queries, all points movable; mean length {np.mean(lengths):.1f}):")
    print(f"  Service.plan      {_stats(plan_ms)}")
    print(f"  Service.shortest  {_stats(short_ms)}")
    print(f"  plan / shortest   p50 x{np.percentile(plan_ms, 50) / np.percentile(short_ms, 50):.1f}; "
          f"minimal plans {minimal}/{queries}", flush=True)


def movable_subsets(svc: Service, queries: int, seed: int, n: int = 6) -> None:
    rng = np.random.default_rng(seed)
    atlas = svc.atlas(n)
    print(f"n={n} with k movable points ({queries} queries each; target reachable combinatorially):")
    for k in (1, 2, 4):
        out: Counter = Counter()
        ms = []
        for _ in range(queries):
            pts = _config(rng, n)
            mov = sorted(int(x) for x in rng.choice(n, k, replace=False))
            src = atlas.index_of(encode(orientation_signs(np.asarray(pts))))
            dist = crossing_distances(atlas, [src], mov)
            t_index = int(rng.choice(np.flatnonzero(dist > 0)))
            target = {"signs": svc._signs(atlas.codes[t_index], n)}
            t = time.perf_counter()
            try:
                body, q, plan, _ = svc.plan(pts, target, movable=[m + 1 for m in mov], _table=True)
                out["minimal" if body["minimal"] else "longer"] += 1
                assert body["shortest"] == dist[t_index], (body["shortest"], dist[t_index])
                _verify(svc, atlas, q, plan, target, mov)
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
    ap.add_argument("--n", type=int, default=6, choices=(6, 7), help="n = 7 needs a store built with --n-max 7")
    ap.add_argument("--skip", default="", help="comma-separated parts to skip: stratum,state,movable")
    args = ap.parse_args()
    skip = set(args.skip.split(",")) - {""}
    svc = Service.from_store(store_url(args.database_url))
    n = args.n
    warm = [[0, 0], [4, 0], [4, 3], [0, 3], [2, 1], [1, 2.5], [3, 2.2]][:n]
    svc.plan(warm, {"signs": "+" * len(triples(n))})  # warm-up
    for kind in svc.atlas(n).kinds():  # the state indices the state targets read (built once a process)
        svc.plan(warm, {"state": "+" * len(triples(n)), "kind": kind})
    for kind in ("sn", "cyclic"):  # and the quotient graphs (as the first shortest over them builds)
        svc.atlas(n)._quotient_adjacency(kind, None)
    if "stratum" not in skip:
        side_by_side(svc, args.queries, False, args.seed, n)
    if "state" not in skip:
        side_by_side(svc, args.queries, True, args.seed + 1, n)
    if "movable" not in skip:
        movable_subsets(svc, args.movable_queries, args.seed + 2, n)


if __name__ == "__main__":
    main()
