"""n = 7 against n = 6 over HTTP: the latency a robot sees, the two interleaved request by request.

    python benchmarks/bench_http_n7.py --database-url sqlite:////tmp/n7/store7c/clothstrata.sqlite \
        [--queries 200] [--seed 7]

Starts ``clothstrata serve --workers 1`` on an n <= 7 store (a random loopback port), warms each
route once per n (the per-kind caches), then sends the same kind of request for n = 6 and n = 7
alternately (alternating which goes first), over one keep-alive connection, and prints the mean
ms per request of each and their ratio. ``benchmarks/bench_n7.py --latency-only`` measures the
same queries in process, without the HTTP share that both n pay alike (the stricter ratio).
Rows: classify (random points), neighbours, shortest transition to a random stratum, to a
random state of every kind, and over the ``cyclic`` kind.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_serve_n7 import ROOT, _command, _free_port, _ready, stop  # noqa: E402

sys.path.insert(0, str(ROOT))


def requests_for(svc, rng, n: int, count: int) -> dict[str, list[tuple[str, str, dict | None]]]:
    """(method, path, json body) per row for n points."""
    from service.core.geometry.signs import decode_many, to_string

    a = svc.atlas(n)
    name = lambda code: to_string(decode_many(np.asarray([code]), n)[0])  # noqa: E731
    src = [name(a.codes[i]) for i in rng.integers(0, a.n_strata, size=count)]
    dst = [name(a.codes[i]) for i in rng.integers(0, a.n_strata, size=count)]
    rows: dict[str, list] = {
        "classify": [("POST", "/v1/classify", {"points": rng.uniform(-1, 1, size=(n, 2)).tolist()}) for _ in range(count)],
        "neighbours": [("GET", f"/v1/strata/{s}/neighbors", None) for s in src],
        "shortest, pair": [("POST", "/v1/transitions/shortest", {"source": {"signs": s}, "target": {"signs": d}})
                           for s, d in zip(src, dst)],
    }
    for kind in sorted(svc.atlas(6).strat.states):
        labels = a.state_labels(kind)
        rows[f"to a {kind} state"] = [
            ("POST", "/v1/transitions/shortest", {"source": {"signs": s}, "target": {"state": name(labels[k]), "kind": kind}})
            for s, k in zip(src, rng.integers(0, labels.size, size=count))
        ]
    rows["over cyclic"] = [("POST", "/v1/transitions/shortest",
                            {"source": {"signs": s}, "target": {"signs": d}, "over": "cyclic"}) for s, d in zip(src, dst)]
    return rows


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--database-url", required=True, help="an n <= 7 store")
    p.add_argument("--queries", type=int, default=200)
    p.add_argument("--seed", type=int, default=7)
    a = p.parse_args(argv)
    import httpx

    from service.ops import Service

    svc = Service.from_store(a.database_url)
    if 7 not in svc.atlases or 6 not in svc.atlases:
        raise SystemExit("the store needs n = 6 and n = 7 (clothstrata build --n-max 7)")
    rng = np.random.default_rng(a.seed)
    reqs = {n: requests_for(svc, rng, n, a.queries) for n in (6, 7)}
    del svc
    port = _free_port()
    env = dict(os.environ)
    env.pop("CLOTHSTRATA_DATABASE_URL", None)
    cmd = _command() + ["serve", "--host", "127.0.0.1", "--port", str(port), "--workers", "1", "--database-url", a.database_url]
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        t0 = time.perf_counter()
        while not _ready(port):
            if proc.poll() is not None or time.perf_counter() - t0 > 120:
                raise SystemExit("the server did not become ready")
            time.sleep(0.1)
        with httpx.Client(base_url=f"http://127.0.0.1:{port}", timeout=60) as http:

            def call(req) -> float:
                method, path, body = req
                t = time.perf_counter()
                r = http.request(method, path, json=body)
                dt = time.perf_counter() - t
                if r.status_code != 200:
                    raise SystemExit(f"{method} {path}: {r.status_code} {r.text[:300]}")
                return dt

            for n in (6, 7):  # the first call of each row fills its caches
                for row in reqs[n].values():
                    call(row[0])
            print(f"{'':<22} {'n = 6':>8} {'n = 7':>8} {'n7/n6':>7}   (ms per request over HTTP, interleaved; target <= 2x)")
            for row in reqs[6]:
                t = [0.0, 0.0]
                for q, pair in enumerate(zip(reqs[6][row], reqs[7][row])):
                    for k in ((0, 1) if q % 2 else (1, 0)):
                        t[k] += call(pair[k])
                t6, t7 = (x / a.queries * 1e3 for x in t)
                print(f"{row:<22} {t6:8.3f} {t7:8.3f} {t7 / t6:6.2f}x")
    finally:
        stop(proc)
    return 0


if __name__ == "__main__":
    sys.exit(main())
