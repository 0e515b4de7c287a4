"""Issue 6 in process: budgets before the work, deadlines, disconnects, the pending limit,
API keys, CORS, security headers, request ids, body timeouts and what 5xx bodies say."""

from __future__ import annotations

import asyncio
import json
import threading
import time

import httpx
import numpy as np
import pytest
from fastapi.testclient import TestClient

from service.api import Settings, create_app
from service.ops import Service
from service.ops.deadline import checkpoint

SQUARE = [[0, 0], [4, 0], [4, 3], [0, 3], [2, 1]]


class SlowService(Service):
    """classify_keys (the batch op) loops slowly, calling checkpoint() as the ops do; no
    configuration lies in a stored stratum at a glance (stratum_indices), so every batch runs it."""

    def __init__(self, *a, **k):
        super().__init__(*a, **k)
        self.steps = 0
        self.stopped = threading.Event()
        self.finished = threading.Event()

    def classify_keys(self, configurations, *a, **k):
        try:
            for _ in range(400):  # 400 x 10 ms = 4 s unless stopped
                checkpoint()
                self.steps += 1
                time.sleep(0.01)
        except BaseException:
            self.stopped.set()
            raise
        self.finished.set()
        return []

    def stratum_indices(self, configurations, *a, **k):
        return np.full(len(configurations), -1)


@pytest.fixture
def slow(svc):
    return SlowService({n: a.strat for n, a in svc.atlases.items() if n <= 5}, limits=svc.limits)


def _app(service, **settings):
    """An app over ``service``; small classify bodies go to the worker pool too (not inline)."""
    settings.setdefault("inline_body_bytes", 0)
    return create_app(Settings(**settings), service=service)


BATCH = {"configurations": [SQUARE] * 3}


def test_deadline_answers_504_and_stops_the_work(slow):
    with TestClient(_app(slow, request_timeout=0.3)) as c:
        t = time.monotonic()
        r = c.post("/v1/classify", json=BATCH)
        assert time.monotonic() - t < 2
        assert r.status_code == 504 and r.headers["content-type"] == "application/problem+json"
        body = r.json()
        assert body["type"] == "/problems/deadline-exceeded" and body["request_id"] == r.headers["x-request-id"]
        assert slow.stopped.wait(2) and not slow.finished.is_set()
        assert 10 <= slow.steps <= 60


def test_disconnect_stops_the_work(slow):
    """The client leaves after 0.2 s: the work stops at its next checkpoint and nothing is sent."""
    app = _app(slow)
    sent: list[dict] = []

    async def scenario():
        body = json.dumps(BATCH).encode()
        gone = asyncio.Event()
        given = False

        async def receive():
            nonlocal given
            if not given:
                given = True
                return {"type": "http.request", "body": body, "more_body": False}
            await gone.wait()
            return {"type": "http.disconnect"}

        async def send(message):
            sent.append(message)

        scope = {"type": "http", "asgi": {"version": "3.0"}, "http_version": "1.1", "method": "POST",
                 "scheme": "http", "path": "/v1/classify", "raw_path": b"/v1/classify", "query_string": b"",
                 "root_path": "", "headers": [(b"content-type", b"application/json"),
                                              (b"content-length", str(len(body)).encode())],
                 "client": ("127.0.0.1", 5), "server": ("127.0.0.1", 80), "state": {}}
        task = asyncio.create_task(app(scope, receive, send))
        await asyncio.sleep(0.2)
        gone.set()
        await asyncio.wait_for(task, 3)

    asyncio.run(scenario())
    assert slow.stopped.wait(2) and not slow.finished.is_set()
    assert slow.steps < 100
    assert sent == []
    app.state.pool.close()


def test_pending_limit_answers_503_with_retry_after(slow):
    app = _app(slow, cpu_threads=1, max_pending=1, retry_after=3, request_timeout=1.0)

    async def scenario():
        transport = httpx.ASGITransport(app=app)
        async with httpx.AsyncClient(transport=transport, base_url="http://t") as c:
            first = asyncio.create_task(c.post("/v1/classify", json=BATCH))
            await asyncio.sleep(0.2)
            second = await c.post("/v1/classify", json=BATCH)
            return await first, second

    first, second = asyncio.run(scenario())
    assert first.status_code == 504
    assert second.status_code == 503 and second.headers["retry-after"] == "3"
    assert second.json()["type"] == "/problems/overloaded" and "request_id" in second.json()
    app.state.pool.close()


