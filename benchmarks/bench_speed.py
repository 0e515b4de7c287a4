"""The speed table, every row beside its baseline measured in the same run (not a test).

Runs the scripts that each measure one thing, in one process, over one store:
  bench_exact.py       E1 exact orientation, E2 worst case, B batch classify
  bench_graph.py       G  shortest over a state kind and the state graph
  bench_mesh_large.py  M  a mesh of 200k vertices
  bench_http.py        H1-H3 over HTTP (wrk)
  bench_start.py       H4 server start to ready and RSS

Usage: python benchmarks/bench_speed.py [--database-url PATH] [--seconds 2] [--rounds 5] [--skip-http | --http-only | --start-only]
Bounded: about 2 minutes (a store is built first when PATH holds none, about 10 s more).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from common import store_url  # noqa: E402 - first: puts the repository on sys.path

from bench_exact import bench_batch, bench_exact, bench_worst_case  # noqa: E402
from bench_graph import bench_graph  # noqa: E402
from bench_http import bench_http  # noqa: E402
from bench_mesh_large import bench_mesh, mesh_body  # noqa: E402
from bench_start import bench_start  # noqa: E402
from service.ops import Service  # noqa: E402


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--database-url", default=None, help="an existing store (built here if missing)")
    ap.add_argument("--seconds", type=float, default=2.0, help="wrk duration per HTTP row and round")
    ap.add_argument("--rounds", type=int, default=5, help="interleaved rounds of the wrk rows")
    ap.add_argument("--skip-http", action="store_true")
    ap.add_argument("--http-only", action="store_true")
    ap.add_argument("--start-only", action="store_true", help="only row H4 (server start to ready)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    db = store_url(args.database_url)
    if args.start_only:
        bench_start(db)
        print(f"\n(whole run {time.perf_counter() - t0:.0f} s)")
        return
    svc = Service.from_store(db)
    if not args.http_only:
        bench_exact()
        bench_worst_case()
    batch = bench_batch(svc) if not args.http_only else np.random.default_rng(0).random((1000, 6, 2))
    verts, corners = mesh_body()
    if not args.http_only:
        bench_graph(svc)
        bench_mesh(svc, verts, corners)
    if not args.skip_http:
        bench_http(db, args.seconds, batch, verts, corners, svc, args.rounds)
        bench_start(db)
    print(f"\n(whole run {time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
