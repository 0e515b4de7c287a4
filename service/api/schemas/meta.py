"""Bodies of the meta and probe routes."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict

__all__ = ["Meta", "Live", "Ready"]


class Meta(BaseModel):
    model_config = ConfigDict(extra="allow")

    version: str
    n_values: list[int]
    store: dict[str, Any]
    tables: dict[str, dict[str, Any]]
    limits: dict[str, int]


class Live(BaseModel):
    status: Literal["ok"]


class Ready(BaseModel):
    status: Literal["ready"]
    n_values: list[int]
