"""The HTTP API of clothstrata (FastAPI): ``create_app(settings)`` and its routers.

The routes are thin over :mod:`service.ops`; errors are ``application/problem+json``
(:mod:`service.api.problems`); the docs at ``/docs`` and ``/redoc`` are served from local assets.
"""

__all__ = ["create_app", "Settings"]


def __getattr__(name: str):
    # lazily: a multi-worker server's supervisor imports service.api.server, and must not load
    # the routers, the ops and the core that only its workers use
    if name == "create_app":
        from .app import create_app

        return create_app
    if name == "Settings":
        from .settings import Settings

        return Settings
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
