"""Where the store lives: database URLs, the default SQLite file, the migrations directory.

A *target* is given as a SQLAlchemy URL (``sqlite:///data/x.sqlite``,
``postgresql+psycopg://user@host/db``) or as a plain file path, which means SQLite. With no
target, ``$CLOTHSTRATA_DATABASE_URL`` is used when set, else ``data/clothstrata.sqlite``
under the current directory.

>>> resolve_url("postgresql+psycopg://u@h/db")
'postgresql+psycopg://u@h/db'
>>> sqlite_path("postgresql+psycopg://u@h/db") is None
True
>>> sqlite_path("sqlite:////tmp/x.sqlite").as_posix()
'/tmp/x.sqlite'
"""

from __future__ import annotations

import os
from pathlib import Path

from sqlalchemy.engine import make_url
from sqlalchemy.exc import ArgumentError

from .errors import StoreError

__all__ = [
    "ENV_DATABASE_URL",
    "DEFAULT_STORE",
    "default_database_url",
    "resolve_url",
    "sqlite_path",
    "display_url",
    "migrations_dir",
]

#: environment variable naming the store (a URL or a SQLite file path)
ENV_DATABASE_URL = "CLOTHSTRATA_DATABASE_URL"
#: the default SQLite store, relative to the current directory
DEFAULT_STORE = Path("data") / "clothstrata.sqlite"


def default_database_url() -> str:
    """``$CLOTHSTRATA_DATABASE_URL`` if set, else the SQLite URL of ``./data/clothstrata.sqlite``."""
    return resolve_url(None)


def resolve_url(url_or_path: str | os.PathLike | None) -> str:
    """A SQLAlchemy URL for a URL, a SQLite file path, or None (the default store)."""
    if url_or_path is None or (isinstance(url_or_path, str) and not url_or_path.strip()):
        url_or_path = os.environ.get(ENV_DATABASE_URL) or None
    if url_or_path is None:
        url_or_path = DEFAULT_STORE
    if isinstance(url_or_path, os.PathLike) or "://" not in str(url_or_path):
        return "sqlite:///" + Path(url_or_path).expanduser().absolute().as_posix()
    url = str(url_or_path)
    try:
        make_url(url)
    except ArgumentError as exc:
        raise StoreError(f"not a database URL: {url!r} ({exc})") from None
    return url


def sqlite_path(url: str) -> Path | None:
    """The file of a SQLite URL; None for other databases. In-memory SQLite is refused."""
    u = make_url(url)
    if u.get_backend_name() != "sqlite":
        return None
    if not u.database or u.database == ":memory:" or u.database.startswith("file:"):
        raise StoreError(f"the store must be a SQLite file, not {display_url(url)}")
    return Path(u.database)


def display_url(url: str) -> str:
    """The URL with any password hidden, for messages."""
    try:
        return make_url(url).render_as_string(hide_password=True)
    except ArgumentError:
        return url


def migrations_dir() -> Path:
    """The Alembic script directory: ``$CLOTHSTRATA_MIGRATIONS`` if set, else ``migrations/``
    at the root of the source checkout this package runs from (an editable install), else
    ``./migrations`` (a non-editable install run from the source tree, e.g. a Docker build).
    """
    env = os.environ.get("CLOTHSTRATA_MIGRATIONS")
    if env:
        candidates = [Path(env)]
    else:
        candidates = [Path(__file__).resolve().parents[2] / "migrations", Path.cwd() / "migrations"]
    for path in candidates:
        if (path / "env.py").is_file() and (path / "versions").is_dir():
            return path
    raise StoreError(
        f"Alembic migrations not found (looked in {', '.join(map(str, candidates))}); "
        "install clothstrata from its source checkout (pip install -e .), run from the "
        "checkout, or set CLOTHSTRATA_MIGRATIONS"
    )
