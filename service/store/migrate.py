"""Running the Alembic migrations from code (the build creates its schema this way).

The Config is built here, not read from ``alembic.ini``, so the build works from any
current directory.
"""

from __future__ import annotations

from alembic import command
from alembic.config import Config
from alembic.script import ScriptDirectory
from sqlalchemy.engine import Connection

from .paths import migrations_dir, resolve_url

__all__ = ["alembic_config", "upgrade_head", "head_revision"]


def alembic_config(url: str | None = None, connection: Connection | None = None) -> Config:
    """An Alembic Config for the store's migrations, on ``url`` or on an open ``connection``."""
    cfg = Config()
    cfg.set_main_option("script_location", str(migrations_dir()))
    cfg.set_main_option("sqlalchemy.url", resolve_url(url).replace("%", "%%"))
    if connection is not None:
        cfg.attributes["connection"] = connection
    return cfg


def upgrade_head(connection: Connection) -> None:
    """``alembic upgrade head`` on an open connection (committed by the caller's transaction)."""
    command.upgrade(alembic_config(connection=connection), "head")


def head_revision() -> str:
    """The head revision of the migrations directory."""
    heads = ScriptDirectory.from_config(alembic_config()).get_heads()
    if len(heads) != 1:
        raise RuntimeError(f"the migrations must have exactly one head, found {heads}")
    return heads[0]
