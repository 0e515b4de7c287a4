"""ASGI middleware of the app: request context, the optional API key, and the fast path.

- :class:`RequestContext`: a request id (the client's ``X-Request-ID`` when it is a sane token,
  else a new one) in the scope, in :data:`~service.api.logs.REQUEST_ID` for every log record, and
  in the ``X-Request-ID`` answer header; security headers on every answer (also /docs); one
  structured access-log record per request; and an unhandled error becomes one log record and a
  500 problem naming the request id (no traceback on the wire, none per request in uvicorn's log).
- :class:`ApiKeyGate`: with ``CLOTHSTRATA_API_KEYS`` set, every route but the probes and the
  documentation needs ``X-API-Key: <key>`` or ``Authorization: Bearer <key>`` (else 401).

- :class:`FastPath`: innermost (inside the body limits, so also inside the work pool for heavy
  bodies): the common case of a route is answered from the raw body before FastAPI's routing,
  dependencies, body parsing and thread-pool hop; whatever the fast answer declines (errors
  included) goes on to the route with the same body.

CORS (``CLOTHSTRATA_CORS_ORIGINS``) is Starlette's ``CORSMiddleware``, placed between the first two
so that a preflight never needs the key and every answer to an allowed origin carries CORS headers.
"""

from __future__ import annotations

import asyncio
import hmac
import logging
import os
import re
import time
from typing import Callable

from .logs import ACCESS, REQUEST_ID
from .offload import SHUTDOWN_DETAIL, replay, send_problem
from .problems import OUT_OF_SPACE, out_of_space

__all__ = ["RequestContext", "ApiKeyGate", "FastPath", "SECURITY_HEADERS", "OPEN_PATHS"]

log = logging.getLogger("clothstrata.api")
access = logging.getLogger(ACCESS)

_RID = re.compile(rb"^[A-Za-z0-9._:-]{1,128}$")

#: on every answer
SECURITY_HEADERS = [
    (b"x-content-type-options", b"nosniff"),
    (b"x-frame-options", b"DENY"),
    (b"referrer-policy", b"no-referrer"),
    (b"cross-origin-opener-policy", b"same-origin"),
    (b"permissions-policy", b"camera=(), microphone=(), geolocation=()"),
]
#: data answers (JSON, SVG, PNG) run nothing; the HTML docs load their own local scripts only
_CSP_DATA = b"default-src 'none'; style-src 'unsafe-inline'; img-src data:; frame-ancestors 'none'; base-uri 'none'"
_CSP_HTML = (
    b"default-src 'self'; script-src 'self' 'unsafe-inline'; style-src 'self' 'unsafe-inline'; "
    b"img-src 'self' data:; worker-src 'self' blob:; frame-ancestors 'none'; base-uri 'none'; form-action 'self'"
)

#: paths that never need an API key: the probes and the documentation
OPEN_PATHS = ("/livez", "/readyz", "/docs", "/redoc", "/openapi.json", "/problems", "/guide")
_OPEN_PREFIXES = ("/static/", "/docs/", "/problems/", "/guide/")


