"""Server start to ready and RSS, vs a bare FastAPI app started in alternation (not a test).

  H4  where the time goes (imports, store open, check, load, atlases, app build) and the first
      calls that import something lazily (pictures: matplotlib; mesh files: trimesh; state
      graph: networkx). Needs no wrk.

Usage: python benchmarks/bench_start.py [--database-url PATH] [--rounds 3]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import textwrap
import time

import numpy as np

from common import ROOT, store_url, BARE_APP, free_port, Server, wrk, median, spread  # noqa: E402 - first: puts the repository on sys.path


#: what `Service.from_store` and the lifespan do, one phase at a time, in a fresh process
PHASES = textwrap.dedent(
    """
    import gc, json, sys, time
    t0 = time.perf_counter()
    import fastapi, pydantic, uvicorn  # what the bare app imports too
    tb = time.perf_counter()
    import service.api.server, service.api.app  # what a worker imports before it opens the store
    t1 = time.perf_counter()
    from service.api.app import create_app
    from service.api.settings import Settings
    from service.ops import Service
    from service.store.read import open_store
    db = sys.argv[1]
    reader = open_store(db, verify=False)  # schema version, build_info
    t2 = time.perf_counter()
    reader._quick_check(db)
    t3 = time.perf_counter()
    reader.check()  # quick_check again (the file now cached), row counts, content sha256
    t4 = time.perf_counter()
    strata = {n: reader.load(n) for n in reader.n_values()}
    info = reader.build_info()
    reader.close()
    t5 = time.perf_counter()
    svc = Service(strata, info)
    t6 = time.perf_counter()
    gc.collect()
    gc.freeze()
    t7 = time.perf_counter()
    create_app(Settings(database_url=db), svc)
    t8 = time.perf_counter()
    lazy = ("matplotlib", "trimesh", "networkx", "pandas", "pyarrow", "dask", "scipy", "PIL")
    print(json.dumps({"imports": t1 - t0, "bare_imports": tb - t0, "open": t2 - t1, "quick_check": t3 - t2, "check": t4 - t3, "load": t5 - t4,
                      "atlases": t6 - t5, "gc": t7 - t6, "app": t8 - t7, "loaded": [m for m in lazy if m in sys.modules]}))
    """
)


def _grid_obj(k: int = 12) -> tuple[bytes, list[int]]:
    """A k x k gently curved grid as OBJ text (faces too) and its 4 corner indices."""
    xs = np.linspace(0.0, 1.0, k)
    verts = [(x, y, 0.05 * np.sin(3 * x + 2 * y)) for y in xs for x in xs]
    lines = [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in verts]
    for j in range(k - 1):
        for i in range(k - 1):
            a = j * k + i + 1  # OBJ is 1-based
            lines += [f"f {a} {a + 1} {a + k + 1}", f"f {a} {a + k + 1} {a + k}"]
    return ("\n".join(lines) + "\n").encode(), [0, k - 1, k * k - 1, k * k - k]


def _first_calls(base: str) -> dict[str, tuple[float, float]]:
    """(first, second) latency of requests whose first call imports a library lazily."""
    import httpx

    obj, corners = _grid_obj()
    verts = [[float(t) for t in line.split()[1:]] for line in obj.decode().splitlines() if line.startswith("v ")]
    calls = {
        "POST /v1/pictures/zones?format=png (matplotlib)":
            lambda c: c.post("/v1/pictures/zones?format=png", json={"vertices": verts, "corners": corners}),
        "POST /v1/mesh/distribution/file, OBJ (trimesh)":
            lambda c: c.post("/v1/mesh/distribution/file", files={"file": ("grid.obj", obj)},
                             data={"corners": ",".join(map(str, corners))}),
        "GET /v1/states/graph?n=6&kind=sn (networkx)": lambda c: c.get("/v1/states/graph", params={"n": 6, "kind": "sn"}),
    }
    out = {}
    with httpx.Client(base_url=base, timeout=120) as c:
        for name, call in calls.items():
            times = []
            for _ in range(2):
                t = time.perf_counter()
                r = call(c)
                times.append(time.perf_counter() - t)
                if r.status_code != 200:
                    raise SystemExit(f"{name}: {r.status_code} {r.text[:300]}")
            out[name] = (times[0], times[1])
    return out


def bench_start(db: str, rounds: int = 3) -> None:
    """Row H4. Our server and the bare app are started in alternation, ``rounds`` times each,
    with the .pyc files in a temporary PYTHONPYCACHEPREFIX: the first start of each compiles
    (what a fresh venv installed with --no-compile, or PYTHONDONTWRITEBYTECODE, pays at every
    start), the later ones read the cache (what the Docker image, which compiles at build, pays)."""
    from service.api.settings import default_workers

    cache = tempfile.mkdtemp(prefix="clothstrata-pyc-")
    env = {k: v for k, v in os.environ.items() if not k.startswith("CLOTHSTRATA_") and k != "PYTHONDONTWRITEBYTECODE"}
    env["PYTHONPYCACHEPREFIX"] = cache
    cmds = {
        "ours": lambda port: [sys.executable, "-m", "service.api.server", "--host", "127.0.0.1", "--port", str(port),
                              "--database-url", db, "--workers", "1"],
        "bare": lambda port: [sys.executable, "-c", BARE_APP, str(port)],
        "serve": lambda port: [sys.executable, "-m", "service.cli", "serve", "--host", "127.0.0.1", "--port", str(port),
                               "--database-url", db],  # as the image runs it: one worker per CPU, at most 4
    }
    ready: dict[str, list[float]] = {k: [] for k in cmds}
    rss: dict[str, list[float]] = {k: [] for k in cmds}
    first = None
    phases = []
    try:
        for r in range(rounds + 1):
            for key, cmd in cmds.items():
                port = free_port()
                srv = Server(cmd(port), port, env)
                try:
                    ready[key].append(srv.ready_s)
                    rss[key].append(srv.rss)
                    if key == "ours" and r == rounds:
                        first = _first_calls(srv.base)
                finally:
                    srv.stop()
            if r:  # the phases once per round too, in a fresh process
                out = subprocess.run([sys.executable, "-c", PHASES, db], cwd=ROOT, env=env, capture_output=True,
                                     text=True, timeout=120)
                if out.returncode:
                    raise SystemExit(f"phases failed: {out.stderr[-2000:]}")
                phases.append(json.loads(out.stdout.strip().splitlines()[-1]))
    finally:
        shutil.rmtree(cache, ignore_errors=True)
    warm = {k: v[1:] for k, v in ready.items()}
    ratio = [o / b for o, b in zip(warm["ours"], warm["bare"])]
    print(f"\nH4. server start to ready ({rounds} starts each, alternating with a bare FastAPI app; .pyc cached after "
          "a first cold start, as in the image; median, spread min-max)")
    print(f"    server start to ready, 1 worker     {median(warm['ours']):8.2f} s, RSS {median(rss['ours'][1:]):.0f} MiB   "
          f"(bare app in the same run: {median(warm['bare']):.2f} s, {median(rss['bare'][1:]):.0f} MiB; "
          f"ours is {median(ratio):.1f}x it, rounds {min(ratio):.1f}-{max(ratio):.1f}x; "
          f"starts {min(warm['ours']):.2f}-{max(warm['ours']):.2f} s)")
    print(f"    clothstrata serve, {default_workers()} workers           {median(warm['serve']):8.2f} s, RSS of the "
          f"supervisor {median(rss['serve'][1:]):.0f} MiB (starts {min(warm['serve']):.2f}-{max(warm['serve']):.2f} s; "
          "ready when the first worker is)")
    print(f"    first start, compiling every .pyc   {ready['ours'][0]:8.2f} s   (bare app: {ready['bare'][0]:.2f} s; "
          f"clothstrata serve: {ready['serve'][0]:.2f} s)")
    ph = {k: median([p[k] for p in phases]) for k in phases[0] if k != "loaded"}
    store = ph["open"] + ph["quick_check"] + ph["check"]
    total = sum(v for k, v in ph.items() if k != "bare_imports")
    print(f"    where it goes (in a fresh process, .pyc cached, median of {len(phases)}; sum {total:.2f} s): imports "
          f"{ph['imports']:.2f} s (of which fastapi, uvicorn, pydantic, as the bare app: {ph['bare_imports']:.2f} s); "
          f"store open (and the store's imports) {ph['open']:.2f} s, "
          f"quick_check {ph['quick_check']:.2f} s, counts + sha256 {max(ph['check'] - ph['quick_check'], 0):.2f} s "
          f"(open + verify {store:.2f} s); load {ph['load']:.2f} s; atlases {ph['atlases']:.2f} s; gc freeze {ph['gc']:.2f} s; "
          f"app build {ph['app']:.3f} s; lazily imported libraries loaded at ready: {', '.join(phases[-1]['loaded']) or 'none'}")
    for name, (a, b) in (first or {}).items():
        print(f"    first call {name}: {a * 1e3:.0f} ms (the second: {b * 1e3:.0f} ms)")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--database-url", default=None, help="an existing store (built here if missing)")
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args(argv)
    bench_start(store_url(args.database_url), args.rounds)


if __name__ == "__main__":
    main()
