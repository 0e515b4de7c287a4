"""The HTTP API of clothstrata (FastAPI): ``create_app(settings)`` and its routers.

The routes are thin over :mod:`service.ops`; errors are ``application/problem+json``
(:mod:`service.api.problems`); the docs at ``/docs`` and ``/redoc`` are served from local assets.
"""

from .app import create_app
from .settings import Settings

__all__ = ["create_app", "Settings"]
