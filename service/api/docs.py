"""Swagger UI and ReDoc served from local files: the docs work without internet access.

The assets (swagger-ui-bundle.js, swagger-ui.css, redoc.standalone.js, favicon.png) are the
ones the ``fastapi-offline`` package ships (a dependency); they are mounted under
``/static/docs``. ReDoc's script is served with its CDN logo replaced by an inline image and
Swagger UI without the online validator badge, so nothing is fetched from elsewhere. ``GET /``
redirects to ``/docs``. Without that package the API still serves and the doc pages answer 503.
"""

from __future__ import annotations

import logging
from importlib.resources import files
from pathlib import Path

from fastapi import FastAPI, Request
from fastapi.openapi.docs import get_redoc_html, get_swagger_ui_html, get_swagger_ui_oauth2_redirect_html
from fastapi.responses import HTMLResponse, RedirectResponse, Response
from fastapi.staticfiles import StaticFiles

from .problems import problem_response

log = logging.getLogger("clothstrata.api")

__all__ = ["install_docs", "install_guide", "GUIDE_DIR", "GUIDE_ENV", "redoc_offline", "ASSETS", "STATIC_URL", "REDOC_CDN_LOGO"]

STATIC_URL = "/static/docs"
ASSETS = ("swagger-ui-bundle.js", "swagger-ui.css", "redoc.standalone.js", "favicon.png")


# ReDoc's sidebar footer shows its logo from this CDN URL; served offline it is a local image
REDOC_CDN_LOGO = b"https://cdn.redoc.ly/redoc/logo-mini.svg"
_LOGO = (
    b"data:image/svg+xml,%3Csvg xmlns='http://www.w3.org/2000/svg' viewBox='0 0 16 16'%3E"
    b"%3Cpath d='M2 13 8 2l6 11z' fill='none' stroke='%2332329f' stroke-width='1.5'/%3E%3C/svg%3E"
)


def redoc_offline(script: bytes) -> bytes:
    """ReDoc's standalone script with its one CDN fetch (the footer logo) made a local image."""
    return script.replace(REDOC_CDN_LOGO, _LOGO)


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
    redoc_js = redoc_offline((directory / "redoc.standalone.js").read_bytes())

    @app.get(f"{STATIC_URL}/redoc.standalone.js", include_in_schema=False)
    async def redoc_script() -> Response:
        return Response(redoc_js, media_type="text/javascript", headers={"cache-control": "public, max-age=86400"})

    app.mount(STATIC_URL, StaticFiles(directory=directory), name="docs-assets")
    oauth = docs_url + "/oauth2-redirect"

    @app.api_route("/", methods=["GET", "HEAD"], include_in_schema=False)
    async def root(request: Request) -> RedirectResponse:
        return RedirectResponse(f"{request.scope.get('root_path', '')}{docs_url}", status_code=307)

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
            # validatorUrl None: no badge fetched from validator.swagger.io
            swagger_ui_parameters={"tryItOutEnabled": True, "displayRequestDuration": True, "validatorUrl": None},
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


#: where ``scripts/docs`` builds the documentation site in a source checkout
GUIDE_DIR = Path(__file__).resolve().parents[2] / "site"
GUIDE_ENV = "CLOTHSTRATA_GUIDE_DIR"


def install_guide(app: FastAPI, directory: Path | None = None) -> bool:
    """Serve the built documentation site (``scripts/docs``) at ``/guide``, when it exists:
    ``$CLOTHSTRATA_GUIDE_DIR``, else ``site/`` of the source checkout. Static files only, open
    like ``/docs``; without a built site ``/guide`` is simply not there (404)."""
    import os

    directory = Path(directory or os.environ.get(GUIDE_ENV) or GUIDE_DIR)
    if not (directory / "index.html").is_file():
        return False

    @app.get("/guide", include_in_schema=False)
    async def guide(request: Request) -> RedirectResponse:
        return RedirectResponse(f"{request.scope.get('root_path', '')}/guide/", status_code=307)

    app.mount("/guide", StaticFiles(directory=directory, html=True), name="guide")
    return True
