"""SIGTERM drains a real server: it stops accepting at once, lets requests in flight finish
(up to their deadline or the drain time), answers those the drain cuts with a 503 problem
naming the request id, and exits promptly, at once when idle."""

from __future__ import annotations

import os
import queue
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import httpx
import pytest

HERE = Path(__file__).resolve().parent
BATCH = {"configurations": [[[0, 0], [4, 0], [4, 3], [0, 3], [2, 1]]] * 2}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Servers:
    """The forking server process of slow_server.py, and what it says."""

    def __init__(self, store):
        self.proc = subprocess.Popen(
            [sys.executable, str(HERE / "slow_server.py"), str(store)], stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
            env={**os.environ, "PYTHONPATH": str(HERE.parents[1])},
        )
        self.lines: queue.Queue = queue.Queue()
        self.log: list[str] = []
        threading.Thread(target=self._read, daemon=True).start()
        self._expect("ready", 120)

    def _read(self):
        for line in self.proc.stdout:
            self.log.append(line)
            if line.startswith(("ready", "pid ", "exit ", "started")):
                self.lines.put(line.split())

    def _expect(self, word: str, timeout: float) -> list[str]:
        got = self.lines.get(timeout=timeout)
        assert got[0] == word, (got, "".join(self.log[-40:]))
        return got

    def serve(self, seconds: float, shutdown: float, deadline: float = 20.0) -> tuple[int, str]:
        port = _free_port()
        self.proc.stdin.write(f"serve {port} {seconds} {shutdown} {deadline}\n")
        self.proc.stdin.flush()
        pid = int(self._expect("pid", 30)[1])
        base = f"http://127.0.0.1:{port}"
        for _ in range(300):
            try:
                if httpx.get(base + "/readyz", timeout=1).status_code == 200:
                    return pid, base
            except httpx.HTTPError:
                pass
            time.sleep(0.05)
        raise AssertionError("the server did not start: " + "".join(self.log[-40:]))

    def started(self, k: int) -> None:
        for _ in range(k):
            self._expect("started", 20)

    def stop(self, pid: int) -> float:
        """SIGTERM; returns how long the server took to exit."""
        t = time.monotonic()
        os.kill(pid, signal.SIGTERM)
        return t

    def exited(self, pid: int, t: float, timeout: float = 20) -> float:
        got = self._expect("exit", timeout)
        assert int(got[1]) == pid
        return time.monotonic() - t

    def close(self):
        self.proc.kill()
        self.proc.wait()


@pytest.fixture(scope="module")
def servers(api_store_n5):
    s = Servers(api_store_n5)
    yield s
    s.close()


def _in_flight(base: str, k: int) -> tuple[list, list[threading.Thread]]:
    answers: list = []

    def one(i):
        try:
            answers.append(httpx.post(base + "/v1/classify", json=BATCH, timeout=30, headers={"x-request-id": f"r{i}"}))
        except httpx.HTTPError as exc:
            answers.append(exc)

    threads = [threading.Thread(target=one, args=(i,)) for i in range(k)]
    for t in threads:
        t.start()
    return answers, threads


def test_an_idle_server_exits_at_once(servers):
    pid, _ = servers.serve(0.1, 10)
    t = servers.stop(pid)
    assert servers.exited(pid, t) < 3.0  # at once; slack for a loaded machine


def test_requests_in_flight_finish_and_new_connections_are_refused(servers):
    pid, base = servers.serve(2.0, 10)
    answers, threads = _in_flight(base, 2)
    servers.started(2)  # both running (the pool's 2 threads)
    t = servers.stop(pid)
    time.sleep(0.5)
    with pytest.raises(httpx.ConnectError):
        httpx.get(base + "/livez", timeout=2)
    assert time.monotonic() - t < 1.5, "a new connection is refused, not left hanging"
    for th in threads:
        th.join(20)
    exited = servers.exited(pid, t)
    assert [getattr(a, "status_code", a) for a in answers] == [200, 200]
    assert exited < 6.0  # the 2 s of work, then out (slack for a loaded machine)


def test_requests_the_drain_cuts_answer_503_problems(servers):
    pid, base = servers.serve(8.0, 1.5)
    answers, threads = _in_flight(base, 2)
    servers.started(2)
    t = servers.stop(pid)
    for th in threads:
        th.join(20)
    exited = servers.exited(pid, t)
    assert len(answers) == 2
    for r in answers:
        assert isinstance(r, httpx.Response), r
        assert r.status_code == 503 and r.headers["content-type"] == "application/problem+json", r.text
        body = r.json()
        assert body["type"] == "/problems/shutting-down" and body["request_id"] == r.headers["x-request-id"]
    assert exited < 6.0, exited  # the 1.5 s drain, not the 8 s of work
    log = "".join(servers.log)
    assert "Traceback" not in log and "Internal Server Error" not in log
