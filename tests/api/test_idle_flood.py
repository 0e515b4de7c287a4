"""Idle connections do not lock out the probes: /livez and /readyz are answered beyond the
connection limit, and one client address holds at most max_client_connections connections."""

from __future__ import annotations

import socket
import threading
import time

import httpx
import pytest
import uvicorn

from service.api import Settings, create_app
from service.api.protocol import GuardedHttpToolsProtocol


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def serve(svc):
    servers = []

    def start(max_connections: int, per_client: int) -> str:
        port = _free_port()
        app = create_app(Settings(access_log=False), service=svc)
        config = uvicorn.Config(app, host="127.0.0.1", port=port, http=GuardedHttpToolsProtocol, log_level="error",
                                limit_concurrency=max_connections, lifespan="on")
        config.header_timeout = 30.0
        config.max_client_connections = per_client
        server = uvicorn.Server(config)
        threading.Thread(target=server.run, daemon=True).start()
        servers.append(server)
        for _ in range(200):
            if server.started:
                return f"http://127.0.0.1:{port}"
            time.sleep(0.05)
        raise AssertionError("the server did not start")

    yield start
    for s in servers:
        s.should_exit = True


def _idle(base: str, k: int, source: str = "127.0.0.2") -> list[socket.socket]:
    """k connections from ``source`` that send nothing."""
    port = int(base.rsplit(":", 1)[1])
    out = []
    for _ in range(k):
        s = socket.socket()
        s.bind((source, 0))
        s.connect(("127.0.0.1", port))
        out.append(s)
    time.sleep(0.3)  # accepted by the server
    return out


def test_probes_answer_beyond_the_connection_limit(serve):
    base = serve(max_connections=20, per_client=0)
    held = _idle(base, 30)
    try:
        for path in ("/livez", "/readyz"):
            r = httpx.get(base + path, timeout=5)
            assert r.status_code == 200, (path, r.status_code)
        assert httpx.get(base + "/v1/meta", timeout=5).status_code == 503  # the limit still holds for the rest
    finally:
        for s in held:
            s.close()


def _closed(s: socket.socket) -> bool:
    s.settimeout(0.2)
    try:
        return s.recv(1) == b""
    except ConnectionResetError:
        return True
    except socket.timeout:
        return False


def test_one_client_address_holds_at_most_its_share(serve):
    base = serve(max_connections=40, per_client=10)
    held = _idle(base, 25)
    try:
        closed = [_closed(s) for s in held]
        assert closed[:15] == [True] * 15 and closed[15:] == [False] * 10  # the oldest idle ones went
        assert httpx.get(base + "/livez", timeout=5).status_code == 200  # a fresh one from elsewhere
        more = _idle(base, 1)  # and one more from the same address gets in, closing the oldest
        assert not _closed(more[0]) and _closed(held[15])
        more[0].close()
    finally:
        for s in held:
            s.close()
