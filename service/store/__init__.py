"""The certified stratification store: SQLAlchemy models, the build into SQLite (or any
SQLAlchemy database), and read-only access.

Data flows one way: ``service.core`` computes a :class:`~service.core.strata.model.Stratification`
per n, :func:`build_store` writes them, :func:`open_store` reads them back, verified.
"""

from .errors import BuildError, StoreError, StoreUnavailable
from .paths import DEFAULT_STORE, ENV_DATABASE_URL, default_database_url, resolve_url

__all__ = [
    "StoreError",
    "StoreUnavailable",
    "BuildError",
    "DEFAULT_STORE",
    "ENV_DATABASE_URL",
    "default_database_url",
    "resolve_url",
    "build_store",
    "write_store",
    "open_store",
    "StoreReader",
]


def __getattr__(name):  # lazy: importing the package must not import the core's builder
    if name in ("build_store", "write_store"):
        from . import build

        return getattr(build, name)
    if name in ("open_store", "StoreReader"):
        from . import read

        return getattr(read, name)
    raise AttributeError(name)