def test_budget_is_checked_before_validation(svc):
    """5000 configurations of 64 points: 208 M signs, refused after the JSON parse, before pydantic."""
    app = _app(svc)
    config = [[i, i * i % 97] for i in range(64)]
    with TestClient(app) as c:
        r = c.post("/v1/classify", json={"configurations": [config] * 100, "tolerance": "not checked yet"})
        assert r.status_code == 413
        assert r.json()["detail"] == (
            "this request needs 4,166,400 orientation signs (C(n,3) per configuration or frame); the limit is "
            "4,000,000 (CLOTHSTRATA_MAX_SIGNS): split it into smaller requests"
        )
        assert (r.json()["cost"], r.json()["limit"], r.json()["budget"]) == (4_166_400, 4_000_000, "signs")
        # within the budget the same body is validated as usual
        r = c.post("/v1/classify", json={"configurations": [config] * 90, "tolerance": "x"})
        assert r.status_code == 422


def test_label_work_budget_for_an_n_beyond_the_store(svc):
    app = _app(svc, max_label_work=10_000_000)
    pts = [[0, 0], [10, 1], [20, 5], [25, 14], [22, 25], [12, 30], [3, 24], [-2, 12]]  # n = 8, not stored
    with TestClient(app) as c:
        r = c.post("/v1/classify", json={"configurations": [pts] * 5})
        assert r.status_code == 413 and r.json()["budget"] == "label_work"
        assert r.json()["cost"] == 5 * 40320 * 56
        assert c.post("/v1/classify", json={"points": pts}).status_code == 200


def test_too_many_arrays_refused_while_streaming(svc):
    """A mesh body with more arrays than vertices allowed is refused before it is parsed."""
    app = _app(svc, max_vertices=1000)
    vertices = ",".join("[1,2]" for _ in range(2000))
    chunks = [b'{"corners":[0,1,2,3],"vertices":[', vertices.encode(), b"]}"]
    with TestClient(app) as c:
        r = c.post("/v1/mesh/distribution", content=iter(chunks), headers={"content-type": "application/json"})
    assert r.status_code == 413 and r.headers["connection"] == "close"
    assert r.json()["detail"] == "the body holds more than 1,064 JSON arrays: at most 1,000 vertices; split it into smaller requests"


def test_declared_body_too_large(svc):
    with TestClient(_app(svc, max_body_bytes=2048)) as c:
        r = c.post("/v1/classify", content=b"[" * 4096, headers={"content-type": "application/json"})
    assert r.status_code == 413 and r.json()["detail"] == "the body has 4096 bytes; the limit is 2048"


def test_slow_body_gets_408(svc):
    app = _app(svc, body_idle_timeout=0.2)

    async def trickle():
        yield b'{"points": '
        await asyncio.sleep(1.0)
        yield b"[[0,0],[1,0],[0,1]]}"

    async def scenario():
        async with httpx.AsyncClient(transport=httpx.ASGITransport(app=app), base_url="http://t") as c:
            return await c.post("/v1/classify", content=trickle(), headers={"content-type": "application/json"})

    t = time.monotonic()
    r = asyncio.run(scenario())
    assert r.status_code == 408 and r.headers["connection"] == "close"
    assert r.json()["type"] == "/problems/request-timeout" and time.monotonic() - t < 1.0


def test_security_headers_everywhere(client):
    for path in ("/livez", "/docs", "/v1/strata/nope", "/openapi.json"):
        r = client.get(path)
        assert r.headers["x-content-type-options"] == "nosniff", path
        assert r.headers["x-frame-options"] == "DENY" and r.headers["referrer-policy"] == "no-referrer"
        assert "frame-ancestors 'none'" in r.headers["content-security-policy"]
    assert client.get("/docs").headers["content-security-policy"].startswith("default-src 'self'")
    assert client.get("/livez").headers["content-security-policy"].startswith("default-src 'none'")


