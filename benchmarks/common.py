"""What the benchmark scripts share: the repository on ``sys.path``, a store to measure, the best-of
timer, and a live server on a loopback port driven by wrk.

Imported first by a script run as ``python benchmarks/<name>.py`` (its folder is on the path).
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

__all__ = ["ROOT", "store_url", "best", "BARE_APP", "free_port", "rss_mib", "Server", "wrk", "median", "spread"]


def store_url(url: str | None) -> str:
    """``url`` when it names a database or an existing file; otherwise the n <= 6 store is built
    at that path (or in a new temporary directory) first, and its path is returned."""
    if url and ("://" in url or Path(url).is_file()):
        return url
    from service.store.build import build_store

    path = Path(url) if url else Path(tempfile.mkdtemp(prefix="clothstrata-bench-")) / "clothstrata.sqlite"
    print(f"building the n <= 6 store at {path} ...", flush=True)
    t = time.perf_counter()
    build_store(path, n_max=6, missed_dir=path.parent)
    print(f"  built in {time.perf_counter() - t:.1f} s", flush=True)
    return str(path)


def best(f, reps: int = 3) -> float:
    out = float("inf")
    for _ in range(reps):
        t = time.perf_counter()
        f()
        out = min(out, time.perf_counter() - t)
    return out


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


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def rss_mib(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


class Server:
    """A server subprocess on a random loopback port, timed from start to ready."""

    def __init__(self, args: list[str], port: int, env: dict[str, str] | None = None):
        import httpx

        env = env or {k: v for k, v in os.environ.items() if not k.startswith("CLOTHSTRATA_")}
        env.setdefault("CLOTHSTRATA_LOG_LEVEL", "warning")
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
        self.rss = rss_mib(self.proc.pid)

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


def median(xs: list[float]) -> float:
    return float(np.median(xs))


def spread(xs: list[float], pct: bool = True) -> str:
    lo, hi = min(xs), max(xs)
    return f"{lo:.0%}-{hi:.0%}" if pct else f"{lo:.0f}-{hi:.0f}"
