"""Benchmark (not a test): the real server's start-up on an n <= 7 store beside an n <= 6 one.

    python benchmarks/bench_serve_n7.py --n7 sqlite:////tmp/n7/store7b/clothstrata.sqlite \
        --n6 sqlite:////tmp/speed/store.sqlite [--workers 1 2] [--repeat 2] [--out FILE.json]

For each store and worker count, interleaved (n6, n7, n6, n7, ...), it starts
``clothstrata serve --port P --workers W --database-url URL`` as a child process, and measures

- *first ready*: process start to the first ``GET /readyz`` answering 200 (polled every 50 ms);
- *all ready*: process start to the last worker's ``store loaded`` log line (each worker loads
  the store in its lifespan before it accepts connections, so with W workers W lines are due);
- the CPU seconds (user + system) each worker used until then: on a busy machine the wall
  times above stretch, this does not (with W <= cores idle workers, ready ~ the CPU time);
- the resident memory (VmRSS) and the proportional set size (Pss, shared pages split between
  the processes sharing them) of each worker, idle, 1 s after all are ready.

It then stops the server (SIGINT, then SIGKILL after 15 s) and prints the medians per row with
the n = 7 / n = 6 ratios. Targets of issue 11: ready <= 10 s, RSS <= 1.5 GB per worker.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import socket
import statistics
import subprocess
import sys
import threading
import time
import urllib.request
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _free_port() -> int:
    for _ in range(100):
        port = random.randint(20000, 60000)
        with socket.socket() as s:
            try:
                s.bind(("127.0.0.1", port))
            except OSError:
                continue
            return port
    raise SystemExit("no free port found")


def _command() -> list[str]:
    script = Path(sys.executable).with_name("clothstrata")
    if script.exists():
        return [str(script)]
    return [sys.executable, "-c", "import sys; from service.cli import main; sys.exit(main())"]


def _status(pid: int, key: str) -> float:
    """VmRSS (from /proc/PID/status) or Pss (from smaps_rollup) in MB."""
    path = f"/proc/{pid}/status" if key == "VmRSS" else f"/proc/{pid}/smaps_rollup"
    try:
        with open(path) as f:
            for line in f:
                if line.startswith(key + ":"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    return float("nan")


def _cpu_s(pid: int) -> float:
    """User + system CPU seconds of a process so far (from /proc/PID/stat)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except OSError:
        return float("nan")


def _children(pid: int) -> list[int]:
    try:
        with open(f"/proc/{pid}/task/{pid}/children") as f:
            return [int(x) for x in f.read().split()]
    except OSError:
        return []


def stop(proc: subprocess.Popen) -> None:
    """Stop a server started here: SIGINT (a clean shutdown), then SIGKILL to it and its
    workers after 15 s."""
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(timeout=15)
    except subprocess.TimeoutExpired:
        for c in _children(proc.pid):
            os.kill(c, signal.SIGKILL)
        proc.kill()
        proc.wait()


def _ready(port: int) -> bool:
    try:
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/readyz", timeout=2) as r:
            return r.status == 200
    except Exception:  # noqa: BLE001 - not up yet: refused, 503, reset
        return False


