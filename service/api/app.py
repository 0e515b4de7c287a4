"""The application factory: ``create_app(settings)``.

The store is opened read-only and loaded once, in the lifespan; the routes read the loaded
:class:`~service.ops.Service` through a dependency. While the store is unavailable the app still
starts: ``/livez`` answers, ``/readyz`` and every ``/v1`` route answer 503 with the reason.
"""

from __future__ import annotations

from contextlib import asynccontextmanager

from fastapi import Depends, FastAPI
from fastapi.concurrency import run_in_threadpool

from .. import __version__
from ..ops import Service
from .deps import StoreState
from .docs import install_docs
from .openapi import openapi_schema, operation_id
from .problems import BodyLimit, install_handlers
from .routers import classify, meta, mesh, pictures, plans, states, strata, transitions
from .settings import Settings
from .validation import reject_duplicates

__all__ = ["create_app"]

DESCRIPTION = """
Which stratum and state of Conf_n(R^2) is a cloth's set of distinctive points in, what is next
to it, the shortest sequence of wall crossings to a target, and how a mesh's vertices are
distributed over states — from a certified store (every stratum and adjacency has a witness
configuration re-checked with exact integer arithmetic).

Conventions: points are labelled 1..n in request order; a sign vector is a string of `+`/`-`
over the triples grouped by largest index (n=4: 123,124,134,234; n=5 adds 125,...,345); mesh
vertex indices are 0-based. Errors are `application/problem+json`; `type` names the problem
and is served under `/problems`. Limits (413 beyond): see `GET /v1/meta` → `limits`.
"""

TAGS = [
    {"name": "classify", "description": "configurations of points -> sign vector, stratum, states"},
    {"name": "strata", "description": "a stratum by its signs, and its neighbours across walls"},
    {"name": "transitions", "description": "shortest sequences of wall crossings"},
    {"name": "plans", "description": "single-point motion plans from a configuration to a target"},
    {"name": "states", "description": "states of a kind and their adjacency graph"},
    {"name": "mesh", "description": "the distribution of a mesh's vertices over states (m = 5, 6, 7)"},
    {"name": "pictures", "description": "zone maps, state graphs and distance heatmaps as SVG or PNG"},
    {"name": "meta", "description": "health, readiness, versions and the reproduced tables"},
]


def create_app(settings: Settings | None = None, service: Service | None = None) -> FastAPI:
    """The FastAPI app. ``service`` injects already loaded stratifications (tests, notebooks);
    without it the store named by ``settings.database_url`` is loaded at start-up."""
    settings = settings or Settings()
    store = StoreState(settings, service)

    @asynccontextmanager
    async def lifespan(app: FastAPI):
        if store.service is None:
            await run_in_threadpool(store.load)
        yield

    app = FastAPI(
        title="clothstrata",
        version=__version__,
        description=DESCRIPTION,
        openapi_tags=TAGS,
        docs_url=None,
        redoc_url=None,
        lifespan=lifespan,
        generate_unique_id_function=operation_id,
        dependencies=[Depends(reject_duplicates)],
    )
    app.state.settings = settings
    app.state.store = store
    install_handlers(app)
    install_docs(app)
    for module in (classify, strata, transitions, plans, states, mesh, pictures, meta):
        app.include_router(module.router)
    app.add_middleware(BodyLimit, max_bytes=settings.max_body_bytes)
    app.openapi = lambda: openapi_schema(app)
    return app