def test_request_ids(client):
    r = client.get("/livez", headers={"x-request-id": "abc-123"})
    assert r.headers["x-request-id"] == "abc-123"
    r = client.get("/livez", headers={"x-request-id": "bad id\twith spaces"})
    assert len(r.headers["x-request-id"]) == 16 and r.headers["x-request-id"] != "bad id\twith spaces"
    assert client.get("/livez").headers["x-request-id"] != client.get("/livez").headers["x-request-id"]


def test_head_livez(client):
    r = client.head("/livez")
    assert r.status_code == 200 and r.content == b""


def test_access_log_is_one_structured_record(client, caplog):
    caplog.set_level("INFO", logger="clothstrata.access")
    client.post("/v1/classify", json={"points": SQUARE}, headers={"x-request-id": "rid-7"})
    [rec] = [r for r in caplog.records if r.name == "clothstrata.access"]
    from service.api.logs import JsonFormatter

    line = JsonFormatter().format(rec)
    out = json.loads(line)
    assert "\n" not in line
    assert (out["rid"], out["method"], out["path"], out["status"], out["msg"]) == ("rid-7", "POST", "/v1/classify", 200, "request")


def test_api_key(svc):
    app = _app(svc, api_keys="k1, k2")
    with TestClient(app) as c:
        assert c.get("/livez").status_code == 200 and c.get("/readyz").status_code == 200
        r = c.post("/v1/classify", json={"points": SQUARE})
        assert r.status_code == 401 and r.headers["www-authenticate"] == 'Bearer realm="clothstrata"'
        assert r.json()["type"] == "/problems/unauthorized" and r.headers["content-type"] == "application/problem+json"
        assert c.post("/v1/classify", json={"points": SQUARE}, headers={"x-api-key": "nope"}).json()["detail"] == (
            "this API key is not accepted"
        )
        assert c.post("/v1/classify", json={"points": SQUARE}, headers={"x-api-key": "k2"}).status_code == 200
        assert c.get("/v1/meta", headers={"authorization": "Bearer k1"}).status_code == 200
        schema = c.get("/openapi.json").json()
        assert schema["security"] == [{"ApiKey": []}, {"Bearer": []}]


def test_cors_allow_list(svc):
    app = _app(svc, cors_origins="https://lab.example", api_keys="k")
    with TestClient(app) as c:
        pre = {"origin": "https://lab.example", "access-control-request-method": "POST",
               "access-control-request-headers": "content-type, x-api-key"}
        r = c.options("/v1/classify", headers=pre)
        assert r.status_code == 200 and r.headers["access-control-allow-origin"] == "https://lab.example"
        assert "POST" in r.headers["access-control-allow-methods"]
        r = c.options("/v1/classify", headers={**pre, "origin": "https://evil.example"})
        assert r.status_code == 400 and "access-control-allow-origin" not in r.headers
        r = c.post("/v1/classify", json={"points": SQUARE}, headers={"origin": "https://lab.example", "x-api-key": "k"})
        assert r.status_code == 200 and r.headers["access-control-allow-origin"] == "https://lab.example"
        assert "x-request-id" in r.headers["access-control-expose-headers"].lower()


def test_without_cors_a_preflight_is_not_answered_with_cors(client):
    r = client.options("/v1/classify", headers={"origin": "https://lab.example", "access-control-request-method": "POST"})
    assert "access-control-allow-origin" not in r.headers


@pytest.mark.parametrize(
    "broken, points",
    [("classify", [*SQUARE[:3], None]), ("stratum_indices", SQUARE)],  # the route; the fast path
)
def test_a_bug_is_a_500_naming_the_request_id(svc, caplog, broken, points):
    def bug(self, *a, **k):
        raise RuntimeError("/secret/path leaked?")

    Broken = type("Broken", (Service,), {broken: bug})
    app = _app(Broken({n: a.strat for n, a in svc.atlases.items() if n <= 5}))
    with TestClient(app, raise_server_exceptions=False) as c:
        r = c.post("/v1/classify", json={"points": points})
    assert r.status_code == 500 and r.json()["detail"] == "RuntimeError: the server logged it"
    assert "/secret" not in r.text and r.json()["request_id"] == r.headers["x-request-id"]
    assert any("/secret/path leaked?" in rec.getMessage() for rec in caplog.records)