class RequestContext:
    def __init__(self, app, access_log: bool = True):
        self.app = app
        self.access_log = access_log

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        rid = None
        for name, value in scope["headers"]:
            if name == b"x-request-id":
                if _RID.match(value):
                    rid = value.decode()
                break
        if rid is None:
            rid = os.urandom(8).hex()
        scope.setdefault("state", {})["request_id"] = rid
        REQUEST_ID.set(rid)  # each request is its own task: nothing leaks to the next
        rid_header = (b"x-request-id", rid.encode())
        started = time.perf_counter()
        status = 0
        size = 0

        async def send_with_headers(message):
            nonlocal status, size
            if message["type"] == "http.response.start":
                status = message["status"]
                headers = list(message.get("headers", ()))
                html = any(n == b"content-type" and v.startswith(b"text/html") for n, v in headers)
                headers += SECURITY_HEADERS
                headers.append((b"content-security-policy", _CSP_HTML if html else _CSP_DATA))
                headers.append(rid_header)
                message = {**message, "headers": headers}
            elif message["type"] == "http.response.body":
                size += len(message.get("body", b""))
            await send(message)

        try:
            await self.app(scope, receive, send_with_headers)
        except asyncio.CancelledError:
            # uvicorn cancels what is left when its graceful shutdown runs out (a second SIGINT,
            # or work past the drain): a 503 problem rather than its plain-text 500
            if status != 0:
                raise
            log.warning("request cut by the shutdown", extra={"path": scope["path"]})
            await send_problem(scope, send_with_headers, "shutting-down", SHUTDOWN_DETAIL, close=True)
        except Exception as exc:
            if out_of_space(exc):  # not a bug: one line, no traceback, and a 507
                log.warning("out of space on %s %s: %s", scope["method"], scope["path"], exc)
                if status == 0:
                    await send_problem(scope, send_with_headers, "insufficient-storage", OUT_OF_SPACE)
                return
            log.error("unhandled error on %s %s: %s: %s", scope["method"], scope["path"], type(exc).__name__, exc,
                      exc_info=exc)
            if status == 0:
                await send_problem(scope, send_with_headers, "internal-error", f"{type(exc).__name__}: the server logged it")
        finally:
            if self.access_log:
                client = scope.get("client")
                access.info(
                    "request",
                    extra={
                        "rid": rid,
                        "method": scope["method"],
                        "path": scope["path"],
                        "status": status,
                        "ms": round((time.perf_counter() - started) * 1000, 2),
                        "bytes": size,
                        "client": client[0] if client else None,
                    },
                )


class ApiKeyGate:
    def __init__(self, app, keys: list[str]):
        self.app = app
        self.keys = [k.encode() for k in keys]

    def _open(self, path: str) -> bool:
        return path in OPEN_PATHS or path.startswith(_OPEN_PREFIXES)

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http" or not self.keys or self._open(scope["path"]):
            return await self.app(scope, receive, send)
        given = None
        for name, value in scope["headers"]:
            if name == b"x-api-key":
                given = value.strip()
                break
            if name == b"authorization" and value[:7].lower() == b"bearer ":
                given = value[7:].strip()
                break
        # compare against every key, so the time taken does not say which one nearly matched
        ok = False
        if given:
            for key in self.keys:
                ok |= hmac.compare_digest(given, key)
        if not ok:
            return await send_problem(
                scope, send, "unauthorized",
                "a valid API key is required: send `X-API-Key: <key>` or `Authorization: Bearer <key>`"
                if given is None else "this API key is not accepted",
                headers=[(b"www-authenticate", b'Bearer realm="clothstrata"')],
            )
        await self.app(scope, receive, send)


class FastPath:
    """``routes``: path -> a function of the raw JSON body of a POST giving the JSON answer
    (200) or None. None, another method or a body not sent as ``application/json`` go on to the
    app, which then sees the same body. The function runs where the request runs: on the event
    loop for small bodies, in a worker of the work pool for the others (see :class:`BodyGate
    <service.api.offload.BodyGate>`), so it must decline, not do, heavy work on small bodies."""

    def __init__(self, app, routes: dict[str, Callable[[bytes], bytes | None]]):
        self.app = app
        self.routes = routes

    async def __call__(self, scope, receive, send):
        answer = self.routes.get(scope.get("path", "")) if scope["type"] == "http" and scope["method"] == "POST" else None
        if answer is None or not _json(scope["headers"]):
            return await self.app(scope, receive, send)
        chunks = []
        while True:
            message = await receive()
            if message["type"] != "http.request":  # the client left
                return
            chunks.append(message.get("body", b""))
            if not message.get("more_body", False):
                break
        body = chunks[0] if len(chunks) == 1 else b"".join(chunks)
        out = answer(body)
        if out is None:
            return await self.app(scope, replay(body, receive), send)
        headers = [(b"content-length", str(len(out)).encode()), (b"content-type", b"application/json")]
        await send({"type": "http.response.start", "status": 200, "headers": headers})
        await send({"type": "http.response.body", "body": out})


def _json(headers) -> bool:
    for name, value in headers:
        if name == b"content-type":
            return value.split(b";", 1)[0].strip().lower() == b"application/json"
    return False
