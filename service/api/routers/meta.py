"""Health, readiness, /v1/meta and the problem-type documents."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Path

from ..deps import ServiceDep, StoreDep
from ..problems import PROBLEMS, ProblemError, responses
from ..schemas import Live, Meta, Ready
from . import reply

router = APIRouter(tags=["meta"])


@router.head("/livez", include_in_schema=False)
@router.get(
    "/livez",
    response_model=Live,
    summary="Liveness",
    description="200 while the process serves requests, whatever the state of the store (also `HEAD`).",
)
async def livez():
    return {"status": "ok"}


@router.get(
    "/readyz",
    response_model=Ready,
    summary="Readiness",
    description=(
        "200 once the store is open, verified (schema version, row counts, sha256) and loaded; "
        "503 `store-unavailable` with a plain `reason` until then (the details are in the server "
        "log under the answer's `request_id`). While unavailable, the server retries opening the "
        "store in the background every `CLOTHSTRATA_STORE_RETRY_SECONDS`."
    ),
    responses=responses(503),
)
async def readyz(store: StoreDep):
    svc = store.require()
    return reply(Ready, {"status": "ready", "n_values": svc.n_values})


@router.get(
    "/v1/meta",
    response_model=Meta,
    summary="Version, store build info and the reproduced tables",
    description=(
        "The service version, the store's build_info (parameters, code version, counts, timings, "
        "sha256), per n the number of strata and adjacencies, the degree set and the number of "
        "states of every kind beside the paper's Tables 1 and 2, and the request limits."
    ),
    responses=responses(503),
)
def meta(svc: ServiceDep):
    return reply(Meta, svc.meta())


@router.get(
    "/problems",
    summary="Every problem type",
    description="The problem types the API answers with: slug, status, title and what it means.",
)
async def problem_types() -> list[dict]:
    return [{"type": p.uri, "status": p.status, "title": p.title, "description": p.description} for p in PROBLEMS.values()]


@router.get(
    "/problems/{slug}",
    summary="One problem type",
    description="What a problem `type` means (the `type` URI of every error body resolves here).",
    responses=responses(404),
)
async def problem_type(
    slug: Annotated[str, Path(max_length=64, openapi_examples={"no_path": {"summary": "no-path", "value": "no-path"}})],
) -> dict:
    p = PROBLEMS.get(slug)
    if p is None:
        raise ProblemError("not-found", f"no problem type {slug!r}")
    return {"type": p.uri, "status": p.status, "title": p.title, "description": p.description}
