"""The application factory: ``create_app(settings)``.

The store is opened read-only and loaded once, in the lifespan; the routes read the loaded
:class:`~service.ops.Service` through a dependency. While the store is unavailable the app still
starts: ``/livez`` answers, ``/readyz`` and every ``/v1`` route answer 503 with a plain reason,
and the store is retried in the background.

Around the routes, outermost first: :class:`~service.api.middleware.RequestContext` (request id,
security headers, access log), CORS (optional), :class:`~service.api.middleware.ApiKeyGate`
(optional), :class:`~service.api.offload.BodyGate` (body limits; heavy requests to a
:class:`~service.api.offload.WorkPool` off the event loop, with a deadline), then
:class:`~service.api.middleware.FastPath` (the common classify bodies answered from their bytes,
:func:`~service.api.routers.classify.fast_answer`; the rest goes on to the routes). Each router
carries the work-budget dependency :func:`~service.api.budget.check_budget`.
"""

from __future__ import annotations

import asyncio
from contextlib import asynccontextmanager
from functools import partial

import anyio.to_thread
from fastapi import Depends, FastAPI
from fastapi.middleware.cors import CORSMiddleware

from .. import __version__
from ..ops import Service
from ..ops.render import shutdown_renderers
from . import drain
from .budget import COSTS, check_budget
from .deps import StoreState
from .docs import install_docs, install_guide
from .middleware import ApiKeyGate, FastPath, RequestContext
from .offload import BodyGate, WorkPool, run_sync
from .openapi import openapi_schema, operation_id
from .handlers import install_handlers
from ..ops.recognize import Recognizer
from .routers import classify, meta, mesh, pictures, plans, primitives, recognize, states, strata, trajectories, transitions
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
    {"name": "states", "description": "states of a kind and their adjacency graph"},
    {"name": "mesh", "description": "the distribution of a mesh's vertices over states (m = 5)"},
    {"name": "recognize", "description": "cloth states from a depth image, by a learned model (approximate)"},
    {"name": "meta", "description": "health, readiness, versions and the reproduced tables"},
]


def _inline_sync_routes() -> None:
    """FastAPI runs plain ``def`` routes and dependencies through ``run_in_threadpool``: inside a
    WorkPool thread, call them in place instead (:func:`~service.api.offload.run_sync`)."""
    import fastapi.dependencies.utils
    import fastapi.routing

    for module in (fastapi.routing, fastapi.dependencies.utils):
        current = module.run_in_threadpool
        if not getattr(current, "clothstrata_inline", False):
            module.run_in_threadpool = run_sync(current)
            module.run_in_threadpool.clothstrata_inline = True


def create_app(settings: Settings | None = None, service: Service | None = None) -> FastAPI:
    """The FastAPI app. ``service`` injects already loaded stratifications (tests, notebooks);
    without it the store named by ``settings.database_url`` is loaded at start-up."""
    settings = settings or Settings()
    _inline_sync_routes()
    store = StoreState(settings, service)
    pool = WorkPool(settings.cpu_threads, settings.max_pending, settings.request_timeout, settings.retry_after)

    @asynccontextmanager
    async def lifespan(app: FastAPI):
        # plain-def routes (GETs) share at most cpu_threads threads, like the heavy requests
        anyio.to_thread.current_default_thread_limiter().total_tokens = settings.cpu_threads
        drain.install(pool, settings.shutdown_timeout)
        retry = None
        if store.service is None:
            await asyncio.to_thread(store.load)
            if store.service is None:
                retry = asyncio.create_task(store.keep_retrying())
        yield
        if retry is not None:
            retry.cancel()
        pool.close(wait=1.0)  # after the drain: a thread still in work that never checks in is left behind
        shutdown_renderers()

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
    app.state.pool = pool
    app.state.recognizer = Recognizer(settings.model)
    install_handlers(app)
    # the probes first (routes are matched in order); the work-budget dependency only on the
    # routers holding a budgeted route (every other request would solve it for nothing)
    for router in (meta.router, classify.router, strata.router, transitions.router, plans.router, states.router,
                   mesh.router, pictures.router, trajectories.router, recognize.router, primitives.router,
                   primitives.pictures_router):
        budgeted = any(getattr(r, "path", None) in COSTS for r in router.routes)
        app.include_router(router, dependencies=[Depends(check_budget)] if budgeted else None)
    install_docs(app)
    install_guide(app)  # the documentation site at /guide, once scripts/docs has built it
    # added innermost first: RequestContext ends up outermost
    app.add_middleware(FastPath, routes={"/v1/classify": partial(classify.fast_answer, app.state)})
    app.add_middleware(
        BodyGate,
        pool=pool,
        max_body_bytes=settings.max_body_bytes,
        body_timeout=settings.body_timeout,
        body_idle_timeout=settings.body_idle_timeout,
        inline_body_bytes=settings.inline_body_bytes,
        inline_paths=INLINE_PATHS,
        max_arrays=_max_arrays(settings),
    )
    if settings.api_keys:
        app.add_middleware(ApiKeyGate, keys=settings.api_keys)
    if settings.cors_origins:
        app.add_middleware(
            CORSMiddleware,
            allow_origins=settings.cors_origins,
            allow_methods=["GET", "HEAD", "POST", "OPTIONS"],
            allow_headers=["content-type", "authorization", "x-api-key", "x-request-id"],
            expose_headers=["x-request-id", "retry-after"],
            max_age=600,
        )
    app.add_middleware(RequestContext, access_log=settings.access_log)
    app.openapi = lambda: _openapi(app)
    return app


#: routes whose cost is bounded by their body's size: small bodies are served on the event loop
INLINE_PATHS = frozenset({"/v1/classify"})


def _max_arrays(s: Settings) -> dict[str, tuple[int, str]]:
    """Per route, how many JSON arrays a body may hold (checked while it streams) and why."""
    slack = 64  # the body's own arrays: configurations, normal, corners, bounds...
    batch = (s.max_configurations * (s.max_points + 1) + slack,
             f"at most {s.max_configurations:,} configurations of {s.max_points} points")
    one = (s.max_vertices + slack, f"at most {s.max_vertices:,} vertices")
    many = (s.max_vertices + 2 * s.max_meshes + slack, f"at most {s.max_vertices:,} vertices in all")
    return {
        "/v1/classify": batch,
        "/v1/mesh/distribution": one,
        "/v1/pictures/zones": one,
        "/v1/mesh/distance": many,
        "/v1/pictures/distances": many,
        "/v1/mesh/apply": (2 * s.max_vertices + slack, f"at most {s.max_vertices:,} vertices (and as many rest vertices)"),
        "/v1/mesh/plans": (2 * s.max_vertices + slack, f"at most {s.max_vertices:,} vertices (and as many in the target)"),
        "/v1/pictures/mesh-plan": (2 * s.max_vertices + slack, f"at most {s.max_vertices:,} vertices (and as many in the target)"),
    }


def _openapi(app: FastAPI) -> dict:
    """:func:`~service.api.openapi.openapi_schema`, plus the API-key schemes when keys are required."""
    schema = openapi_schema(app)
    if app.state.settings.api_keys and "security" not in schema:
        schemes = schema.setdefault("components", {}).setdefault("securitySchemes", {})
        schemes["ApiKey"] = {"type": "apiKey", "in": "header", "name": "X-API-Key"}
        schemes["Bearer"] = {"type": "http", "scheme": "bearer"}
        schema["security"] = [{"ApiKey": []}, {"Bearer": []}]
    return schema
