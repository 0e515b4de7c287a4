"""Every error of the API as ``application/problem+json`` (RFC 9457), from one place.

Each problem ``type`` is a relative URI ``/problems/<slug>`` that the service also serves (a
client maps ``type`` to an exception; a person opens it to read what it means). The core's and
the store's exceptions map to problems here; routes never build error bodies themselves.
:mod:`service.api.handlers` installs them on the app.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from typing import Any

from fastapi import Request
from fastapi.responses import JSONResponse
from pydantic import BaseModel, ConfigDict, Field

from ..core.errors import ClothstrataError, CoincidentPoints, InvalidInput, InvalidSigns, NoPlan, NotRealisable
from ..core.graph.atlas import NoPath, NotAStratum
from ..ops import NotStored, PayloadTooLarge, SimulatorUnavailable
from ..ops.recognize import ModelUnavailable
from ..store.errors import StoreError, StoreUnavailable
from .logs import REQUEST_ID

__all__ = [
    "PROBLEM_JSON",
    "PROBLEMS",
    "Problem",
    "ProblemError",
    "problem_response",
    "responses",
    "STATUS_TEXT",
    "problem_body",
    "store_problem",
    "store_reason",
    "deadline_response",
    "out_of_space",
    "OUT_OF_SPACE",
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
            "needs), bounds, clearance, max-steps, not-found (the search budget ran out) and success (the most probable "
            "plan found is below `min_success`: `best` is its probability, `step` the step that limits it, `p_step` "
            "that step's probability).",
        ),
        ProblemType(
            "payload-too-large",
            413,
            "Payload too large",
            "The body, a configuration, a batch or a mesh exceeds a documented limit (see /v1/meta `limits`).",
        ),
        ProblemType(
            "simulator-unavailable",
            501,
            "Simulator not installed",
            "`model: mujoco` runs the cloth simulator, an optional extra this server does not have: install it with "
            "`pip install 'clothstrata[sim]'`, or use `model: ideal`.",
        ),
        ProblemType("method-not-allowed", 405, "Method not allowed", "The route exists but not with this method."),
        ProblemType(
            "store-unavailable",
            503,
            "Store unavailable",
            "The stratification store is missing, unreachable, of another schema version, or failed "
            "its integrity check: `reason` says which in plain words, `kind` names it. The details "
            "(paths, database errors) are in the server log under `request_id`. The server retries "
            "opening the store in the background.",
        ),
        ProblemType(
            "unauthorized",
            401,
            "API key required",
            "This server needs an API key: send it as `X-API-Key: <key>` or `Authorization: Bearer <key>`. "
            "/livez and /readyz stay open.",
        ),
        ProblemType(
            "request-timeout",
            408,
            "Request body too slow",
            "The body did not arrive in time (see /v1/meta `limits` and the server's "
            "CLOTHSTRATA_BODY_TIMEOUT / CLOTHSTRATA_BODY_IDLE_TIMEOUT); the connection is closed.",
        ),
        ProblemType(
            "overloaded",
            503,
            "Server busy",
            "Too many heavy requests are queued or running; retry after `Retry-After` seconds.",
        ),
        ProblemType(
            "deadline-exceeded",
            504,
            "Deadline exceeded",
            "The request's work did not finish within the server's deadline (/v1/meta `limits.deadline_ms`) "
            "and was stopped: split it into smaller requests.",
        ),
        ProblemType(
            "model-unavailable",
            503,
            "No state model",
            "POST /v1/recognize needs a model trained by `clothstrata learn`, named by the server's "
            "CLOTHSTRATA_MODEL setting: none is configured, or the configured file cannot be used (not a "
            "model, another format version); `detail` says which and what to do.",
        ),
        ProblemType("docs-unavailable", 503, "Docs unavailable", "The Swagger UI / ReDoc assets are not installed (the fastapi-offline package)."),
        ProblemType(
            "insufficient-storage",
            507,
            "Server out of space",
            "The server's disk (its temporary directory) is full: nothing was wrong with the request; "
            "retry later or tell the operator.",
        ),
        ProblemType(
            "shutting-down",
            503,
            "Server shutting down",
            "The server was stopping and could not finish this request within its drain time: retry it "
            "(another instance, or this one once restarted, will answer).",
        ),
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


#: what a client is told about a store that cannot be served, by ``StoreUnavailable.kind``
#: (the exception's own text, with paths and database errors, goes to the server log only)
STORE_REASONS = {
    "missing": "no store has been built yet",
    "unreachable": "the store's database cannot be reached or read",
    "schema": "the store has another schema version than this code (rebuild it)",
    "incomplete": "the store is incomplete (rebuild it)",
    "counts": "the store failed its integrity check (rebuild it)",
    "sha256": "the store failed its integrity check (rebuild it)",
    "integrity": "the store failed its integrity check (rebuild it)",
}


def store_reason(kind: str | None) -> str:
    """The plain reason shown to clients for a store problem of this kind."""
    return STORE_REASONS.get(kind or "", "the store could not be opened")


def request_id(scope) -> str | None:
    """The id :class:`service.api.middleware.RequestContext` gave this request (None outside it)."""
    state = scope.get("state") if scope else None
    return state.get("request_id") if isinstance(state, dict) else None


def problem_body(scope, slug: str, detail: str, status: int | None = None, **extra) -> dict:
    p = PROBLEMS[slug]
    body = {"type": p.uri, "title": p.title, "status": status or p.status, "detail": detail}
    if scope is not None and scope.get("path") is not None:
        body["instance"] = scope["path"]
    body.update(extra)
    if body["status"] >= 500:
        rid = request_id(scope)
        if rid:
            body["request_id"] = rid
    return body


def problem_response(
    request: Request | None, slug: str, detail: str, status: int | None = None, headers=None, **extra
) -> JSONResponse:
    scope = request.scope if request is not None else None
    body = problem_body(scope, slug, detail, status, **extra)
    return JSONResponse(body, status_code=body["status"], media_type=PROBLEM_JSON, headers=headers)


def store_problem(kind: str | None, detail_for_log: str) -> ProblemError:
    """The 503 for a store of this kind; the detailed text is logged (with the request id), not sent."""
    log.warning("store unavailable: %s", detail_for_log, extra={"kind": kind, "rid": REQUEST_ID.get()})
    reason = store_reason(kind)
    return ProblemError(
        "store-unavailable",
        f"the store is unavailable: {reason}; the server retries in the background",
        reason=reason,
        kind=kind or "error",
    )


def from_exception(exc: Exception) -> ProblemError:
    """The problem for a domain exception (most specific class first)."""
    msg = str(exc)
    if isinstance(exc, ProblemError):
        return exc
    if isinstance(exc, StoreUnavailable):
        return store_problem(exc.kind, msg)
    if isinstance(exc, StoreError):
        return store_problem("error", msg)
    if isinstance(exc, PayloadTooLarge):
        return ProblemError("payload-too-large", msg)
    if isinstance(exc, SimulatorUnavailable):
        return ProblemError("simulator-unavailable", msg)
    if isinstance(exc, NoPlan):
        return ProblemError("no-plan", msg, reason=exc.reason, **exc.extra)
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
    if isinstance(exc, ModelUnavailable):
        return ProblemError("model-unavailable", msg)
    if isinstance(exc, (InvalidInput, ClothstrataError)):
        return ProblemError("invalid-input", msg)
    raise TypeError(exc)


#: the detail of a 507
OUT_OF_SPACE = "the server is out of disk space (its temporary directory is full); retry later"


def out_of_space(exc: BaseException) -> bool:
    """An OSError of a full disk or quota (ENOSPC, EDQUOT)."""
    import errno

    return isinstance(exc, OSError) and exc.errno in (errno.ENOSPC, getattr(errno, "EDQUOT", errno.ENOSPC))


def deadline_response(scope) -> JSONResponse:
    """The 504 of a request whose work was stopped at its deadline."""
    return JSONResponse(
        problem_body(scope, "deadline-exceeded", "the work did not finish within the server's deadline and was stopped; "
                     "split the request into smaller ones"),
        status_code=504,
        media_type=PROBLEM_JSON,
    )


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
    503: (
        "Store unavailable (`store-unavailable`): `reason` says why, the server retries in the background; "
        "or busy (`overloaded`): retry after `Retry-After` seconds"
    ),
    501: "Not implemented here (`simulator-unavailable`): the optional simulator is not installed",
    504: "Deadline exceeded (`deadline-exceeded`): the work took longer than /v1/meta `limits.deadline_ms` and was stopped",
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
