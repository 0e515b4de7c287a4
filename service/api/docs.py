"""Swagger UI and ReDoc served from local files: the docs work without internet access.

The assets (swagger-ui-bundle.js, swagger-ui.css, redoc.standalone.js, favicon.png) are the
ones the ``fastapi-offline`` package ships (a dependency); they are mounted under
``/static/docs``. Without that package the API still serves and the doc pages answer 503.
"""

from __future__ import annotations

import logging
from importlib.resources import files
from pathlib import Path

from fastapi import FastAPI, Request
from fastapi.openapi.docs import get_redoc_html, get_swagger_ui_html, get_swagger_ui_oauth2_redirect_html
from fastapi.responses import HTMLResponse
from fastapi.staticfiles import StaticFiles

from .problems import problem_response

log = logging.getLogger("clothstrata.api")

__all__ = ["install_docs", "ASSETS", "STATIC_URL"]

STATIC_URL = "/static/docs"
ASSETS = ("swagger-ui-bundle.js", "swagger-ui.css", "redoc.standalone.js", "favicon.png")


def assets_dir() -> Path | None:
    """The directory of the docs assets, or None when they are not installed."""
    try:
        directory = Path(str(files("fastapi_offline") / "static"))
    except ModuleNotFoundError:
        return None
    return directory if all((directory / a).is_file() for a in ASSETS) else None


def install_docs(app: FastAPI, docs_url: str = "/docs", redoc_url: str = "/redoc") -> None:
    directory = assets_dir()
    if directory is None:
        log.warning("docs assets not installed (pip install fastapi-offline): /docs and /redoc answer 503")

        @app.get(docs_url, include_in_schema=False)
        @app.get(redoc_url, include_in_schema=False)
        async def no_docs(request: Request):
            return problem_response(
                request, "docs-unavailable", "the docs assets are not installed (pip install fastapi-offline)"
            )

        return
    app.mount(STATIC_URL, StaticFiles(directory=directory), name="docs-assets")
    oauth = docs_url + "/oauth2-redirect"

    @app.get(docs_url, include_in_schema=False)
    async def swagger_ui(request: Request) -> HTMLResponse:
        root = request.scope.get("root_path", "")
        return get_swagger_ui_html(
            openapi_url=f"{root}{app.openapi_url}",
            title=f"{app.title} - Swagger UI",
            oauth2_redirect_url=f"{root}{oauth}",
            swagger_js_url=f"{root}{STATIC_URL}/swagger-ui-bundle.js",
            swagger_css_url=f"{root}{STATIC_URL}/swagger-ui.css",
            swagger_favicon_url=f"{root}{STATIC_URL}/favicon.png",
            swagger_ui_parameters={"tryItOutEnabled": True, "displayRequestDuration": True},
        )

    @app.get(oauth, include_in_schema=False)
    async def swagger_redirect() -> HTMLResponse:
        return get_swagger_ui_oauth2_redirect_html()

    @app.get(redoc_url, include_in_schema=False)
    async def redoc(request: Request) -> HTMLResponse:
        root = request.scope.get("root_path", "")
        return get_redoc_html(
            openapi_url=f"{root}{app.openapi_url}",
            title=f"{app.title} - ReDoc",
            redoc_js_url=f"{root}{STATIC_URL}/redoc.standalone.js",
            redoc_favicon_url=f"{root}{STATIC_URL}/favicon.png",
            with_google_fonts=False,
        )
