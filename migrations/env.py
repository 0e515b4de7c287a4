"""Alembic environment of the clothstrata store.

The database comes from, in order: a connection handed over by the caller
(``config.attributes["connection"]``, how ``service.store.migrate`` runs it), ``-x url=...``,
``$CLOTHSTRATA_DATABASE_URL``, ``sqlalchemy.url`` in the ini file, and finally the default
store ``data/clothstrata.sqlite`` under the current directory.
"""

from __future__ import annotations

import os

from alembic import context
from sqlalchemy import create_engine, pool

from service.store.models import metadata
from service.store.paths import ENV_DATABASE_URL, resolve_url

config = context.config
target_metadata = metadata


def _url() -> str:
    x = context.get_x_argument(as_dictionary=True)
    if x.get("url"):
        return resolve_url(x["url"])
    if os.environ.get(ENV_DATABASE_URL):
        return resolve_url(None)
    return resolve_url(config.get_main_option("sqlalchemy.url") or None)


def _configure(**kw) -> None:
    context.configure(
        target_metadata=target_metadata,
        render_as_batch=True,
        compare_type=True,
        **kw,
    )


def run_migrations_offline() -> None:
    _configure(url=_url(), literal_binds=True, dialect_opts={"paramstyle": "named"})
    with context.begin_transaction():
        context.run_migrations()


def run_migrations_online() -> None:
    connection = config.attributes.get("connection")
    if connection is not None:
        _configure(connection=connection)
        with context.begin_transaction():
            context.run_migrations()
        return
    engine = create_engine(_url(), poolclass=pool.NullPool)
    with engine.connect() as connection:
        _configure(connection=connection)
        with context.begin_transaction():
            context.run_migrations()
    engine.dispose()


if context.is_offline_mode():
    run_migrations_offline()
else:
    run_migrations_online()
