"""`clothstrata label`'s pool workers die with their parent, even on kill -9."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

SCRIPT = """
import os, time
from service.label.run import worker_pool
from service.label.parent import WATCH_SECONDS  # noqa: F401 - importable by the workers

def pid_after(s):
    time.sleep(s)
    return os.getpid()

pool = worker_pool(2)
futures = [pool.submit(pid_after, 0.5) for _ in range(2)]  # both workers busy at once
print(" ".join(str(f.result()) for f in futures), flush=True)
time.sleep(60)
"""


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] != "Z"
    except FileNotFoundError:
        return False


def test_pool_workers_die_when_the_parent_is_killed():
    root = Path(__file__).resolve().parents[2]
    proc = subprocess.Popen([sys.executable, "-c", SCRIPT], stdout=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONPATH": str(root)})
    pids: list[int] = []
    try:
        pids = [int(x) for x in proc.stdout.readline().split()]
        assert len(set(pids)) == 2 and all(_alive(p) for p in pids)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10)
        end = time.monotonic() + 5
        while any(_alive(p) for p in pids) and time.monotonic() < end:
            time.sleep(0.05)
        assert not any(_alive(p) for p in pids), "orphaned pool workers"
    finally:
        proc.kill()
        for p in pids:  # a failing run leaves no orphans behind
            if _alive(p):
                os.kill(p, signal.SIGKILL)
