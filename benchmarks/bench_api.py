"""Side-by-side timings of the query service (not a test; prints ratios measured in one run).

1. HTTP on loopback: POST /v1/classify (6 points) against GET /livez of the same server:
   throughput and p50/p99 latency, both with one keep-alive client, in alternating blocks.
   Target: classify at >= 50% of the trivial endpoint's throughput.
2. In process: exact classification of 10^5 six-point configurations (signs with the exact
   fallback, codes, stratum lookup, every state label) against a plain numpy float determinant
   of the same triples. Target: within 3x.
3. Shortest transition between random n = 6 strata, per query, in process (the A* search alone,
   and the whole ``Service.shortest`` answer with witnesses). Target: < 2 ms.

Usage: python benchmarks/bench_api.py [--database-url PATH] [--requests 3000] [--queries 2000]
(without a store at PATH one is built into a temporary directory first).
"""

from __future__ import annotations

import argparse
import os
import socket
import subprocess
import sys
import time

import numpy as np

from common import ROOT, store_url  # noqa: E402 - first: puts the repository on sys.path

from service.core.geometry.signs import decode, to_string, triples  # noqa: E402
from service.ops import Service  # noqa: E402


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _pct(ms: list[float], q: float) -> float:
    return float(np.percentile(np.asarray(ms), q))


