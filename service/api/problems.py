"""Every error of the API as ``application/problem+json`` (RFC 9457), from one place.

Each problem ``type`` is a relative URI ``/problems/<slug>`` that the service also serves (a
client maps ``type`` to an exception; a person opens it to read what it means). The core's and
the store's exceptions map to problems here; routes never build error bodies themselves.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from pydantic import BaseModel, ConfigDict, Field
from starlette.exceptions import HTTPException as StarletteHTTPException

from ..core.errors import ClothstrataError, CoincidentPoints, InvalidInput, InvalidSigns, NoPlan, NotRealisable
from ..core.graph import NoPath, NotAStratum
from ..ops import NotStored, PayloadTooLarge
from ..store.errors import StoreError, StoreUnavailable

__all__ = [
    "PROBLEM_JSON",
    "PROBLEMS",
    "Problem",
    "ProblemError",
    "problem_response",
    "install_handlers",
    "responses",
    "STATUS_TEXT",
    "BodyLimit",
]

log = logging.getLogger("clothstrata.api")

PROBLEM_JSON = "application/problem+json"


@dataclass(frozen=True)
class ProblemType:
    slug: str
    status: int
    title: str
    description: str

    @property
    def uri(self) -> str:
        return f"/problems/{self.slug}"


PROBLEMS = {
    p.slug: p
    for p in [
        ProblemType("malformed-json", 400, "Malformed JSON", "The body is not valid JSON."),
        ProblemType(
            "invalid-request",
            422,
            "Request does not match the schema",
            "A field is missing, has the wrong type (booleans are not numbers, strings are not "
            "numbers), is not finite (NaN, Infinity) or has the wrong shape. `errors` lists each "
            "failure with its location.",
        ),
        ProblemType(
            "unsupported-media-type",
            415,
            "Body is not JSON",
            "The body was sent without `Content-Type: application/json` (curl -d sends "
            "application/x-www-form-urlencoded): send it as JSON with that header.",
        ),
        ProblemType(
            "duplicate-key",
            422,
            "Duplicated key",
            "A key appears twice in one JSON object, or a query parameter is repeated (`?n=4&n=6`): "
            "which value was meant is ambiguous, so neither is taken. `key` names it, `in` says "
            "where (`body` with its `path`, or `query`).",
        ),
        ProblemType("invalid-input", 422, "Invalid input", "The request is well-formed but its values cannot be used; `detail` says why."),
        ProblemType(
            "invalid-signs",
            422,
            "Malformed sign vector",
            "A sign vector is a string of `+` and `-` whose length is C(n,3) for some n >= 3 (1, 4, 10, 20, 35, ...).",
        ),
        ProblemType(
            "not-realisable",
            404,
            "No configuration has these signs",
            "The sign vector is well-formed but no configuration of points has it: `subset` names "
            "the 4 or 5 points (1-based) whose signs break a relation, `relation` which one. 404 when "
            "the vector names a resource in the path, 422 inside a request body.",
        ),
        ProblemType(
            "coincident-points",
            422,
            "Coincident points",
            "Two or more points coincide (after projection onto the table plane for 3D input): `pairs` lists them.",
        ),
        ProblemType("not-found", 404, "Not found", "No such stratum, state, stored n or route."),
        ProblemType(
            "no-path",
            422,
            "No transition",
            "No sequence of allowed wall crossings joins the source to the target; `reason` is one "
            "of empty-target, source-avoided, target-avoided, fixed-wall, unreachable and `reachable` "
            "counts what the search could reach.",
        ),
        ProblemType(
            "no-plan",
            422,
            "No motion plan",
            "No single-point motion plan takes the configuration to the target under the given movable "
            "points, box, clearance and step limit; `reason` is one of fixed-wall (the target needs a "
            "fixed point to move), unreachable, no-cell (the fixed points' lines bound no cell the target "
            "needs), bounds, clearance, max-steps and not-found (the search budget ran out).",
        ),
        ProblemType(
            "payload-too-large",
            413,
            "Payload too large",
            "The body, a configuration, a batch or a mesh exceeds a documented limit (see /v1/meta `limits`).",
        ),
        ProblemType("method-not-allowed", 405, "Method not allowed", "The route exists but not with this method."),
        ProblemType(
            "store-unavailable",
            503,
            "Store unavailable",
            "The stratification store is missing, unreachable, of another schema version, or failed "
            "its count or sha256 check; `reason` says which. The server retries while /readyz is polled.",
        ),
        ProblemType("docs-unavailable", 503, "Docs unavailable", "The Swagger UI / ReDoc assets are not installed (the fastapi-offline package)."),
        ProblemType("internal-error", 500, "Internal error", "A bug: the server logged it."),
    ]
}


class Problem(BaseModel):
    """An RFC 9457 problem; extension members depend on ``type``."""

    model_config = ConfigDict(extra="allow")

    type: str = Field(description="`/problems/<slug>`: what kind of problem (also served as a document)")
    title: str
    status: int
    detail: str
    instance: str | None = Field(default=None, description="the request path")


class ProblemError(Exception):
    """Raised by routes to answer with a problem of a given slug (and optional status)."""

    def __init__(self, slug: str, detail: str, status: int | None = None, **extra: Any):
        super().__init__(detail)
        self.slug = slug
        self.detail = detail
        self.status = status or PROBLEMS[slug].status
        self.extra = extra


def problem_response(
    request: Request | None, slug: str, detail: str, status: int | None = None, headers=None, **extra
) -> JSONResponse:
    p = PROBLEMS[slug]
    body = {"type": p.uri, "title": p.title, "status": status or p.status, "detail": detail}
    if request is not None:
        body["instance"] = request.url.path
    body.update(extra)
    return JSONResponse(body, status_code=status or p.status, media_type=PROBLEM_JSON, headers=headers)


def from_exception(exc: Exception) -> ProblemError:
    """The problem for a domain exception (most specific class first)."""
    msg = str(exc)
    if isinstance(exc, ProblemError):
        return exc
    if isinstance(exc, StoreUnavailable):
        return ProblemError("store-unavailable", msg, reason=exc.reason, kind=exc.kind)
    if isinstance(exc, StoreError):
        return ProblemError("store-unavailable", msg, reason=msg, kind="error")
    if isinstance(exc, PayloadTooLarge):
        return ProblemError("payload-too-large", msg)
    if isinstance(exc, NoPlan):
        return ProblemError("no-plan", msg, reason=exc.reason)
    if isinstance(exc, NoPath):
        return ProblemError("no-path", msg, reason=exc.reason, reachable=exc.reachable)
    if isinstance(exc, NotRealisable):
        return ProblemError("not-realisable", msg, status=422, subset=list(exc.subset), relation=exc.relation)
    if isinstance(exc, CoincidentPoints):
        return ProblemError("coincident-points", msg, pairs=[list(p) for p in exc.pairs])
    if isinstance(exc, InvalidSigns):
        return ProblemError("invalid-signs", msg)
    if isinstance(exc, (NotAStratum, NotStored)):
        return ProblemError("not-found", msg)
    if isinstance(exc, (InvalidInput, ClothstrataError)):
        return ProblemError("invalid-input", msg)
    raise TypeError(exc)


def install_handlers(app: FastAPI) -> None:
    """Map every exception the app can meet to a problem response."""

    @app.exception_handler(ProblemError)
    async def _problem(request: Request, exc: ProblemError):
        return problem_response(request, exc.slug, exc.detail, exc.status, **exc.extra)

    async def _domain(request: Request, exc: Exception):
        p = from_exception(exc)
        return problem_response(request, p.slug, p.detail, p.status, **p.extra)

    for cls in (ClothstrataError, StoreError):
        app.add_exception_handler(cls, _domain)

    @app.exception_handler(RequestValidationError)
    async def _validation(request: Request, exc: RequestValidationError):
        from .validation import validation_problem  # the 422 formatting lives there

        return validation_problem(request, exc)

    @app.exception_handler(StarletteHTTPException)
    async def _http(request: Request, exc: StarletteHTTPException):
        slug = {404: "not-found", 405: "method-not-allowed", 413: "payload-too-large", 400: "malformed-json"}.get(
            exc.status_code
        )
        if slug is None:
            return JSONResponse(
                {"type": "about:blank", "title": str(exc.detail), "status": exc.status_code, "detail": str(exc.detail)},
                status_code=exc.status_code,
                media_type=PROBLEM_JSON,
            )
        detail = str(exc.detail) if exc.status_code != 404 else f"no route {request.url.path}"
        return problem_response(request, slug, detail, exc.status_code, headers=getattr(exc, "headers", None))

    @app.exception_handler(Exception)
    async def _bug(request: Request, exc: Exception):
        log.exception("unhandled error on %s %s", request.method, request.url.path)
        return problem_response(request, "internal-error", f"{type(exc).__name__}: the server logged it")


# what each status means on a route, naming its problem types (a route adds its own cases)
STATUS_TEXT = {
    400: "Malformed JSON (`malformed-json`): the body does not parse; `detail` gives the position",
    401: "Missing or wrong API key",
    404: "Not found (`not-found`): no such resource, or the store does not hold this n",
    413: "Payload too large (`payload-too-large`): over a limit listed in /v1/meta `limits`",
    415: "Body is not JSON (`unsupported-media-type`): send it with `Content-Type: application/json`",
    422: (
        "The request does not match the schema (`invalid-request`, each failure in `errors`), "
        "repeats a key or query parameter (`duplicate-key`), or its values cannot be used (`invalid-input`)"
    ),
    503: "Store unavailable (`store-unavailable`): `reason` says why; the server retries, try again later",
    504: "The request took longer than its deadline",
}


def responses(*statuses: int, notes: dict[int, str] | None = None) -> dict:
    """The ``responses=`` of a route: each status documented as a problem, described by
    :data:`STATUS_TEXT` and, where given, the route's own ``notes`` for it (appended)."""
    out = {}
    for status in statuses:
        text = STATUS_TEXT.get(status) or "; ".join(p.title for p in PROBLEMS.values() if p.status == status) or "problem"
        if notes and status in notes:
            text = f"{text}. {notes[status]}"
        out[status] = {
            "description": text,
            "content": {PROBLEM_JSON: {"schema": {"$ref": "#/components/schemas/Problem"}}},
        }
    return out


