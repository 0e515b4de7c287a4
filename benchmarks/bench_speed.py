"""Issue 7's speed table, every row beside its baseline measured in the same run (not a test).

In process:
  E1  exact orientation of 10^6 near-collinear triples vs plain float numpy (and the
      `shewchuk` package's C predicate, called per triple, when it is installed)
  E2  worst case vs typical exact orientation per determinant (issue 6 section 1): 10
      configurations of 64 points: random, subnormal (~1e-320), scaled by 1e300, 1e300 and
      1e-300 mixed, integer grids (exact walls) at mixed extreme scales
  B   batch classify of 1000 six-point configurations: classify_many vs classify_array
  G   shortest over a state kind and the state graph vs the unrestricted shortest
  M   mesh of 200k vertices: Service.mesh_distribution vs a naive float numpy version + table
HTTP (a live uvicorn on a random loopback port, wrk when installed; else these rows are skipped;
      the wrk rows of H1 and H2 run interleaved in rounds, ratios taken within a round):
  H1  POST /v1/classify (6 points) vs GET /livez, and a bare FastAPI POST with pydantic
  H2  POST /v1/classify, a batch of 1000 configurations (batches/s) vs in-process classify_array
  H3  POST /v1/mesh/distribution, 200k vertices, vs the same floats as a flat list[float]
      through pydantic's own JSON parser and np.asarray
  H4  server start to ready and RSS, vs a bare FastAPI app, started in alternation; where the
      time goes (imports, store open, check, load, atlases, app build) and the first calls that
      import something lazily (pictures: matplotlib; mesh files: trimesh; state graph: networkx).
      Needs no wrk; `--start-only` runs just this row.

Usage: python benchmarks/bench_speed.py [--database-url PATH] [--seconds 2] [--rounds 5] [--skip-http | --http-only | --start-only]
Bounded: about 2 minutes (a store is built first when PATH holds none, about 10 s more).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import textwrap
import time
from fractions import Fraction
from pathlib import Path

import numpy as np

from common import ROOT, store_url  # noqa: E402 - first: puts the repository on sys.path

from service.core.orientation import orientation_signs  # noqa: E402
from service.core.signs import decode, encode_many, to_string, triples  # noqa: E402
from service.ops import Service  # noqa: E402


def best(f, reps: int = 3) -> float:
    out = float("inf")
    for _ in range(reps):
        t = time.perf_counter()
        f()
        out = min(out, time.perf_counter() - t)
    return out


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


def mesh_body(n: int = 200_000, seed: int = 0) -> tuple[np.ndarray, list[int]]:
    rng = np.random.default_rng(seed)
    side = int(np.sqrt(n))
    u, v = np.meshgrid(np.linspace(0, 0.6, side), np.linspace(0, 0.4, n // side + 1))
    xy = np.stack([u.ravel(), v.ravel()], 1)[:n]
    verts = np.column_stack([xy + rng.normal(scale=0.02, size=xy.shape), rng.normal(scale=0.01, size=n)])
    return verts, [0, side - 1, n - side, n - 1]


def bench_mesh(svc: Service, verts: np.ndarray, corners: list[int]) -> None:
    from service.core.mesh import zone_table

    atlas = svc.atlas(5)
    labels, table = zone_table(atlas.strat, "sn")
    t5 = np.asarray(triples(5))

    def naive():
        pts = verts[:, :2]
        others = np.setdiff1d(np.arange(len(pts)), corners)
        conf = np.concatenate([np.broadcast_to(pts[corners], (others.size, 4, 2)), pts[others, None, :]], axis=1)
        P = conf[:, t5]
        return table[encode_many(float_signs(P))]

    tn = best(naive)
    tm = best(lambda: svc.mesh_distribution(verts, corners, kind="sn"))
    print(f"\nM.  mesh of {len(verts):,} vertices, in process (best of 3)")
    print(f"    naive float numpy + table    {tn * 1e3:8.1f} ms")
    print(f"    Service.mesh_distribution    {tm * 1e3:8.1f} ms   {tm / tn:5.1f}x naive (goal <= 3x)")


# ---- HTTP ---------------------------------------------------------------------------------

BARE_APP = textwrap.dedent(
    """
    import sys, uvicorn
    from fastapi import FastAPI
    from pydantic import BaseModel
    class Body(BaseModel):
        points: list[list[float]]
    app = FastAPI()
    @app.get("/livez")
    def livez():
        return {"status": "alive"}
    @app.get("/readyz")
    def readyz():
        return {"status": "ready"}
    @app.post("/v1/classify")
    def classify(body: Body):
        return {"n": len(body.points)}
    uvicorn.run(app, host="127.0.0.1", port=int(sys.argv[1]), log_level="warning")
    """
)


def _port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _rss_mib(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


class Server:
    """A server subprocess on a random loopback port, timed from start to ready."""

    def __init__(self, args: list[str], port: int, env: dict[str, str] | None = None):
        import httpx

        env = env or {k: v for k, v in os.environ.items() if not k.startswith("CLOTHSTRATA_")}
        env["CLOTHSTRATA_LOG_LEVEL"] = "warning"
        self.base = f"http://127.0.0.1:{port}"
        t = time.perf_counter()
        self.proc = subprocess.Popen(args, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        deadline = time.monotonic() + 60
        while True:
            try:
                if httpx.get(self.base + "/readyz", timeout=1).status_code == 200:
                    break
            except httpx.TransportError:
                pass
            if time.monotonic() > deadline or self.proc.poll() is not None:
                self.stop()
                raise SystemExit(f"{args} did not become ready")
            time.sleep(0.05)
        self.ready_s = time.perf_counter() - t
        self.rss = _rss_mib(self.proc.pid)

    def stop(self) -> None:
        self.proc.terminate()
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()


def wrk(url: str, seconds: float, body: Path | None = None, conns: int = 8) -> float:
    cmd = ["wrk", "-t2", f"-c{conns}", f"-d{max(1, round(seconds))}s", url]
    if body is not None:
        script = body.with_suffix(".lua")
        script.write_text(
            'wrk.method = "POST"\nwrk.headers["Content-Type"] = "application/json"\n'
            f'local f = io.open("{body}", "r")\nwrk.body = f:read("*a")\nf:close()\n'
        )
        cmd[1:1] = ["-s", str(script)]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=seconds + 30).stdout
    line = next((x for x in out.splitlines() if x.startswith("Requests/sec:")), None)
    if line is None or "Non-2xx" in out:
        raise SystemExit(f"wrk failed: {out}")
    return float(line.split()[1])


def _median(xs: list[float]) -> float:
    return float(np.median(xs))


def _spread(xs: list[float], pct: bool = True) -> str:
    lo, hi = min(xs), max(xs)
    return f"{lo:.0%}-{hi:.0%}" if pct else f"{lo:.0f}-{hi:.0f}"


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
    port = _port()
    bare = Server([sys.executable, "-c", BARE_APP, str(port)], port)
    srv = None
    try:
        port = _port()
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
        mesh, mesh_flat, parse = (_median(mesh_t[k]) for k in ("nested", "flat", "parse"))
        mesh_ratio = [m / p for m, p in zip(mesh_t["nested"], mesh_t["parse"])]
    finally:
        if srv is not None:
            srv.stop()
        bare.stop()
    one_livez = [o / lz for o, lz in zip(got["one"], got["livez"])]
    one_bare = [o / b for o, b in zip(got["one"], got["bare_post"])]
    many_array = [m / a for m, a in zip(got["many"], array_rate)]
    med = {k: _median(v) for k, v in got.items()}
    print(f"\nH.  HTTP on loopback (uvicorn, wrk; {rounds} interleaved rounds of {max(1, round(seconds))} s per row, "
          "8 connections, 4 for batches; median over rounds, spread min-max)")
    print(f"    GET /livez                          {med['livez']:8.0f} req/s   (rounds: {_spread(got['livez'], False)})")
    print(f"    POST /v1/classify, 6 points         {med['one']:8.0f} req/s   {_median(one_livez):4.0%} of /livez "
          f"in the same round (goal >= 70%; rounds {_spread(one_livez)})")
    print(f"    bare FastAPI: GET /livez {med['bare_livez']:.0f} req/s, POST with pydantic {med['bare_post']:.0f} req/s; "
          f"classify is {_median(one_bare):.0%} of the bare POST (rounds {_spread(one_bare)})")
    print(f"    POST /v1/classify, 1000 configs     {med['many']:8.1f} batches/s (goal >= 100; rounds "
          f"{_spread(got['many'], False)}; in-process classify_array: {_median(array_rate):.0f}/s, "
          f"HTTP is {_median(many_array):.1%} of it)")
    print(f"    POST /v1/mesh/distribution, {len(verts) // 1000}k v  {mesh * 1e3:8.0f} ms   (goal <= 200 ms; rows [[x,y,z],...]; "
          f"a flat list with dim: {mesh_flat * 1e3:.0f} ms; the same floats as a flat list[float] through pydantic + "
          f"np.asarray: {parse * 1e3:.0f} ms, rows are {_median(mesh_ratio):.1f}x it, rounds {min(mesh_ratio):.1f}-{max(mesh_ratio):.1f}x)")
    print("    (server start to ready: row H4, `--start-only`)")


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
                port = _port()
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
    print(f"    server start to ready, 1 worker     {_median(warm['ours']):8.2f} s, RSS {_median(rss['ours'][1:]):.0f} MiB   "
          f"(bare app in the same run: {_median(warm['bare']):.2f} s, {_median(rss['bare'][1:]):.0f} MiB; "
          f"ours is {_median(ratio):.1f}x it, rounds {min(ratio):.1f}-{max(ratio):.1f}x; "
          f"starts {min(warm['ours']):.2f}-{max(warm['ours']):.2f} s)")
    print(f"    clothstrata serve, {default_workers()} workers           {_median(warm['serve']):8.2f} s, RSS of the "
          f"supervisor {_median(rss['serve'][1:]):.0f} MiB (starts {min(warm['serve']):.2f}-{max(warm['serve']):.2f} s; "
          "ready when the first worker is)")
    print(f"    first start, compiling every .pyc   {ready['ours'][0]:8.2f} s   (bare app: {ready['bare'][0]:.2f} s; "
          f"clothstrata serve: {ready['serve'][0]:.2f} s)")
    ph = {k: _median([p[k] for p in phases]) for k in phases[0] if k != "loaded"}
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
