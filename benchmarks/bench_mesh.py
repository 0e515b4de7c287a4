"""Mesh distributions side by side, in one run (ratios are the figures; the machine is shared).

1. In process, m = 5 on a 200k-vertex mesh: ``Service.mesh_distribution`` (exact signs, the
   tolerance, zones as strings) against a naive float numpy version (gather (N, 10, 2), float
   determinants, table lookup) that gives the same zones on this mesh. Goal <= 3x.
2. Over HTTP (uvicorn on loopback), the same mesh: JSON body, binary ``application/octet-stream``
   body, against the in-process call. Goal <= 200 ms for JSON.
3. The example 629-vertex mesh (examples/meshes): m = 5 (625 vertices) vs m = 6 (195,000 pairs, exact) vs m = 7
   (10^5 sampled triples; cold, then with the S_7 label cache warm). Goals <= 1 s each.
4. ``clothstrata label`` on 629-vertex frames at m = 5: frames per second with 1 and 2 workers
   (process pool), the speed-up (goal >= 1.7x on 2 free cores).

    python benchmarks/bench_mesh.py [--database-url data/clothstrata.sqlite] [--skip-http] [--frames 64]
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
MESHES = ROOT / "examples" / "meshes"
sys.path.insert(0, str(ROOT))

from service.core.geometry.signs import triples  # noqa: E402
from service.ops import Service  # noqa: E402


def best(f, k: int = 3) -> float:
    out = float("inf")
    for _ in range(k):
        t0 = time.perf_counter()
        f()
        out = min(out, time.perf_counter() - t0)
    return out


def big_mesh(n: int = 200_000, seed: int = 0) -> tuple[np.ndarray, list[int]]:
    """A jittered 0.6 m x 0.4 m grid of about n vertices, lifted a little; corners first."""
    rng = np.random.default_rng(seed)
    side = int(np.sqrt(n * 1.5))
    u, v = np.meshgrid(np.linspace(0, 0.6, side), np.linspace(0, 0.4, n // side + 1))
    pts = np.stack([u.ravel(), v.ravel()], axis=1)[:n]
    pts[4:] += rng.normal(scale=1e-4, size=(n - 4, 2))
    pts[:4] = [[0, 0], [0.6, 0], [0.6, 0.4], [0, 0.4]]
    return np.concatenate([pts, rng.uniform(0, 0.01, size=(n, 1))], axis=1), [0, 1, 2, 3]


def naive_zones(strat5, verts: np.ndarray, corners, kind: str = "sn") -> np.ndarray:
    p = verts[:, :2]
    mask = np.ones(len(p), bool)
    mask[corners] = False
    cfg = np.empty((int(mask.sum()), 5, 2))
    cfg[:, :4] = p[corners]
    cfg[:, 4] = p[mask]
    t = np.array(triples(5))
    a, b, c = cfg[:, t[:, 0]], cfg[:, t[:, 1]], cfg[:, t[:, 2]]
    det = (a[..., 0] - c[..., 0]) * (b[..., 1] - c[..., 1]) - (a[..., 1] - c[..., 1]) * (b[..., 0] - c[..., 0])
    codes = ((det < 0).astype(np.int64) << np.arange(9, -1, -1)).sum(1)
    labels = np.unique(strat5.states[kind])
    idx = np.minimum(np.searchsorted(strat5.codes, codes), len(strat5.codes) - 1)
    zones = np.full(len(p), -1)
    zones[mask] = np.searchsorted(labels, np.asarray(strat5.states[kind])[idx])
    return zones


def section_in_process(svc: Service, verts, corners) -> float:
    strat5 = svc.atlas(5).strat
    tn = best(lambda: naive_zones(strat5, verts, corners))
    te = best(lambda: svc.mesh_distribution(verts, corners, tolerance=0))
    tt = best(lambda: svc.mesh_distribution(verts, corners))
    d = svc.mesh_distribution(verts, corners, tolerance=0)
    names = d["labels"]
    want = naive_zones(strat5, verts, corners)
    same = all((z is None and w < 0) or (z is not None and names.index(z) == w) for z, w in zip(d["zones"], want.tolist()))
    print(f"1. m = 5, {len(verts):,} vertices, in process (best of 3)")
    print(f"   naive float numpy + table         {tn * 1e3:8.1f} ms")
    print(f"   Service.mesh_distribution (tol 0) {te * 1e3:8.1f} ms  {te / tn:5.2f}x naive (goal <= 3x); zones identical: {same}")
    print(f"   ... with the default tolerance    {tt * 1e3:8.1f} ms  {tt / tn:5.2f}x naive")
    return te


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def section_http(db: str, verts, corners, t_inproc: float) -> None:
    import httpx

    port = _free_port()
    env = {**os.environ, "CLOTHSTRATA_MAX_BODY_BYTES": str(64 << 20)}
    proc = subprocess.Popen(
        [sys.executable, "-m", "service.cli", "serve", "--host", "127.0.0.1", "--port", str(port), "--database-url", db],
        cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                if httpx.get(base + "/readyz", timeout=1).status_code == 200:
                    break
            except httpx.TransportError:
                pass
            if time.monotonic() > deadline or proc.poll() is not None:
                print("2. HTTP: the server did not become ready; skipped")
                return
            time.sleep(0.2)
        body = json.dumps({"vertices": verts.tolist(), "corners": corners}).encode()
        raw = verts.astype("<f8").tobytes()
        q = ",".join(map(str, corners))
        with httpx.Client(timeout=120) as c:
            def post_json():
                r = c.post(base + "/v1/mesh/distribution", content=body, headers={"content-type": "application/json"})
                assert r.status_code == 200, r.text[:300]

            def post_raw():
                r = c.post(f"{base}/v1/mesh/distribution?corners={q}", content=raw,
                           headers={"content-type": "application/octet-stream", "x-shape": f"{len(verts)},3"})
                assert r.status_code == 200, r.text[:300]

            post_json()
            tj = best(post_json, 5)
            tb = best(post_raw, 5)
        print(f"2. m = 5, {len(verts):,} vertices over HTTP (best of 5; JSON body {len(body) / 1e6:.1f} MB)")
        print(f"   JSON body                         {tj * 1e3:8.1f} ms  (goal <= 200 ms); {tj / t_inproc:5.2f}x in process")
        print(f"   application/octet-stream body     {tb * 1e3:8.1f} ms  {tb / t_inproc:5.2f}x in process")
    finally:
        proc.terminate()
        proc.wait(10)


def section_m(svc: Service) -> None:
    from service.ops import mesh as mesh_ops

    data = np.load(MESHES / "corner_fold_1.npz")
    v, c = data["vertices"], data["corners"].tolist()
    t5 = best(lambda: svc.mesh_distribution(v, c, m=5))
    t6 = best(lambda: svc.mesh_distribution(v, c, m=6))
    d6 = svc.mesh_distribution(v, c, m=6)
    mesh_ops._SN_CACHE.clear()
    t0 = time.perf_counter()
    d7 = svc.mesh_distribution(v, c, m=7, samples=100_000, seed=0)
    t7_cold = time.perf_counter() - t0
    t7 = best(lambda: svc.mesh_distribution(v, c, m=7, samples=100_000, seed=0))
    print(f"3. the example 629-vertex mesh (corner_fold_1), kind sn")
    print(f"   m = 5: {625:>9,} vertices            {t5 * 1e3:8.1f} ms")
    print(f"   m = 6: {d6['subsets']:>9,} pairs, exact       {t6 * 1e3:8.1f} ms  {t6 / t5:6.1f}x m = 5 (goal <= 1 s)")
    print(f"   m = 7: {d7['evaluated']:>9,} triples sampled   {t7_cold * 1e3:8.1f} ms cold ({len(d7['labels'])} S_7 states met), "
          f"{t7 * 1e3:.1f} ms with the label cache warm (goal <= 1 s)")


def section_label(db: str, frames: int) -> None:
    from service.label import label
    from service.label.run import _service

    from service.store.paths import resolve_url

    _service(str(resolve_url(db)))  # the store loaded before timing (the pool's workers fork it)
    data = np.load(MESHES / "corner_fold_1.npz")
    rng = np.random.default_rng(0)
    with tempfile.TemporaryDirectory() as tmp:
        traj = np.repeat(data["vertices"][None], frames, axis=0) + rng.normal(scale=1e-3, size=(frames, 629, 3))
        path = Path(tmp) / "traj.npz"
        np.savez(path, vertices=traj, corners=data["corners"])
        times = {}
        for workers in (1, 2):
            out = Path(tmp) / f"out{workers}.parquet"
            t0 = time.perf_counter()
            label([str(path)], str(out), workers=workers, database_url=db, progress=False, frames_per_unit=4)
            times[workers] = time.perf_counter() - t0
    print(f"4. clothstrata label, {frames} frames of 629 vertices, m = 5, sn (store loaded beforehand)")
    print(f"   1 worker : {frames / times[1]:7.1f} frames/s per core")
    print(f"   2 workers: {frames / times[2]:7.1f} frames/s ({frames / times[2] / 2:.1f} per core); "
          f"speed-up {times[1] / times[2]:.2f}x (goal >= 1.7x with 2 free cores)")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--database-url", default=str(ROOT / "data" / "clothstrata.sqlite"))
    ap.add_argument("--skip-http", action="store_true")
    ap.add_argument("--frames", type=int, default=64)
    args = ap.parse_args()
    svc = Service.from_store(args.database_url)
    verts, corners = big_mesh()
    t = section_in_process(svc, verts, corners)
    if not args.skip_http:
        section_http(args.database_url, verts, corners, t)
    section_m(svc)
    section_label(args.database_url, args.frames)


if __name__ == "__main__":
    main()