class BodyLimit:
    """ASGI middleware: 413 for bodies above ``max_bytes`` (declared or streamed)."""

    def __init__(self, app, max_bytes: int):
        self.app = app
        self.max_bytes = max_bytes

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http" or scope["method"] in ("GET", "HEAD", "OPTIONS", "DELETE"):
            return await self.app(scope, receive, send)
        declared = dict(scope.get("headers") or []).get(b"content-length")
        if declared is not None:
            try:
                too_big = int(declared) > self.max_bytes
            except ValueError:
                too_big = False
            if too_big:
                return await self._reject(scope, send, int(declared))
        chunks, size = [], 0
        while True:
            message = await receive()
            if message["type"] == "http.disconnect":
                return
            body = message.get("body", b"")
            size += len(body)
            if size > self.max_bytes:
                return await self._reject(scope, send, size)
            chunks.append(body)
            if not message.get("more_body", False):
                break
        whole = b"".join(chunks)
        sent = False

        async def replay():
            nonlocal sent
            if not sent:
                sent = True
                return {"type": "http.request", "body": whole, "more_body": False}
            return await receive()

        return await self.app(scope, replay, send)

    async def _reject(self, scope, send, size: int):
        p = PROBLEMS["payload-too-large"]
        import json

        body = json.dumps(
            {
                "type": p.uri,
                "title": p.title,
                "status": 413,
                "detail": f"the body has {'at least ' if size else ''}{size} bytes; the limit is {self.max_bytes}",
                "instance": scope.get("path"),
                "limit": self.max_bytes,
            }
        ).encode()
        await send(
            {
                "type": "http.response.start",
                "status": 413,
                "headers": [(b"content-type", PROBLEM_JSON.encode()), (b"content-length", str(len(body)).encode()),
                            (b"connection", b"close")],
            }
        )
        await send({"type": "http.response.body", "body": body})