def bench_http(db: str, n_requests: int) -> None:
    import httpx

    port = _free_port()
    env = {k: v for k, v in os.environ.items() if not k.startswith("CLOTHSTRATA_")}
    env["CLOTHSTRATA_LOG_LEVEL"] = "warning"
    proc = subprocess.Popen(
        [sys.executable, "-c", "import sys; from service.api.server import run, settings_for; run(settings_for('127.0.0.1', int(sys.argv[1]), sys.argv[2], workers=1))",
         str(port), db],
        cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 120
        while True:
            try:
                if httpx.get(base + "/readyz", timeout=1).status_code == 200:
                    break
            except httpx.TransportError:
                pass
            if time.monotonic() > deadline or proc.poll() is not None:
                raise SystemExit("the server did not become ready")
            time.sleep(0.2)
        body = {"points": [[0, 0], [4, 0], [4.5, 3], [0.5, 3.2], [2, 1], [1.1, 2.3]]}
        lat = {"livez": [], "classify": []}
        wall = {"livez": 0.0, "classify": 0.0}
        with httpx.Client(base_url=base, timeout=10) as c:
            for _ in range(200):  # warm-up
                c.get("/livez")
                c.post("/v1/classify", json=body)
            block = 100
            for _ in range(max(1, n_requests // block)):
                for name in ("livez", "classify"):
                    t0 = time.perf_counter()
                    for _ in range(block):
                        t = time.perf_counter()
                        r = c.get("/livez") if name == "livez" else c.post("/v1/classify", json=body)
                        lat[name].append((time.perf_counter() - t) * 1e3)
                        assert r.status_code == 200
                    wall[name] += time.perf_counter() - t0
        rps = {k: len(lat[k]) / wall[k] for k in lat}
        print("\n1. HTTP on loopback (one keep-alive client, uvicorn, alternating blocks of 100)")
        print(f"   {'endpoint':<22}{'req/s':>10}{'p50 ms':>10}{'p99 ms':>10}")
        for k, label in (("livez", "GET /livez (trivial)"), ("classify", "POST /v1/classify n=6")):
            print(f"   {label:<22}{rps[k]:>10.0f}{_pct(lat[k], 50):>10.3f}{_pct(lat[k], 99):>10.3f}")
        print(f"   classify / trivial throughput: {rps['classify'] / rps['livez']:.0%} (target >= 50%)")
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()


def _float_signs(p: np.ndarray, i, j, k) -> np.ndarray:
    a, b, c = p[:, i], p[:, j], p[:, k]
    det = (a[..., 0] - c[..., 0]) * (b[..., 1] - c[..., 1]) - (a[..., 1] - c[..., 1]) * (b[..., 0] - c[..., 0])
    return np.sign(det).astype(np.int8)


def bench_classify(svc: Service, size: int = 100_000, reps: int = 5) -> None:
    t = np.asarray(triples(6))
    i, j, k = t[:, 0], t[:, 1], t[:, 2]
    print(f"\n2. In-process classification of {size:,} six-point configurations (best of {reps})")
    print(f"   {'input':<34}{'float det s':>12}{'exact s':>10}{'ratio':>8}")
    rng = np.random.default_rng(0)
    cases = {
        "random normal floats": rng.normal(size=(size, 6, 2)),
        "near-degenerate (1e-12 noise)": _near_degenerate(rng, size),
    }
    for name, pts in cases.items():
        best_f = best_e = float("inf")
        for _ in range(reps):
            t0 = time.perf_counter()
            f = _float_signs(pts, i, j, k)
            t1 = time.perf_counter()
            out = svc.classify_array(pts)
            t2 = time.perf_counter()
            best_f, best_e = min(best_f, t1 - t0), min(best_e, t2 - t1)
        wrong = int((f != out["signs"]).any(axis=1).sum())
        print(f"   {name:<34}{best_f:>12.3f}{best_e:>10.3f}{best_e / best_f:>7.2f}x"
              f"   (float signs wrong for {wrong} configurations)")
    print("   target: exact within 3x of the float determinant")


def _near_degenerate(rng, size: int) -> np.ndarray:
    """Six points of which the last lies 1e-12 off the line through two others."""
    p = rng.normal(size=(size, 6, 2))
    s = rng.uniform(-1, 2, size=size)
    p[:, 5] = p[:, 0] + s[:, None] * (p[:, 1] - p[:, 0]) + rng.normal(scale=1e-12, size=(size, 2))
    return p


def bench_shortest(svc: Service, queries: int) -> None:
    atlas = svc.atlas(6)
    rng = np.random.default_rng(1)
    pairs = rng.integers(0, atlas.n_strata, size=(queries, 2)).tolist()
    t0 = time.perf_counter()
    lengths = [atlas.shortest_path(u, [v]).length for u, v in pairs]
    search = (time.perf_counter() - t0) / queries
    signs = [(to_string(decode(int(atlas.codes[u]), 6)), to_string(decode(int(atlas.codes[v]), 6))) for u, v in pairs]
    t0 = time.perf_counter()
    for a, b in signs:
        svc.shortest({"signs": a}, {"signs": b})
    whole = (time.perf_counter() - t0) / queries
    # the same queries by plain breadth-first search (networkx), for scale
    import networkx as nx

    g = nx.Graph(zip(atlas.strat.edge_a.tolist(), atlas.strat.edge_b.tolist()))
    m = min(queries, 300)
    t0 = time.perf_counter()
    for u, v in pairs[:m]:
        nx.shortest_path(g, u, v)
    bfs = (time.perf_counter() - t0) / m
    print(f"\n3. Shortest transition between random n = 6 strata ({queries} queries, mean length {np.mean(lengths):.1f})")
    print(f"   A* search (Atlas.shortest_path)          {search * 1e3:8.3f} ms/query")
    print(f"   whole answer (Service.shortest, JSON)    {whole * 1e3:8.3f} ms/query")
    print(f"   networkx bidirectional BFS, for scale    {bfs * 1e3:8.3f} ms/query  (A* is {bfs / search:.1f}x faster)")
    print("   target: < 2 ms per query")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--database-url", default=None, help="an existing store (built here if missing)")
    ap.add_argument("--requests", type=int, default=3000, help="HTTP requests per endpoint")
    ap.add_argument("--queries", type=int, default=2000, help="shortest-transition queries")
    ap.add_argument("--skip-http", action="store_true")
    args = ap.parse_args(argv)
    db = store_url(args.database_url)
    t = time.perf_counter()
    svc = Service.from_store(db)
    print(f"store {db}: n = {svc.n_values}, opened, verified and loaded in {time.perf_counter() - t:.2f} s")
    if not args.skip_http:
        bench_http(db, args.requests)
    bench_classify(svc)
    bench_shortest(svc, args.queries)


if __name__ == "__main__":
    main()
