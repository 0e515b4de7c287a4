"""Benchmark (not a test) of n = 8 held by its S_8 orbits.

    python benchmarks/bench_n8.py --database-url STORE [--queries 200] [--paths 20] [--bfs 3]

STORE is built with ``clothstrata build --n-max 8``. In one process:

1. opens the store and loads n = 8 (``load_orbits``: every witness, wall and relabelling
   re-checked exactly, and the orbit list re-derived from n = 7) and n = 7, with their times;
2. classify of random 8-point configurations: the orbit search (``sn_canonical``) against the
   strongest plain baseline, the lowest of all 40,320 relabellings (``sn_label_codes``), side
   by side; their labels must agree;
3. neighbours of random strata (each with its relabelled wall witnesses);
4. shortest transitions between random strata by A* with the n = 6 pair bound (``PairBound``,
   what the service uses) and, with ``--restriction``, the n = 7 restriction bound; then, for
   ``--bfs`` pairs a random walk of ``--walk`` crossings apart (random pairs are too far apart
   for it), a bidirectional breadth-first search over the same implicit graph, whose length
   must equal A*'s.
"""

from __future__ import annotations

import argparse
import resource
import statistics
import time

import numpy as np

from service.core.geometry.orientation import integer_signs
from service.core.geometry.signs import encode_many
from service.core.graph.atlas import Atlas
from service.core.graph.bounds import excess_table
from service.core.graph.orbitgraph import OrbitGraph, PairBound, RestrictionBound
from service.core.strata.relabel import sn_canonical
from service.core.strata.symmetry import sn_label_codes
from service.store.read import open_store


def _ms(ts):
    return f"median {1e3 * statistics.median(ts):.2f} ms, p90 {1e3 * sorted(ts)[int(0.9 * len(ts))]:.2f} ms"


def bidirectional(graph: OrbitGraph, a: int, b: int, limit: int = 400_000) -> int:
    """Length of a shortest path, by BFS from both ends (the smaller frontier grows)."""
    if a == b:
        return 0
    seen = [{a: 0}, {b: 0}]
    front = [[a], [b]]
    while front[0] and front[1]:
        side = 0 if len(front[0]) <= len(front[1]) else 1
        nxt = []
        for x in front[side]:
            for y in graph.neighbour_codes(x).tolist():
                y = int(y)
                if y in seen[1 - side]:
                    return seen[side][x] + 1 + seen[1 - side][y]
                if y not in seen[side]:
                    seen[side][y] = seen[side][x] + 1
                    nxt.append(y)
        front[side] = nxt
        if len(seen[0]) + len(seen[1]) > limit:
            raise RuntimeError("bidirectional BFS past its limit")
    raise RuntimeError("no path")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--database-url", required=True)
    ap.add_argument("--queries", type=int, default=200)
    ap.add_argument("--paths", type=int, default=20)
    ap.add_argument("--bfs", type=int, default=5, help="pairs checked against a bidirectional BFS")
    ap.add_argument("--walk", type=int, default=10, help="random-walk length between the checked pairs")
    ap.add_argument("--restriction", action="store_true", help="the n = 7 bound (a BFS of n = 7 per target)")
    args = ap.parse_args()
    rng = np.random.default_rng(8)

    t0 = time.perf_counter()
    with open_store(args.database_url) as store:
        t1 = time.perf_counter()
        o8 = store.load_orbits(8)
        t2 = time.perf_counter()
        s7 = store.load(7)
        s6 = store.load(6)
    t3 = time.perf_counter()
    print(f"open + check {t1 - t0:.1f} s; n = 8 load and exact re-verification {t2 - t1:.1f} s; n = 7 load {t3 - t2:.1f} s")
    print(f"n = 8: {o8.n_orbits} orbits, {o8.n_strata} strata, {o8.n_adjacencies} adjacencies, degrees {o8.degree_set()}")
    graph = OrbitGraph(o8)

    P = rng.integers(-1000, 1000, size=(args.queries, 8, 2))
    P = P[(integer_signs(P) != 0).all(axis=1)]
    ours, base = [], []
    for p in P:
        a = time.perf_counter()
        graph._frames.clear()
        got = graph.classify(p)
        b = time.perf_counter()
        lab = int(sn_label_codes(integer_signs(p[None]), 8)[0])
        c = time.perf_counter()
        assert got["label"] == lab
        ours.append(b - a)
        base.append(c - b)
    print(f"classify (orbit search): {_ms(ours)}; all 40,320 relabellings: {_ms(base)}; "
          f"ratio {statistics.median(base) / statistics.median(ours):.1f}x")

    codes = encode_many(integer_signs(P))
    ts = []
    for c in codes.tolist():
        graph._frames.clear()
        a = time.perf_counter()
        graph.neighbours(int(c))
        ts.append(time.perf_counter() - a)
    print(f"neighbours: {_ms(ts)}")

    t = time.perf_counter()
    bound = PairBound(8, s6.codes, excess_table(Atlas(s6)))
    print(f"pair bound table {time.perf_counter() - t:.1f} s")
    if args.restriction:
        bound = RestrictionBound(8, s7.codes, s7.edge_a, s7.edge_b, cache=16)
    ts, lengths, expanded = [], [], []
    for k in range(args.paths):
        a, b = int(codes[2 * k % len(codes)]), int(codes[(2 * k + 1) % len(codes)])
        t = time.perf_counter()
        path, e = graph.shortest_path(a, b, bound)
        ts.append(time.perf_counter() - t)
        lengths.append(len(path) - 1)
        expanded.append(e)
    print(f"shortest transitions between random strata: {_ms(ts)}; lengths median {statistics.median(lengths)}, "
          f"expanded median {statistics.median(expanded)}")
    # random pairs are ~32 crossings apart: beyond a bidirectional BFS (about 10^8 strata a side);
    # the check runs on pairs a random walk of --walk crossings apart
    for k in range(args.bfs):
        a = int(codes[k % len(codes)])
        b = a
        for _ in range(args.walk):
            nb = graph.neighbour_codes(b)
            b = int(nb[rng.integers(len(nb))])
        t = time.perf_counter()
        path, e = graph.shortest_path(a, b, bound)
        t1 = time.perf_counter()
        d = bidirectional(graph, a, b)
        print(f"  pair {k}: A* {len(path) - 1} crossings ({e} expanded, {t1 - t:.2f} s); "
              f"bidirectional BFS {d} ({time.perf_counter() - t1:.1f} s)")
        assert d == len(path) - 1
    print(f"peak RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB")


if __name__ == "__main__":
    main()
