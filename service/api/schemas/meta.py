"""Bodies of the meta and probe routes.

The store's ``build_info`` is typed for what every build records; a build may record more
(``extra`` members are kept), and a field an older store lacks is null.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from .common import KIND_PATTERN

__all__ = [
    "Meta",
    "Live",
    "Ready",
    "BuildInfo",
    "BuildParameters",
    "StoreCounts",
    "TableOne",
    "TableTwo",
    "PaperMissed",
    "TableRow",
    "PaperRow",
    "Limits",
]


class _Open(BaseModel):
    model_config = ConfigDict(extra="allow")


_KINDS = {"propertyNames": {"pattern": KIND_PATTERN}}


class BuildParameters(_Open):
    mode: str | None = Field(default=None, description="`exact` (certified) or `paper` (the paper's counts only)")
    n_max: int | None = None
    n_values: list[int] | None = None


class StoreCounts(_Open):
    """Row counts of one n in the store."""

    strata: int | None = None
    adjacencies: int | None = None
    degree_set: list[int] | None = None
    states: dict[str, int] | None = Field(default=None, description="kind -> number of states", json_schema_extra=_KINDS)
    state_members: int | None = None
    state_adjacencies: int | None = None


class TableOne(_Open):
    """A row of the paper's Table 1."""

    strata: int | None = None
    adjacencies: int | None = None
    degree_set: list[int] | None = None


class TableTwo(_Open):
    """A row of the paper's Table 2: the numbers of S_n- and sigma*-states."""

    sn: int | None = None
    sigma: int | None = None


class PaperMissed(_Open):
    count: int | None = Field(default=None, description="paper-only adjacencies refuted by the exact build")
    file: str | None = Field(default=None, description="the JSON-lines file listing them, beside the store")


class BuildInfo(_Open):
    """The store's build_info: parameters, code version, counts per n, timings, sha256."""

    schema_version: str | None = None
    code_version: str | None = None
    code_commit: str | None = None
    built_at: str | None = Field(default=None, description="ISO 8601 time of the build")
    parameters: BuildParameters | None = None
    counts: dict[str, StoreCounts] | None = Field(default=None, description="n -> row counts")
    timings: dict[str, Any] | None = Field(default=None, description="seconds per build step")
    table1: dict[str, TableOne] | None = Field(default=None, description="n -> Table 1 as built")
    table2: dict[str, TableTwo] | None = Field(default=None, description="n -> Table 2 as built")
    paper_table1: dict[str, TableOne] | None = Field(default=None, description="n -> Table 1 as printed in the paper")
    paper_table2: dict[str, TableTwo] | None = Field(default=None, description="n -> Table 2 as printed in the paper")
    paper_missed: dict[str, PaperMissed] | None = None
    content_sha256: str | None = Field(default=None, json_schema_extra={"pattern": "^[0-9a-f]{64}$"})
    complete: bool | None = None


class PaperRow(_Open):
    strata: int
    adjacencies: int
    degrees: list[int]
    sn: int
    sigma: int


class TableRow(_Open):
    """One n: what the store holds beside the paper's Tables 1 and 2."""

    mode: str
    strata: int
    adjacencies: int
    degrees: list[int] = Field(description="the degree set of the adjacency graph")
    states: dict[str, int] = Field(description="kind -> number of states", json_schema_extra=_KINDS)
    paper: PaperRow | None = Field(default=None, description="the paper's figures (n <= 6)")


class Limits(BaseModel):
    """The request limits (413 beyond)."""

    model_config = ConfigDict(extra="allow")
    __pydantic_extra__: dict[str, int]

    max_points: int
    max_configurations: int
    max_vertices: int
    max_meshes: int


class Meta(_Open):
    version: str
    n_values: list[int]
    store: BuildInfo
    tables: dict[str, TableRow] = Field(description="n -> the reproduced tables")
    limits: Limits


class Live(BaseModel):
    status: Literal["ok"]


class Ready(BaseModel):
    status: Literal["ready"]
    n_values: list[int]
