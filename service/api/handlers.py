"""The app's exception handlers: every exception a request can meet becomes a problem response.

Sits above :mod:`~service.api.problems` (the problem types and bodies) and
:mod:`~service.api.validation` (the 422 formatting), which import neither this module nor each
other's handlers.
"""

from __future__ import annotations

import logging

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

from ..core.errors import ClothstrataError
from ..ops.deadline import WorkCancelled
from ..store.errors import StoreError
from .problems import (
    OUT_OF_SPACE,
    PROBLEM_JSON,
    ProblemError,
    deadline_response,
    from_exception,
    out_of_space,
    problem_response,
)
from .validation import validation_problem

__all__ = ["install_handlers"]

log = logging.getLogger("clothstrata.api")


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

    @app.exception_handler(WorkCancelled)
    async def _cancelled(request: Request, exc: WorkCancelled):
        return deadline_response(request.scope)

    @app.exception_handler(Exception)
    async def _bug(request: Request, exc: Exception):
        if out_of_space(exc):
            log.warning("out of space on %s %s: %s", request.method, request.url.path, exc)
            return problem_response(request, "insufficient-storage", OUT_OF_SPACE)
        log.error("unhandled error on %s %s", request.method, request.url.path, exc_info=exc)
        return problem_response(request, "internal-error", f"{type(exc).__name__}: the server logged it")
