"""Two running servers side by side over HTTP: the same requests, interleaved, ms per request.

    python benchmarks/bench_ab_http.py --a http://127.0.0.1:PORT_A --b http://127.0.0.1:PORT_B \
        [--n 6] [--requests 1500]

For comparing two versions of the service (start each from its own checkout on the same store;
``--a`` is the baseline). Rows: a shortest transition between strata, to a sigma state (both
pooled POSTs doing work) and the neighbours of a stratum (a GET). The strata are the ``sn``
state labels the servers list (each is a stratum), the states their ``sigma`` labels; each
request goes to A and B in turn, alternating which goes first. Prints B / A per row.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--a", required=True, help="base URL of the baseline server")
    p.add_argument("--b", required=True, help="base URL of the server compared with it")
    p.add_argument("--n", type=int, default=6)
    p.add_argument("--requests", type=int, default=1500)
    p.add_argument("--seed", type=int, default=2)
    args = p.parse_args(argv)
    import httpx

    with httpx.Client(base_url=args.a, timeout=60) as a, httpx.Client(base_url=args.b, timeout=60) as b:
        def labels(kind: str) -> list[str]:
            r = a.get("/v1/states", params={"n": args.n, "kind": kind})
            r.raise_for_status()
            return [s["label"] for s in r.json()["states"]]

        strata, sigma = labels("sn"), labels("sigma")
        rng = np.random.default_rng(args.seed)
        pick = lambda xs: [xs[i] for i in rng.integers(0, len(xs), args.requests)]  # noqa: E731
        src, dst, states = pick(strata), pick(strata), pick(sigma)
        rows = {
            "POST shortest, stratum": [("POST", "/v1/transitions/shortest", {"source": {"signs": s}, "target": {"signs": d}})
                                       for s, d in zip(src, dst)],
            "POST shortest, sigma state": [("POST", "/v1/transitions/shortest",
                                            {"source": {"signs": s}, "target": {"state": t, "kind": "sigma"}})
                                           for s, t in zip(src, states)],
            "GET neighbours": [("GET", f"/v1/strata/{s}/neighbors", None) for s in src],
        }
        print(f"{'':<28} {'A ms':>7} {'B ms':>7} {'B/A':>6}   ({args.requests} requests each, interleaved)")
        for row, reqs in rows.items():
            t = [0.0, 0.0]
            for k, (method, path, body) in enumerate(reqs):
                for i in ((0, 1) if k % 2 else (1, 0)):
                    t0 = time.perf_counter()
                    r = (a, b)[i].request(method, path, json=body)
                    t[i] += time.perf_counter() - t0
                    if r.status_code != 200:
                        raise SystemExit(f"{'AB'[i]}: {method} {path}: {r.status_code} {r.text[:200]}")
            ta, tb = (x / len(reqs) * 1e3 for x in t)
            print(f"{row:<28} {ta:7.3f} {tb:7.3f} {tb / ta:5.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
