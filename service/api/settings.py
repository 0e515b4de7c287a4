"""The service's settings: one pydantic-settings class, read from ``CLOTHSTRATA_*`` variables.

``CLOTHSTRATA_DATABASE_URL`` is the same variable the store and the CLI read (a SQLAlchemy URL
or a SQLite file path; unset means ``data/clothstrata.sqlite`` under the current directory).
"""

from __future__ import annotations

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict

from ..ops import Limits

__all__ = ["Settings"]


class Settings(BaseSettings):
    """Configuration of one server process (environment prefix ``CLOTHSTRATA_``)."""

    model_config = SettingsConfigDict(env_prefix="CLOTHSTRATA_", extra="ignore")

    database_url: str | None = Field(
        default=None, description="the store: SQLAlchemy URL or SQLite path (None: the default store)"
    )
    host: str = "127.0.0.1"
    port: int = Field(default=8000, ge=0, le=65535)
    max_body_bytes: int = Field(default=16 * 1024 * 1024, ge=1024, description="largest request body (413 beyond)")
    max_points: int = Field(default=64, ge=3, description="points per configuration (413 beyond)")
    max_configurations: int = Field(default=10_000, ge=1, description="configurations per classify batch")
    max_vertices: int = Field(default=200_000, ge=5, description="vertices per mesh request, all meshes together")
    max_meshes: int = Field(default=64, ge=1, description="meshes per distance request")
    max_consistent: int = Field(default=1_000, ge=1, description="consistent strata listed per classification")
    store_retry_seconds: float = Field(
        default=5.0, ge=0, description="while the store is unavailable, /readyz retries opening it this often"
    )
    log_level: str = "info"

    def limits(self) -> Limits:
        return Limits(
            max_points=self.max_points,
            max_configurations=self.max_configurations,
            max_vertices=self.max_vertices,
            max_meshes=self.max_meshes,
            max_consistent=self.max_consistent,
        )
