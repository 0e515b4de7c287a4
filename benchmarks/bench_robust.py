"""Plans that survive noise, measured in the closed loop (in process; not a test).

1. One plan: ``Planner.plan`` for random n = 6 instances (a target 1..4 crossings away), plain
   against robust (``objective="robust"``) under 1 % actuation noise, and under 1 % actuation plus
   1 % perception noise, alternating query by query: p50 / p99 ms, the ratio, and the mean step
   p_success of each. Target: robust p50 <= 50 ms.
2. The closed loop (``Service.episodes``): for each n, noise level (perception and actuation,
   each a standard deviation of that fraction of the instance's bounding-box diagonal) and
   planner (plain; plain with clearance twice the level; robust), seeded episodes of random
   instances: observe with noise, believe the most likely stratum, plan, execute the first step
   with actuation noise, repeat until the robot believes it is in the target or has made twice
   the first plan's number of steps. Printed: success (the true configuration in the target when
   the robot stops), mean steps of the successful episodes, mean first-plan length, re-plans
   (plans after the first), deviations (executed steps that did not land in their planned
   cell), the mean predicted step p_success, the realised landing rate, the plan p50, and why the
   others failed. Target: robust success >= 99.5 % at 1 %, its mean step p_success clearly above
   plain.

Usage: python benchmarks/bench_robust.py [--database-url PATH] [--n 5,6] [--levels 0.005,0.01,0.02,0.05]
       [--episodes 1000] [--quick] [--plans 100] [--seed 0] [--perception P] [--replan always|deviation] [--planners robust,...]
(--quick: 100 episodes per row; n = 7 needs a store built with `clothstrata build --n-max 7`.)
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from common import store_url  # noqa: E402 - first: puts the repository on sys.path

from service.core.motion.robust import Uncertainty  # noqa: E402
from service.ops import Service  # noqa: E402
from service.ops.episodes import PLANNERS, _diag, random_instance  # noqa: E402


def _ms(a) -> str:
    a = np.asarray(a)
    return f"p50 {np.percentile(a, 50):7.1f} ms  p99 {np.percentile(a, 99):7.1f} ms"


def one_plan(svc: Service, n: int, queries: int, seed: int) -> None:
    atlas = svc.atlas(n)
    planner = svc.planner(n)
    rng = np.random.default_rng(seed)
    for with_noise in (False, True):
        plain_ms, robust_ms, plain_p, robust_p, lengths = [], [], [], [], []
        for _ in range(queries):
            X, t, _ = random_instance(atlas, rng, 4)
            s = 0.01 * _diag(X)
            unc = Uncertainty(actuation=s * s * np.eye(2),
                              factors=np.repeat((s * np.eye(2))[None], n, axis=0) if with_noise else None)
            t0 = time.perf_counter()
            a = planner.plan(X, [t], uncertainty=unc)
            plain_ms.append((time.perf_counter() - t0) * 1e3)
            t0 = time.perf_counter()
            b = planner.plan(X, [t], uncertainty=unc, objective="robust")
            robust_ms.append((time.perf_counter() - t0) * 1e3)
            plain_p += [p for p, _ in a.success]
            robust_p += [p for p, _ in b.success]
            lengths.append(b.length)
        what = "1 % actuation + 1 % perception noise" if with_noise else "1 % actuation noise"
        print(f"one n={n} plan, {what} ({queries} queries, target 1..4 crossings away, mean length "
              f"{np.mean(lengths):.2f}):")
        print(f"  plain   {_ms(plain_ms)}   mean step p_success {np.mean(plain_p):.4f}")
        print(f"  robust  {_ms(robust_ms)}   mean step p_success {np.mean(robust_p):.4f}")
        print(f"  robust / plain p50 x{np.percentile(robust_ms, 50) / np.percentile(plain_ms, 50):.2f}", flush=True)


HEAD = (f"{'n':>2} {'level':>6} {'planner':>9} {'episodes':>8} {'success':>8} {'steps':>6} {'first':>6} "
        f"{'replans':>7} {'deviate':>7} {'p_step':>7} {'landed':>7} {'plan p50':>9}  failures")


def closed_loop(svc: Service, ns, levels, episodes: int, seed: int, perception: float | None = None,
                replan: str = "always", planners=PLANNERS) -> None:
    seen = "perception noise as the level" if perception is None else f"perception noise {perception * 100:g} %"
    print(f"closed loop: success within 2x the first plan's steps, {episodes} episodes per row, seed {seed}, "
          f"actuation noise the level, {seen}, re-plan {replan}")
    print(HEAD)
    print("-" * len(HEAD))
    for n in ns:
        for level in levels:
            for planner in planners:
                t0 = time.perf_counter()
                r = svc.episodes(n, episodes, level, planner, seed=seed, perception=perception, replan=replan)
                dt = time.perf_counter() - t0
                fails = ", ".join(f"{k} {v}" for k, v in sorted(r["failures"].items())) or "-"
                steps = f"{r['mean_steps']:6.2f}" if r["mean_steps"] is not None else f"{'-':>6}"
                print(f"{n:>2} {level * 100:5.1f}% {planner:>9} {r['episodes']:>8} {r['success'] * 100:7.1f}% {steps} "
                      f"{r['mean_first_length']:6.2f} {r['mean_replans']:7.2f} {r['mean_deviations']:7.2f} "
                      f"{r['mean_p_step']:7.4f} {r['landed_rate']:7.4f} {r['plan_ms_p50']:7.1f}ms  {fails}  ({dt:.0f} s)",
                      flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--database-url", default=None)
    ap.add_argument("--n", default="5,6")
    ap.add_argument("--levels", default="0.005,0.01,0.02,0.05")
    ap.add_argument("--episodes", type=int, default=1000)
    ap.add_argument("--quick", action="store_true", help="100 episodes per row")
    ap.add_argument("--plans", type=int, default=100, help="queries of the one-plan timing (0: skip)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--perception", type=float, default=None,
                    help="perception noise relative to the diagonal (default: the level; 0: seen exactly)")
    ap.add_argument("--replan", default="always", choices=("always", "deviation"),
                    help="plan again after every step, or only when the belief leaves the plan")
    ap.add_argument("--planners", default=",".join(PLANNERS), help="which of plain, clearance, robust")
    args = ap.parse_args()
    svc = Service.from_store(store_url(args.database_url))
    ns = [int(v) for v in args.n.split(",")]
    if args.plans:
        one_plan(svc, 6, args.plans, args.seed)
    closed_loop(svc, ns, [float(v) for v in args.levels.split(",")], 100 if args.quick else args.episodes, args.seed,
                args.perception, args.replan, [p for p in args.planners.split(",") if p])


if __name__ == "__main__":
    main()
