"""The service's settings: one pydantic-settings class, read from ``CLOTHSTRATA_*`` variables.

``CLOTHSTRATA_DATABASE_URL`` is the same variable the store and the CLI read (a SQLAlchemy URL
or a SQLite file path; unset means ``data/clothstrata.sqlite`` under the current directory).
Lists (``API_KEYS``, ``CORS_ORIGINS``) are comma-separated. ``CLOTHSTRATA_MODEL`` names a model
file of ``clothstrata learn`` for ``POST /v1/recognize``.
"""

from __future__ import annotations

import math
import os
from typing import TYPE_CHECKING, Annotated, Literal

from pydantic import Field, field_validator
from pydantic_settings import BaseSettings, NoDecode, SettingsConfigDict

if TYPE_CHECKING:  # imported in limits(): the settings are read before the ops are needed
    from ..ops import Limits

__all__ = ["Settings", "default_workers"]


def default_workers() -> int:
    """One worker per CPU this process may use, at most 4 (each holds its own copy of the atlases)."""
    try:
        cpus = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cpus = os.cpu_count() or 1
    return max(1, min(4, cpus))


CommaList = Annotated[list[str], NoDecode]


class Settings(BaseSettings):
    """Configuration of one server (environment prefix ``CLOTHSTRATA_``)."""

    model_config = SettingsConfigDict(env_prefix="CLOTHSTRATA_", extra="ignore")

    database_url: str | None = Field(
        default=None, description="the store: SQLAlchemy URL or SQLite path (None: the default store)"
    )
    model: str | None = Field(
        default=None, description="a state model from `clothstrata learn`, served by POST /v1/recognize (None: 503 there)"
    )
    host: str = "127.0.0.1"
    port: int = Field(default=8000, ge=0, le=65535)
    workers: int = Field(default_factory=default_workers, ge=1, le=64, description="uvicorn worker processes")

    # what one request may ask for (413 beyond)
    max_body_bytes: int = Field(default=16 * 1024 * 1024, ge=1024, description="largest request body (413 beyond)")
    max_points: int = Field(default=64, ge=3, description="points per configuration (413 beyond)")
    max_configurations: int = Field(default=10_000, ge=1, description="configurations per classify batch")
    max_vertices: int = Field(default=200_000, ge=5, description="vertices per mesh request, all meshes together")
    max_meshes: int = Field(default=64, ge=1, description="meshes per distance request")
    max_consistent: int = Field(default=1_000, ge=1, description="consistent strata listed per classification")
    max_samples: int = Field(default=100_000, ge=1, description="noise samples per classification (noise.samples)")
    max_frames: int = Field(default=100_000, ge=1, description="frames per trajectory (/v1/trajectories/label)")
    max_signs: int = Field(
        default=4_000_000, ge=1_000, description="orientation signs per request: the sum of C(n,3) over its configurations"
    )
    max_label_work: int = Field(
        default=50_000_000,
        ge=0,
        description="S_n labels computed outside the store (n not stored, n <= 8): the sum of n!*C(n,3) per request",
    )

    # time and concurrency (per worker process)
    request_timeout: float = Field(default=30.0, gt=0, description="deadline of a request's work, seconds (504 beyond)")
    shutdown_timeout: float = Field(
        default=30.0, gt=0,
        description="on SIGTERM, requests in flight get this long to finish; those still running answer 503",
    )
    cpu_threads: int = Field(default=2, ge=1, le=64, description="threads running heavy requests off the event loop")
    max_pending: int = Field(default=128, ge=1, description="heavy requests queued or running before 503 + Retry-After")
    retry_after: int = Field(default=1, ge=0, description="the Retry-After of a 503 when overloaded, seconds")
    inline_body_bytes: int = Field(
        default=1024, ge=0, description="bodies up to this size are handled on the event loop (no thread hop)"
    )
    header_timeout: float = Field(default=10.0, gt=0, description="seconds to send the request line and headers")
    body_timeout: float = Field(default=30.0, gt=0, description="seconds to send the whole body (408 beyond)")
    body_idle_timeout: float = Field(default=5.0, gt=0, description="longest pause while sending a body (408 beyond)")
    keep_alive_timeout: float = Field(default=5.0, gt=0, description="an idle keep-alive connection is closed after this")
    max_connections: int = Field(default=4096, ge=1, description="open connections and tasks before uvicorn answers 503")
    max_client_connections: int = Field(
        default=1024, ge=0, description="open connections of one client address (0: no limit); beyond, closed at once"
    )

    # security
    api_keys: CommaList = Field(default_factory=list, description="accepted API keys (empty: no key needed)")
    cors_origins: CommaList = Field(default_factory=list, description="origins allowed by CORS (empty: no CORS)")

    store_retry_seconds: float = Field(
        default=5.0, ge=0, description="while the store is unavailable, retry opening it this often"
    )
    log_level: str = "info"
    log_format: Literal["json", "text"] = "json"
    access_log: bool = Field(default=True, description="one JSON line per request")

    @field_validator("api_keys", "cors_origins", mode="before")
    @classmethod
    def _split(cls, value):
        if isinstance(value, str):
            return [v.strip() for v in value.split(",") if v.strip()]
        return value

    def limits(self) -> Limits:
        from ..ops import Limits

        return Limits(
            max_points=self.max_points,
            max_configurations=self.max_configurations,
            max_vertices=self.max_vertices,
            max_meshes=self.max_meshes,
            max_consistent=self.max_consistent,
            max_samples=self.max_samples,
            max_frames=self.max_frames,
            max_signs=self.max_signs,
            max_label_work=self.max_label_work,
            max_body_bytes=self.max_body_bytes,
            deadline_ms=math.ceil(self.request_timeout * 1000),
        )
