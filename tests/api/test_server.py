"""The real server: ``service.api.server.run`` under uvicorn on a loopback port, over HTTP."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time

import httpx
import pytest


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def server(api_store_n5):
    port = _free_port()
    env = {k: v for k, v in os.environ.items() if not k.startswith("CLOTHSTRATA_")}
    proc = subprocess.Popen(
        [sys.executable, "-c", "import sys; from service.api.server import run, settings_for; "
         "run(settings_for('127.0.0.1', int(sys.argv[1]), sys.argv[2], workers=1))",
         str(port), str(api_store_n5)],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    base = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 60
        while True:
            assert proc.poll() is None, proc.stdout.read()
            try:
                if httpx.get(f"{base}/readyz", timeout=1).status_code == 200:
                    break
            except httpx.TransportError:
                pass
            assert time.monotonic() < deadline, "the server did not become ready"
            time.sleep(0.2)
        yield base
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def test_over_http(server):
    with httpx.Client(base_url=server, timeout=10) as c:
        assert c.get("/livez").json() == {"status": "ok"}
        assert c.get("/readyz").json() == {"status": "ready", "n_values": [3, 4, 5]}
        r = c.post("/v1/classify", json={"points": [[0, 0], [4, 0], [4, 3], [0, 3], [2, 1]]})
        assert r.status_code == 200 and r.json()["stratum"]["states"]["sn"] == "+++++++++-"
        r = c.get("/v1/strata/+-+-")
        assert r.status_code == 404 and r.headers["content-type"] == "application/problem+json"
        r = c.post("/v1/transitions/shortest", json={"source": {"signs": "++++"}, "target": {"signs": "----"}})
        assert r.json()["length"] == 4
        assert "swagger-ui-bundle.js" in c.get("/docs").text
        assert c.get("/static/docs/swagger-ui-bundle.js").status_code == 200
        r = c.post("/v1/classify", content=b"x" * (17 * 1024 * 1024), headers={"content-type": "application/json"})
        assert r.status_code == 413
        assert "server" not in r.headers
