"""Bodies of the classify route: one configuration or a batch."""

from __future__ import annotations

from pydantic import BaseModel, Field, model_validator

from .common import InPlane, Row, Tolerance, check_rows
from .strata import Stratum

__all__ = ["ClassifyRequest", "ClassifyResult", "ClassifyBatch"]


class ClassifyRequest(InPlane):
    """One configuration (`points`) or a batch (`configurations`); points are p1..pn in order."""

    points: list[Row | None] | None = Field(
        default=None, description="the configuration p1..pn; `null` marks an occluded (unknown) point"
    )
    configurations: list[list[Row | None]] | None = Field(default=None, description="a batch of configurations")
    tolerance: Tolerance = 0.0

    @model_validator(mode="after")
    def _one(self):
        if (self.points is None) == (self.configurations is None):
            raise ValueError("give exactly one of 'points' and 'configurations'")
        if self.points is not None:
            check_rows(self.points, self.row_format, "points", allow_null=True)
        for i, c in enumerate(self.configurations or []):
            check_rows(c, self.row_format, f"configurations[{i}]", allow_null=True)
        return self


class ClassifyResult(BaseModel):
    n: int
    signs: str = Field(
        description="exact signs; `0` marks an exactly collinear triple, `?` a triple with an occluded point"
    )
    degenerate: list[list[int]] = Field(description="triples (1-based) on a wall or within tolerance of one")
    stored: bool = Field(description="whether the store holds strata of this n")
    stratum: Stratum | None = Field(description="the stratum, when no triple is degenerate and n is stored")
    consistent: list[str] = Field(description="stored strata agreeing with every non-degenerate sign (capped)")
    consistent_count: int
    states: dict[str, str] = Field(description="kind -> state label, where every consistent stratum agrees")
    possible: dict[str, int] = Field(
        description="how many stored strata (`strata`) and states of each kind the consistent strata cover "
        "(empty when n is not stored)"
    )
    valid: bool | None = Field(description="the signs pass every 4- and 5-point relation (n <= 12)")
    note: str | None
    occluded: list[int] = Field(description="the occluded points (1-based), given as `null`")
    warnings: list[str] = Field(
        description="empty when all is well; e.g. the points do not lie roughly in the table plane of `up`"
    )


class ClassifyBatch(BaseModel):
    results: list[ClassifyResult]