def test_rate_limited_log():
    import logging

    from service.api.logs import RateLimit

    f = RateLimit(burst=3, window=60)
    recs = [logging.LogRecord("uvicorn.error", 30, __file__, 1, "Invalid HTTP request received.", (), None) for _ in range(10)]
    assert [f.filter(r) for r in recs] == [True] * 3 + [False] * 7
    access = logging.LogRecord("clothstrata.access", 20, __file__, 1, "request", (), None)
    assert all(f.filter(access) for _ in range(10))


def test_a_worker_survives_a_request_whose_loop_closed():
    """A job finishing after its event loop closed (shutdown, a client's test loop) must not
    kill the worker thread: the pool would shrink for good."""
    from service.api.offload import WorkPool, _Job
    from service.ops.deadline import WorkToken

    async def app(scope, receive, send):
        await send({"type": "http.response.start", "status": 200, "headers": []})
        await send({"type": "http.response.body", "body": b"ok"})

    pool = WorkPool(threads=1, max_pending=4, timeout=5.0)
    pool._start()
    dead = asyncio.new_event_loop()
    dead.close()
    quiet = _Job(lambda s, r, se: asyncio.sleep(0), {"type": "http", "path": "/x"}, b"", None, dead,
                 WorkToken(5.0), None)
    pool._queue.put(quiet)
    sent = []

    async def one():
        async def receive():
            await asyncio.sleep(10)

        async def send(message):
            sent.append(message)

        await pool.run(app, {"type": "http", "path": "/y"}, b"", receive, send)

    asyncio.run(asyncio.wait_for(one(), 5))
    assert [m["type"] for m in sent] == ["http.response.start", "http.response.body"]
    assert all(t.is_alive() for t in pool._workers)
    pool.close()


class WhereService(Service):
    """Records the thread each shortest transition runs in."""

    threads: list[str] = []

    def shortest(self, *a, **k):
        WhereService.threads.append(threading.current_thread().name)
        return super().shortest(*a, **k)


def test_sync_routes_run_inside_their_work_pool_thread(svc):
    """A plain-def route of a pooled request runs in that WorkPool thread (whose loop has nothing
    else to do), not after one more hand-off to anyio's threads; GET routes keep anyio's."""
    service = WhereService({n: a.strat for n, a in svc.atlases.items() if n <= 5}, limits=svc.limits)
    with TestClient(_app(service)) as c:
        body = {"source": {"signs": "+" * 10}, "target": {"signs": "-" + "+" * 9}}
        for _ in range(3):
            r = c.post("/v1/transitions/shortest", json=body)
            assert r.status_code == 200 and r.json()["length"] == 1
        assert WhereService.threads and all(t.startswith("clothstrata-work-") for t in WhereService.threads)
        import fastapi.routing

        wrapped = fastapi.routing.run_in_threadpool
        assert wrapped.clothstrata_inline
        create_app(Settings(), service=service)  # wrapped once, however many apps
        assert fastapi.routing.run_in_threadpool is wrapped
        r = c.get("/v1/strata/" + "+" * 10)
        assert r.status_code == 200


def test_a_pooled_answer_is_one_hand_off_to_the_event_loop():
    """The worker holds the response start and sends it with the first body message."""
    from service.api.offload import _Job
    from service.ops.deadline import WorkToken

    sent = []

    async def send(message):
        sent.append((message["type"], threading.current_thread().name))

    async def main():
        loop = asyncio.get_running_loop()
        job = _Job(None, {}, b"", send, loop, WorkToken(5.0), loop.create_future())
        calls = []
        real = asyncio.run_coroutine_threadsafe

        def counting(coro, lp):
            calls.append(1)
            return real(coro, lp)

        def worker():
            asyncio.run_coroutine_threadsafe = counting
            try:
                asyncio.run(job.forward({"type": "http.response.start", "status": 200, "headers": []}))
                asyncio.run(job.forward({"type": "http.response.body", "body": b"{}", "more_body": False}))
            finally:
                asyncio.run_coroutine_threadsafe = real

        t = threading.Thread(target=worker)
        t.start()
        while t.is_alive():
            await asyncio.sleep(0.01)
        return calls

    calls = asyncio.run(main())
    assert [m for m, _ in sent] == ["http.response.start", "http.response.body"] and len(calls) == 1
