"""The HTTP rows, each beside its baseline in the same run (not a test).

A live uvicorn on a random loopback port, wrk when installed (else these rows are skipped); the
wrk rows of H1 and H2 run interleaved in rounds, ratios taken within a round:
  H1  POST /v1/classify (6 points) vs GET /livez, and a bare FastAPI POST with pydantic
  H2  POST /v1/classify, a batch of 1000 configurations (batches/s) vs in-process classify_array
  H3  POST /v1/mesh/distribution, 200k vertices, vs the same floats as a flat list[float]
      through pydantic's own JSON parser and np.asarray

Usage: python benchmarks/bench_http.py [--database-url PATH] [--seconds 2] [--rounds 5]
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

from common import store_url, best, BARE_APP, free_port, Server, wrk, median, spread  # noqa: E402 - first: puts the repository on sys.path

from service.ops import Service  # noqa: E402
from bench_mesh_large import mesh_body  # noqa: E402

def bench_http(db: str, seconds: float, batch: np.ndarray, verts: np.ndarray, corners: list[int], svc: Service,
               rounds: int = 5) -> None:
    """Section H. The wrk rows are interleaved: each round runs every row once for ``seconds``
    (livez, classify, batch, bare livez, bare POST) with both servers up, and each ratio is
    taken inside one round, so machine noise between rounds cancels; the median of the
    per-round ratios is printed with their spread (min-max)."""
    import httpx
    from pydantic import TypeAdapter

    if shutil.which("wrk") is None:
        print("\nH.  HTTP rows skipped: wrk is not installed (apt-get install -y wrk)")
        return
    tmp = Path(tempfile.mkdtemp(prefix="clothstrata-wrk-"))
    six = tmp / "six.json"
    six.write_text(json.dumps({"points": [[0, 0], [4, 0], [4.5, 3], [0.5, 3.2], [2, 1], [1.1, 2.3]]}))
    thousand = tmp / "batch.json"
    thousand.write_text(json.dumps({"configurations": batch.tolist()}))
    port = free_port()
    bare = Server([sys.executable, "-c", BARE_APP, str(port)], port)
    srv = None
    try:
        port = free_port()
        srv = Server([sys.executable, "-m", "service.api.server", "--host", "127.0.0.1", "--port", str(port), "--database-url", db], port)
        rows = {
            "livez": lambda: wrk(srv.base + "/livez", seconds),
            "one": lambda: wrk(srv.base + "/v1/classify", seconds, six),
            "many": lambda: wrk(srv.base + "/v1/classify", seconds, thousand, conns=4),
            "bare_livez": lambda: wrk(bare.base + "/livez", seconds),
            "bare_post": lambda: wrk(bare.base + "/v1/classify", seconds, six),
        }
        for run in rows.values():  # warm-up: caches filled, threads started
            run()
        got: dict[str, list[float]] = {k: [] for k in rows}
        array_rate: list[float] = []
        for _ in range(rounds):
            for key, run in rows.items():
                got[key].append(run())
            array_rate.append(1 / best(lambda: svc.classify_array(batch)))
        body = json.dumps({"vertices": verts.tolist(), "corners": corners, "kind": "sn"}).encode()
        flat_body = json.dumps({"vertices": verts.ravel().tolist(), "dim": 3, "corners": corners, "kind": "sn"}).encode()
        flat = json.dumps(verts.ravel().tolist()).encode()
        adapter = TypeAdapter(list[float])
        with httpx.Client(base_url=srv.base, timeout=60) as c:
            def post(b):
                return c.post("/v1/mesh/distribution", content=b, headers={"content-type": "application/json"})

            assert post(body).status_code == 200 and post(flat_body).json() == post(body).json()
            mesh_rows = {"nested": lambda: post(body), "flat": lambda: post(flat_body),
                         "parse": lambda: np.asarray(adapter.validate_json(flat)).reshape(-1, 3)}
            mesh_t: dict[str, list[float]] = {k: [] for k in mesh_rows}
            for _ in range(rounds):  # interleaved, as the wrk rows
                for key, run in mesh_rows.items():
                    mesh_t[key].append(best(run, 1))
        mesh, mesh_flat, parse = (median(mesh_t[k]) for k in ("nested", "flat", "parse"))
        mesh_ratio = [m / p for m, p in zip(mesh_t["nested"], mesh_t["parse"])]
    finally:
        if srv is not None:
            srv.stop()
        bare.stop()
    one_livez = [o / lz for o, lz in zip(got["one"], got["livez"])]
    one_bare = [o / b for o, b in zip(got["one"], got["bare_post"])]
    many_array = [m / a for m, a in zip(got["many"], array_rate)]
    med = {k: median(v) for k, v in got.items()}
    print(f"\nH.  HTTP on loopback (uvicorn, wrk; {rounds} interleaved rounds of {max(1, round(seconds))} s per row, "
          "8 connections, 4 for batches; median over rounds, spread min-max)")
    print(f"    GET /livez                          {med['livez']:8.0f} req/s   (rounds: {spread(got['livez'], False)})")
    print(f"    POST /v1/classify, 6 points         {med['one']:8.0f} req/s   {median(one_livez):4.0%} of /livez "
          f"in the same round (goal >= 70%; rounds {spread(one_livez)})")
    print(f"    bare FastAPI: GET /livez {med['bare_livez']:.0f} req/s, POST with pydantic {med['bare_post']:.0f} req/s; "
          f"classify is {median(one_bare):.0%} of the bare POST (rounds {spread(one_bare)})")
    print(f"    POST /v1/classify, 1000 configs     {med['many']:8.1f} batches/s (goal >= 100; rounds "
          f"{spread(got['many'], False)}; in-process classify_array: {median(array_rate):.0f}/s, "
          f"HTTP is {median(many_array):.1%} of it)")
    print(f"    POST /v1/mesh/distribution, {len(verts) // 1000}k v  {mesh * 1e3:8.0f} ms   (goal <= 200 ms; rows [[x,y,z],...]; "
          f"a flat list with dim: {mesh_flat * 1e3:.0f} ms; the same floats as a flat list[float] through pydantic + "
          f"np.asarray: {parse * 1e3:.0f} ms, rows are {median(mesh_ratio):.1f}x it, rounds {min(mesh_ratio):.1f}-{max(mesh_ratio):.1f}x)")
    print("    (server start to ready: row H4, `--start-only`)")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--database-url", default=None, help="an existing store (built here if missing)")
    ap.add_argument("--seconds", type=float, default=2.0, help="wrk duration per HTTP row and round")
    ap.add_argument("--rounds", type=int, default=5, help="interleaved rounds of the wrk rows")
    args = ap.parse_args(argv)
    db = store_url(args.database_url)
    svc = Service.from_store(db)
    batch = np.random.default_rng(0).random((1000, 6, 2))
    verts, corners = mesh_body()
    bench_http(db, args.seconds, batch, verts, corners, svc, args.rounds)


if __name__ == "__main__":
    main()
