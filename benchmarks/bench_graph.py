"""Shortest transitions over a state kind and the state graph vs the unrestricted shortest (not a test).

  G   shortest over a state kind and the state graph vs the unrestricted shortest, n = 6

Usage: python benchmarks/bench_graph.py [--database-url PATH]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from common import store_url, best  # noqa: E402 - first: puts the repository on sys.path

from service.core.geometry.signs import decode, to_string  # noqa: E402
from service.ops import Service  # noqa: E402

def bench_graph(svc: Service) -> None:
    from service.api.routers import reply
    from service.api.schemas import StateGraph

    a = svc.atlas(6)
    rng = np.random.default_rng(0)
    pairs = [(to_string(decode(int(a.codes[i]), 6)), to_string(decode(int(a.codes[j]), 6)))
             for i, j in rng.integers(0, a.n_strata, size=(300, 2))]
    kinds = ("sigma", "sn", "cyclic")

    def call(kind):
        if kind is None:
            return lambda s, d: svc.shortest({"signs": s}, {"signs": d})
        return lambda s, d: svc.shortest({"signs": s}, {"signs": d}, over=kind)

    calls = {k: call(k) for k in (None,) + kinds}
    for f in calls.values():  # the first call of a kind builds its quotient graph
        f(*pairs[0])
    t = dict.fromkeys(calls, 0.0)
    for q, (s, d) in enumerate(pairs):  # every variant on the same pair, in rotating order
        order = list(calls)[q % len(calls):] + list(calls)[: q % len(calls)]
        for k in order:
            t0 = time.perf_counter()
            calls[k](s, d)
            t[k] += time.perf_counter() - t0
    base = t[None] / len(pairs)
    print("\nG.  shortest transitions and state graphs, n = 6, per call (300 random pairs, the variants interleaved)")
    print(f"    shortest, unrestricted            {base * 1e3:7.3f} ms")
    for kind in kinds:
        x = t[kind] / len(pairs)
        print(f"    shortest over {kind:<19} {x * 1e3:7.3f} ms   {x / base:5.2f}x unrestricted (goal <= 2x)")
    for kind in ("sigma", "cyclic"):
        svc.state_graph(6, kind)
        x = best(lambda: svc.state_graph(6, kind), 20)
        tr = best(lambda: reply(StateGraph, svc.state_graph(6, kind)), 3)
        print(f"    state_graph {kind:<21} {x * 1e3:7.3f} ms   {x / base:5.2f}x (the route serves its bytes "
              f"from one serialisation; serialising anew would be {tr * 1e3:.1f} ms)")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--database-url", default=None, help="an existing store (built here if missing)")
    args = ap.parse_args(argv)
    bench_graph(Service.from_store(store_url(args.database_url)))


if __name__ == "__main__":
    main()