def run_once(url: str, workers: int, timeout: float) -> dict:
    port = _free_port()
    env = dict(os.environ, CLOTHSTRATA_LOG_FORMAT="json", PYTHONUNBUFFERED="1")
    env.pop("CLOTHSTRATA_DATABASE_URL", None)
    cmd = _command() + ["serve", "--host", "127.0.0.1", "--port", str(port), "--workers", str(workers),
                        "--database-url", url]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    loaded: list[float] = []
    lines: list[str] = []

    def read_log():
        for line in proc.stderr:
            lines.append(line)
            if "store loaded" in line:
                loaded.append(time.perf_counter() - t0)

    reader = threading.Thread(target=read_log, daemon=True)
    reader.start()
    first = None
    try:
        while time.perf_counter() - t0 < timeout:
            if proc.poll() is not None:
                raise SystemExit(f"the server exited with {proc.returncode}:\n{''.join(lines[-20:])}")
            if first is None and _ready(port):
                first = time.perf_counter() - t0
            if first is not None and len(loaded) >= workers:
                break
            time.sleep(0.05)
        else:
            raise SystemExit(f"not ready after {timeout} s ({len(loaded)} of {workers} workers loaded)")
        time.sleep(1.0)
        pids = [proc.pid] if workers == 1 else [c for c in _children(proc.pid) if _status(c, "VmRSS") > 100]
        cpu = [_cpu_s(p) for p in pids]
        rss = [_status(p, "VmRSS") for p in pids]
        pss = [_status(p, "Pss") for p in pids]
        supervisor = _status(proc.pid, "VmRSS") if workers > 1 else None
    finally:
        stop(proc)
    return {"first_ready_s": first, "all_ready_s": max(loaded), "worker_cpu_s": cpu, "worker_rss_mb": rss,
            "worker_pss_mb": pss,
            "supervisor_rss_mb": supervisor}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--n7", required=True, help="URL of the n <= 7 store")
    p.add_argument("--n6", required=True, help="URL of the n <= 6 store (the baseline)")
    p.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    p.add_argument("--repeat", type=int, default=2)
    p.add_argument("--timeout", type=float, default=120.0)
    p.add_argument("--out", help="write every run as JSON here")
    args = p.parse_args(argv)
    runs: dict[tuple[str, int], list[dict]] = {}
    for w in args.workers:
        for _ in range(args.repeat):
            for name, url in (("n6", args.n6), ("n7", args.n7)):
                r = run_once(url, w, args.timeout)
                runs.setdefault((name, w), []).append(r)
                print(f"  {name} workers={w}: first ready {r['first_ready_s']:.2f} s, all ready "
                      f"{r['all_ready_s']:.2f} s, CPU {', '.join(f'{x:.2f}' for x in r['worker_cpu_s'])} s, "
                      f"RSS {', '.join(f'{x:.0f}' for x in r['worker_rss_mb'])} MB, "
                      f"PSS {', '.join(f'{x:.0f}' for x in r['worker_pss_mb'])} MB", flush=True)
    med = lambda rs, k: statistics.median(x[k] for x in rs)  # noqa: E731
    medmax = lambda rs, k: statistics.median(max(x[k]) for x in rs)  # noqa: E731
    print(f"\n{'store':<6}{'workers':>8}{'first ready s':>15}{'all ready s':>13}{'CPU/worker s':>14}"
          f"{'RSS/worker MB':>15}{'PSS/worker MB':>15}")
    for w in args.workers:
        for name in ("n6", "n7"):
            rs = runs[(name, w)]
            print(f"{name:<6}{w:>8}{med(rs, 'first_ready_s'):>15.2f}{med(rs, 'all_ready_s'):>13.2f}"
                  f"{medmax(rs, 'worker_cpu_s'):>14.2f}{medmax(rs, 'worker_rss_mb'):>15.0f}{medmax(rs, 'worker_pss_mb'):>15.0f}")
        a, b = runs[("n6", w)], runs[("n7", w)]
        print(f"{'n7/n6':<6}{w:>8}{med(b, 'first_ready_s') / med(a, 'first_ready_s'):>14.2f}x"
              f"{med(b, 'all_ready_s') / med(a, 'all_ready_s'):>12.2f}x"
              f"{medmax(b, 'worker_cpu_s') / medmax(a, 'worker_cpu_s'):>13.2f}x"
              f"{medmax(b, 'worker_rss_mb') / medmax(a, 'worker_rss_mb'):>14.2f}x"
              f"{medmax(b, 'worker_pss_mb') / medmax(a, 'worker_pss_mb'):>14.2f}x")
    print("targets (issue 11, n <= 7): all ready <= 10 s, RSS <= 1500 MB per worker")
    if args.out:
        Path(args.out).write_text(json.dumps({f"{k[0]}-w{k[1]}": v for k, v in runs.items()}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
