"""Hostile and unlucky requests against a real server on 127.0.0.1: per scenario the answer, its
time, the server's CPU seconds and its peak resident size (the server and its renderer processes,
sampled every 10 ms), then the server's resident size over a soak of ordinary and heavy requests.

    .venv/bin/python benchmarks/hostile.py [--database-url PATH] [--soak SECONDS] [--no-baseline]

Baselines, run side by side in a child process: ``numpy.load`` of each .npz bomb (what the server
did before it read headers first). The soak runs wrk (Debian: apt-get install wrk) on classify and
mesh routes, with a 200,000-vertex mesh request every 20 s, and prints RSS every 10% of it.
Only ever against 127.0.0.1.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import socket
import subprocess
import sys
import tempfile
import threading
import time
import zipfile
from pathlib import Path

import httpx

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from bomb_files import MiB, bzip2_of, deflate_zeros, npy_header, npz  # noqa: E402

PAGE = os.sysconf("SC_PAGE_SIZE")
TICK = os.sysconf("SC_CLK_TCK")


def _tree(pid: int) -> list[int]:
    kids: dict[int, list[int]] = {}
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as f:
                    ppid = int(f.read().rsplit(")", 1)[1].split()[1])
                kids.setdefault(ppid, []).append(int(d))
            except (OSError, ValueError, IndexError):
                pass
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        out.append(p)
        todo += kids.get(p, [])
    return out


def _stat(pids: list[int]) -> tuple[float, int]:
    """(CPU seconds, resident bytes) summed over ``pids``."""
    cpu = rss = 0
    for p in pids:
        try:
            with open(f"/proc/{p}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
            cpu += int(fields[11]) + int(fields[12])
            rss += int(fields[21]) * PAGE
        except (OSError, ValueError, IndexError):
            pass
    return cpu / TICK, rss


class Watch:
    """CPU and peak RSS of the server's process tree while a block runs, and the slowest
    ``/livez`` answer meanwhile (one probe every 50 ms from another connection)."""

    def __init__(self, pid: int, base: str):
        self.pid = pid
        self.base = base
        self.livez = 0.0

    def __enter__(self):
        self.pids = _tree(self.pid)
        self.cpu0, self.rss0 = _stat(self.pids)
        self.peak = self.rss0
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._sample, daemon=True)
        self.thread.start()
        self.prober = threading.Thread(target=self._probe, daemon=True)
        self.prober.start()
        self.t0 = time.monotonic()
        return self

    def _sample(self):
        n = 0
        while not self.stop.wait(0.01):
            n += 1
            if n % 20 == 0:
                self.pids = _tree(self.pid)  # renderers come and go
            self.peak = max(self.peak, _stat(self.pids)[1])

    def _probe(self):
        with httpx.Client(base_url=self.base, timeout=30) as c:
            while not self.stop.wait(0.05):
                t = time.monotonic()
                c.get("/livez")
                self.livez = max(self.livez, time.monotonic() - t)

    def __exit__(self, *exc):
        self.wall = time.monotonic() - self.t0
        self.stop.set()
        self.thread.join()
        self.prober.join()
        pids = _tree(self.pid)
        cpu1, self.rss1 = _stat(sorted(set(pids) | set(self.pids)))
        self.cpu = cpu1 - self.cpu0


def _baseline(data: bytes) -> tuple[float, float, str]:
    """numpy.load of ``data`` in a child process: (CPU s, peak RSS MB, outcome)."""
    code = (
        "import io, sys, resource, time, numpy as np\n"
        "data = sys.stdin.buffer.read()\n"
        "t = time.process_time()\n"
        "try:\n"
        "    z = np.load(io.BytesIO(data)); [z[k] for k in z.files]; out = 'loaded'\n"
        "except Exception as e:\n"
        "    out = type(e).__name__\n"
        "print(time.process_time() - t, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, out)\n"
    )
    p = subprocess.run([sys.executable, "-c", code], input=data, capture_output=True, timeout=600)
    cpu, rss, out = p.stdout.decode().split()
    return float(cpu), float(rss), out


def _grid(n: int, jitter: int = 0) -> dict:
    v = [[i / (n - 1), j / (n - 1), 0.01 * ((i * 7 + j * 3 + jitter) % 5)] for j in range(n) for i in range(n)]
    return {"vertices": v, "corners": [0, n - 1, n * n - 1, n * (n - 1)]}


def scenarios() -> list[tuple[str, dict, bytes | None]]:
    junk = npz([("junk.npy", zipfile.ZIP_DEFLATED, *deflate_zeros(npy_header((134217728, 2)), 2048 * MiB))])
    junk_bz = npz([("junk.npy", zipfile.ZIP_BZIP2, *bzip2_of(npy_header((134217728, 2)), 8 * MiB))])
    zeros = npz([("vertices.npy", zipfile.ZIP_DEFLATED, *deflate_zeros(npy_header((64 * MiB, 2)), 1024 * MiB))])
    ply = (b"ply\nformat ascii 1.0\nelement vertex 1000000000\nproperty float x\nproperty float y\n"
           b"property float z\nend_header\n0 0 0\n1 0 0\n")
    small = [_grid(5, i) for i in range(16)]
    tiny = 5e-324
    collinear = [[[(i + s) * tiny, 2 * (i + s) * tiny] for i in range(64)] for s in range(95)]
    req = lambda url, **kw: {"url": url, **kw}  # noqa: E731
    return [
        ("npz deflate 'junk' 2 GiB (multipart)", req("/v1/mesh/distribution/file", files={"file": ("j.npz", junk)}), junk),
        ("npz bzip2 'junk' 2 GiB declared (multipart)", req("/v1/mesh/distribution/file", files={"file": ("b.npz", junk_bz)}), None),
        ("npz deflate 1 GiB of vertices (raw)", req("/v1/mesh/distribution/file", content=zeros,
                                                   headers={"content-type": "application/x-npz"}), zeros),
        ("PLY declaring 10^9 vertices, 2 rows", req("/v1/mesh/distribution/file", content=ply,
                                                    headers={"content-type": "model/ply"}), None),
        ("distances picture, 64 names x 100k chars", req("/v1/pictures/distances",
                                                         json={"meshes": [_grid(5, i) for i in range(64)], "names": ["x" * 100_000] * 64}), None),
        ("distances picture, 16 meshes, 40-char names, png", req("/v1/pictures/distances?format=png",
                                                                 json={"meshes": small, "names": ["n" * 40] * 16}), None),
        ("zones picture, 10,000 vertices, svg", req("/v1/pictures/zones", json=_grid(100)), None),
        ("classify 95 x 64 collinear subnormal points", req("/v1/classify", json={"configurations": collinear}), None),
        ("mesh distribution, 200,000 vertices", req("/v1/mesh/distribution", json={**_grid(447), "kind": "sn"}), None),
    ]


def _serve(db: str, port: int, log) -> subprocess.Popen:
    env = {**os.environ, "CLOTHSTRATA_ACCESS_LOG": "false"}
    proc = subprocess.Popen([str(ROOT / ".venv/bin/clothstrata"), "serve", "--port", str(port), "--workers", "1",
                             "--database-url", db], stdout=log, stderr=log, env=env)
    for _ in range(600):
        try:
            if httpx.get(f"http://127.0.0.1:{port}/readyz", timeout=1).status_code == 200:
                return proc
        except httpx.HTTPError:
            pass
        time.sleep(0.2)
    raise SystemExit("the server did not start")


def _idle_flood(base: str, pid: int, k: int = 3000) -> str:
    port = int(base.rsplit(":", 1)[1])
    held = []
    for _ in range(k):
        s = socket.socket()
        s.bind(("127.0.0.2", 0))
        try:
            s.connect(("127.0.0.1", port))
        except OSError:
            s.close()
            break
        held.append(s)
    time.sleep(1)
    t = time.monotonic()
    codes = [httpx.get(base + "/livez", timeout=10).status_code for _ in range(20)]
    ms = (time.monotonic() - t) / 20 * 1000
    own = httpx.get(base + "/v1/meta", timeout=10).status_code
    for s in held:
        s.close()
    return f"{len(held)} idle sockets from 127.0.0.2: /livez {codes.count(200)}/20 x 200 ({ms:.1f} ms each), /v1/meta from 127.0.0.1 {own}"


def _soak(base: str, pid: int, seconds: float, work: Path) -> None:
    for name, body in (("classify", {"points": [[0, 0], [4, 0], [4, 3], [0, 3], [2, 1], [1, 2.5]]}), ("mesh", {**_grid(60), "kind": "sn"})):
        (work / f"{name}.json").write_text(json.dumps(body))
        (work / f"{name}.lua").write_text(
            f'wrk.method = "POST"\nwrk.headers["Content-Type"] = "application/json"\n'
            f'local f = io.open("{work}/{name}.json", "rb")\nwrk.body = f:read("*a")\nf:close()\n')
    secs = max(int(seconds), 1)
    runs = [subprocess.Popen(["wrk", "-t1", f"-c{c}", f"-d{secs}s", "--timeout", "10s", "-s", str(work / f"{n}.lua"), base + p],
                             stdout=subprocess.PIPE, text=True)
            for n, p, c in (("classify", "/v1/classify", 8), ("mesh", "/v1/mesh/distribution", 4))]
    big = {**_grid(447), "kind": "sn"}
    t0 = time.monotonic()
    samples, heavy, last_heavy = [], 0, 0.0
    step = max(secs / 10, 1)
    next_print = 0.0
    while time.monotonic() - t0 < secs:
        el = time.monotonic() - t0
        if el - last_heavy >= 20:
            last_heavy = el
            heavy += httpx.post(base + "/v1/mesh/distribution", json=big, timeout=60).status_code == 200
        rss = _stat(_tree(pid))[1] / MiB
        samples.append(rss)
        if el >= next_print:
            print(f"    t = {el:6.0f} s   RSS {rss:7.0f} MB", flush=True)
            next_print += step
        time.sleep(1)
    outs = [r.communicate()[0] for r in runs]
    import re

    for name, out in zip(("classify", "mesh"), outs):
        rps = re.search(r"Requests/sec:\s+([\d.]+)", out)
        total = re.search(r"(\d+) requests in", out)
        errs = sum(int(x) for x in re.findall(r"(?:connect|read|write|timeout) (\d+)", out))
        non2xx = re.search(r"Non-2xx or 3xx responses: (\d+)", out)
        print(f"    wrk {name}: {total.group(1) if total else '?'} requests, {rps.group(1) if rps else '?'} req/s, "
              f"errors {errs + (int(non2xx.group(1)) if non2xx else 0)}")
    print(f"    heavy 200k-vertex requests: {heavy} ok; RSS min {min(samples):.0f} / max {max(samples):.0f} / "
          f"last {samples[-1]:.0f} MB over {secs} s")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--database-url", default=str(ROOT / "data" / "clothstrata.sqlite"))
    ap.add_argument("--soak", type=float, default=60.0, help="soak seconds (0: none)")
    ap.add_argument("--no-baseline", action="store_true")
    args = ap.parse_args()
    work = Path(tempfile.mkdtemp(prefix="clothstrata-hostile."))
    db = args.database_url
    try:
        if not os.path.exists(db) and "://" not in db:
            db = str(work / "s.sqlite")
            print("building an n <= 6 store ...", file=sys.stderr)
            subprocess.run([str(ROOT / ".venv/bin/clothstrata"), "build", "--quiet", "--database-url", db], check=True)
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        base = f"http://127.0.0.1:{port}"
        log = open(work / "server.log", "wb")
        proc = _serve(db, port, log)
        print(f"server pid {proc.pid}, {os.cpu_count()} CPUs, load {os.getloadavg()[0]:.1f} (shared machine)")
        httpx.post(base + "/v1/pictures/zones", json=_grid(5), timeout=120)  # the first renderer starts
        _, rss = _stat(_tree(proc.pid))
        print(f"resting RSS {rss / MiB:.0f} MB\n")
        print(f"  {'scenario':50s} {'status':>6s} {'wall s':>7s} {'CPU s':>6s} {'peak MB':>8s} {'after MB':>8s} {'livez ms':>8s}  answer")
        with httpx.Client(base_url=base, timeout=120) as c:
            for name, req, data in scenarios():
                url = req.pop("url")
                with Watch(proc.pid, base) as w:
                    r = c.post(url, **req)
                body = r.json().get("detail", "")[:60] if r.headers.get("content-type", "").endswith("json") and r.status_code >= 400 else f"{len(r.content) / MiB:.2f} MB"
                print(f"  {name:50s} {r.status_code:6d} {w.wall:7.2f} {w.cpu:6.2f} {w.peak / MiB:8.0f} {w.rss1 / MiB:8.0f} {w.livez * 1000:8.0f}  {body}",
                      flush=True)
                if data is not None and not args.no_baseline:
                    cpu, peak, out = _baseline(data)
                    print(f"  {'  baseline numpy.load in a child (before)':50s} {out:>6s} {'':7s} {cpu:6.2f} {peak:8.0f}"
                          f"  ratio CPU {cpu / max(w.cpu, 0.01):.0f}x, peak {peak / max((w.peak - w.rss0) / MiB, 1):.0f}x growth")
        print("\n  " + _idle_flood(base, proc.pid))
        if args.soak > 0:
            print(f"\nsoak, {args.soak:.0f} s (wrk classify x8 and mesh x4, a 200k-vertex mesh every 20 s):")
            _soak(base, proc.pid, args.soak, work)
        t = time.monotonic()
        proc.terminate()
        proc.wait(60)
        print(f"\nSIGTERM when idle: exited in {time.monotonic() - t:.2f} s")
        log.close()
        err = (work / "server.log").read_text(errors="replace")
        errors = err.count('"level":"error"')
        print(f"server log: {err.count('Traceback')} tracebacks, {errors} error records")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    resource.setrlimit(resource.RLIMIT_NOFILE, (resource.getrlimit(resource.RLIMIT_NOFILE)[1],) * 2)
    main()
