"""`clothstrata serve` as a user runs it: a real process on a loopback port.

Port in use (one line, status 2), a corrupt store served as 503 and picked up once repaired,
idle and slow connections that do not stop new clients, 408 for a body that never completes,
two worker processes, and a log that stays one JSON line per event.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
import time

import httpx
import pytest

CLI = [sys.executable, "-m", "service.cli"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _env(**extra) -> dict:
    env = {k: v for k, v in os.environ.items() if not k.startswith("CLOTHSTRATA_")}
    env.update({f"CLOTHSTRATA_{k.upper()}": str(v) for k, v in extra.items()})
    return env


class Server:
    def __init__(self, store, workers: int = 1, **settings):
        self.port = _free_port()
        self.base = f"http://127.0.0.1:{self.port}"
        self.proc = subprocess.Popen(
            [*CLI, "serve", "--port", str(self.port), "--workers", str(workers), "--database-url", str(store)],
            env=_env(**settings), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        )
        self.err = ""

    def wait(self, status: int = 200, seconds: float = 120) -> httpx.Response:
        deadline = time.monotonic() + seconds
        while True:
            assert self.proc.poll() is None, self.stop()
            if time.monotonic() > deadline:
                raise AssertionError(f"no {status} from /readyz; the server said: {self.stop()[-2000:]}")
            try:
                r = httpx.get(f"{self.base}/readyz", timeout=2)
                if r.status_code == status:
                    return r
            except httpx.TransportError:
                pass
            time.sleep(0.1)

    def stop(self) -> str:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=15)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.err = self.proc.stderr.read()
        return self.err


@pytest.fixture
def serve():
    started: list[Server] = []

    def start(store, **kw) -> Server:
        s = Server(store, **kw)
        started.append(s)
        return s

    yield start
    for s in started:
        s.stop()


def test_port_in_use_is_one_line_and_status_2(api_store_n5):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        r = subprocess.run([*CLI, "serve", "--port", str(port), "--database-url", str(api_store_n5)],
                           env=_env(), capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert r.stderr == (
        f"clothstrata: error: port {port} on 127.0.0.1 is already in use (stop the other server or choose --port)\n"
    )


def test_corrupt_store_is_served_as_503_then_picked_up(serve, tmp_path, api_store_n5):
    store = tmp_path / "clothstrata.sqlite"
    store.write_bytes(b"this is not a database " * 200)
    s = serve(store, store_retry_seconds=0.2)
    r = s.wait(503)
    body = r.json()
    assert (body["type"], body["kind"], body["reason"]) == (
        "/problems/store-unavailable", "unreachable", "the store's database cannot be reached or read")
    assert str(tmp_path) not in r.text and "sqlite" not in r.text.lower()
    assert httpx.post(f"{s.base}/v1/classify", json={"points": [[0, 0], [1, 0], [0, 1]]}).status_code == 503
    tmp = tmp_path / "fixed.sqlite"
    shutil.copyfile(api_store_n5, tmp)
    os.replace(tmp, store)  # repaired: the background retry picks it up without a restart
    assert s.wait(200, seconds=20).json() == {"status": "ready", "n_values": [3, 4, 5]}
    err = s.stop()
    assert "clothstrata: warning: the store is unavailable (unreachable); serving 503 and retrying" in err
    logged = [json.loads(line) for line in err.splitlines() if line.startswith("{")]
    rid = body["request_id"]
    # the details are in the log, under the request id of the 503
    assert any(e.get("rid") == rid and "file is not a database" in e["msg"] for e in logged)


def test_idle_and_slow_connections_do_not_stop_new_clients(serve, api_store_n5):
    s = serve(api_store_n5, header_timeout=2, body_idle_timeout=1, keep_alive_timeout=1)
    s.wait()
    idle = []
    slow = []
    try:
        for _ in range(2000):
            c = socket.create_connection(("127.0.0.1", s.port))
            idle.append(c)
        for i in range(50):
            c = socket.create_connection(("127.0.0.1", s.port))
            if i % 2:  # headers that never end
                c.sendall(b"GET /livez HTTP/1.1\r\nHost: x\r\n")
            else:  # a body that announces 1000 bytes and sends 13
                c.sendall(b"POST /v1/classify HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
                          b"Content-Length: 1000\r\n\r\n{\"points\": [[")
            slow.append(c)
        t = time.monotonic()
        r = httpx.get(f"{s.base}/livez", timeout=5)
        assert r.status_code == 200 and time.monotonic() - t < 1.0
        r = httpx.post(f"{s.base}/v1/classify", json={"points": [[0, 0], [4, 0], [4, 3], [0, 3], [2, 1]]}, timeout=5)
        assert r.status_code == 200 and time.monotonic() - t < 2.0
        # the slow body gets a 408 after its pause; the idle ones and the endless headers are closed
        slow[0].settimeout(5)
        answer = slow[0].recv(4096)
        assert answer.startswith(b"HTTP/1.1 408 ") and b"connection: close" in answer
        for c in (idle[0], idle[-1], slow[1]):
            c.settimeout(5)
            assert c.recv(100) == b""  # closed by the server
    finally:
        for c in idle + slow:
            c.close()
    err = s.stop()
    lines = err.splitlines()
    assert "Traceback" not in err and len(lines) < 60, lines[-5:]
    assert all(line.startswith("{") for line in lines)


def test_two_workers(serve, api_store_n5):
    s = serve(api_store_n5, workers=2)
    assert s.wait().json() == {"status": "ready", "n_values": [3, 4, 5]}
    with httpx.Client(base_url=s.base, timeout=10) as c:
        for _ in range(20):
            r = c.post("/v1/classify", json={"points": [[0, 0], [4, 0], [4, 3], [0, 3], [2, 1]]})
            assert r.status_code == 200 and r.json()["stratum"]["states"]["sn"] == "+++++++++-"
    err = s.stop()
    assert "serving with 2 worker processes" in err
