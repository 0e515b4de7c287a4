"""Serve the API with uvicorn: ``run(host, port, database_url)`` (what ``clothstrata serve`` calls).

Also runnable as ``python -m service.api.server [--host H] [--port P] [--database-url URL]``.
"""

from __future__ import annotations

import argparse

import uvicorn

from .app import create_app
from .settings import Settings

__all__ = ["run", "main"]


def run(host: str | None = None, port: int | None = None, database_url: str | None = None, **overrides) -> None:
    """Serve until interrupted. Unset arguments come from ``CLOTHSTRATA_*`` variables, then defaults."""
    values = {k: v for k, v in dict(host=host, port=port, database_url=database_url, **overrides).items() if v is not None}
    settings = Settings(**values)
    app = create_app(settings)
    uvicorn.run(
        app,
        host=settings.host,
        port=settings.port,
        log_level=settings.log_level,
        proxy_headers=False,
        server_header=False,
        timeout_graceful_shutdown=5,
    )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m service.api.server", description=__doc__.splitlines()[0])
    parser.add_argument("--host")
    parser.add_argument("--port", type=int)
    parser.add_argument("--database-url")
    args = parser.parse_args(argv)
    run(args.host, args.port, args.database_url)


if __name__ == "__main__":
    main()
