"""Exact orientation and batch classify, each beside its baseline in the same run (not a test).

  E1  exact orientation of 10^6 near-collinear triples vs plain float numpy (and the
      `shewchuk` package's C predicate, called per triple, when it is installed)
  E2  worst case vs typical exact orientation per determinant: 10 configurations of 64 points:
      random, subnormal (~1e-320), scaled by 1e300, 1e300 and 1e-300 mixed, integer grids (exact
      walls) at mixed extreme scales
  B   batch classify of 1000 six-point configurations: classify_many vs classify_array

Usage: python benchmarks/bench_exact.py [--database-url PATH]
"""

from __future__ import annotations

import argparse
import time
from fractions import Fraction

import numpy as np

from common import store_url, best  # noqa: E402 - first: puts the repository on sys.path

from service.core.geometry.orientation import orientation_signs  # noqa: E402
from service.core.geometry.signs import triples  # noqa: E402
from service.ops import Service  # noqa: E402

def float_signs(P: np.ndarray) -> np.ndarray:
    """The naive baseline: the float determinant's sign, (..., 3, 2) triples."""
    a, b, c = P[..., 0, :], P[..., 1, :], P[..., 2, :]
    return np.sign((a[..., 0] - c[..., 0]) * (b[..., 1] - c[..., 1]) - (a[..., 1] - c[..., 1]) * (b[..., 0] - c[..., 0]))


def near_collinear(n: int, seed: int = 1) -> np.ndarray:
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(n, 2))
    b = a + rng.normal(size=(n, 2))
    c = a + rng.choice([0.5, 0.25, 2.0, -1.0, 3.0, 0.1, 1 / 3], size=(n, 1)) * (b - a)
    c[:, 1] += rng.integers(-2, 3, size=n) * np.spacing(c[:, 1])
    return np.stack([a, b, c], axis=1)


def on_a_line(rng, shape) -> np.ndarray:
    a, b = rng.normal(size=(shape[0], 1, 2)), rng.normal(size=(shape[0], 1, 2))
    p = a + rng.uniform(-2, 3, size=shape[:2] + (1,)) * (b - a)
    return p + rng.integers(-2, 3, size=shape) * np.spacing(p)


def oracle(P: np.ndarray) -> np.ndarray:
    out = []
    for (ax, ay), (bx, by), (cx, cy) in P.tolist():
        ax, ay, bx, by, cx, cy = map(Fraction, (ax, ay, bx, by, cx, cy))
        d = (ax - cx) * (by - cy) - (ay - cy) * (bx - cx)
        out.append((d > 0) - (d < 0))
    return np.asarray(out)


def bench_exact() -> None:
    n = 10**6
    P = near_collinear(n)
    print(f"\nE1. exact orientation of {n:,} near-collinear triples (best of 5, the two interleaved)")
    tf = te = float("inf")
    for _ in range(5):  # interleaved: a burst of load on the shared machine hits both
        tf = min(tf, best(lambda: float_signs(P), 1))
        te = min(te, best(lambda: orientation_signs(P), 1))
    ours = orientation_signs(P)[:, 0]
    wrong_float = int((float_signs(P) != ours).sum())
    sample = np.random.default_rng(0).choice(n, 20_000, replace=False)
    ours_wrong = int((oracle(P[sample]) != ours[sample]).sum())
    print(f"    float numpy            {tf * 1e3:8.1f} ms   ({wrong_float:,} wrong signs)")
    print(f"    exact (ours)           {te * 1e3:8.1f} ms   {te / tf:5.1f}x float (goal <= 10x); "
          f"{ours_wrong} errors against a Fraction oracle on 20,000 of them")
    try:
        from shewchuk import orientation
    except ImportError:
        print("    shewchuk C core        not installed (pip install shewchuk)")
        return
    m = 200_000
    rows = P[:m].reshape(m, 6).tolist()
    t = time.perf_counter()
    sh = [orientation(ax, ay, bx, by, cx, cy) for ax, ay, bx, by, cx, cy in rows]
    ts = (time.perf_counter() - t) * n / m
    agree = int((np.asarray(sh) == ours[:m]).sum())
    print(f"    shewchuk C core        {ts * 1e3:8.1f} ms   {ts / tf:5.1f}x float (one Python call per triple, "
          f"timed on {m:,}, scaled); agrees with ours on {agree:,}/{m:,}")


def bench_worst_case() -> None:
    rng = np.random.default_rng(3)
    shape = (10, 64, 2)
    grid = rng.integers(-3, 4, size=shape).astype(float)
    cases = {
        "random floats in [0,1) (typical)": rng.random(shape),
        "near-collinear (64 points, 2 ulps off one line)": on_a_line(rng, shape),
        "subnormal (~1e-320)": rng.integers(-3000, 3000, size=shape) * 5e-324,
        "scaled by 1e300": rng.random(shape) * 1e300,
        "1e300 and 1e-300 mixed": np.where(rng.random((10, 64, 1)) < 0.5, rng.random(shape) * 1e300, rng.random(shape) * 1e-300),
        "integer grid, points at 2^-1074..2^1000": np.ldexp(grid, rng.choice([-1074, -600, 0, 600, 1000], size=(10, 64, 1))),
    }
    print("\nE2. worst case vs typical, exact orientation per determinant (10 configurations of 64 points; best of 3)")
    typical = None
    for name, C in cases.items():
        dets = C.shape[0] * len(triples(C.shape[1]))
        t = best(lambda: orientation_signs(C)) / dets
        typical = typical or t
        print(f"    {name:<42}{t * 1e9:8.0f} ns/det   {t / typical:5.1f}x typical (goal <= 20x)")
    print("    (before: 10 subnormal configurations took 18 s, one Fraction per triple)")


def bench_batch(svc: Service) -> np.ndarray:
    P = np.random.default_rng(0).random((1000, 6, 2))
    confs = P.tolist()
    tm = best(lambda: svc.classify_many(confs))
    tl = best(lambda: [svc.classify(c) for c in confs], 2)
    ta = best(lambda: svc.classify_array(P))
    print("\nB.  batch classify of 1000 six-point configurations, in process (best of 3)")
    print(f"    classify_array          {ta * 1e3:8.2f} ms")
    print(f"    classify_many           {tm * 1e3:8.2f} ms   {tm / ta:5.1f}x classify_array")
    print(f"    classify one by one     {tl * 1e3:8.2f} ms   {tl / ta:5.1f}x classify_array (what the route did before)")
    return P


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--database-url", default=None, help="an existing store (built here if missing)")
    args = ap.parse_args(argv)
    svc = Service.from_store(store_url(args.database_url))
    bench_exact()
    bench_worst_case()
    bench_batch(svc)


if __name__ == "__main__":
    main()
