"""Bodies of the classify route: one configuration or a batch."""

from __future__ import annotations

import math
from typing import Annotated, Any

from pydantic import BaseModel, BeforeValidator, Field, model_validator

from .common import CLASSIFY_SIGNS_PATTERN, InPlane, exactly_one_of, KindOut, Row, SignsOut, StatesMap, Strict, StrictInt, Tolerance, check_rows
from .strata import OrbitStratum, Stratum

__all__ = ["Noise", "ClassifyRequest", "ClassifyResult", "ClassifyBatch", "Probabilities", "StratumP", "StateP"]


def _number(v: Any) -> bool:
    return not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)


def _sigma(v: Any) -> Any:
    """One clear message for each way a sigma can be wrong (negative, ragged, not numbers)."""
    shape = "a number, a list of one number per point, or a list of one 2x2 covariance [[a, b], [b, d]] per point"
    if _number(v):
        if v < 0:
            raise ValueError(f"sigma must be >= 0 (a standard deviation in the input's units); got {v}")
        return v
    if not isinstance(v, list) or not v:
        raise ValueError(f"sigma is {shape}")
    if all(_number(x) for x in v):
        bad = [i for i, x in enumerate(v) if x < 0]
        if bad:
            raise ValueError(f"sigma must be >= 0 (standard deviations); p{bad[0] + 1} has {v[bad[0]]}")
        return v
    ok = all(
        isinstance(c, list) and len(c) == 2 and all(isinstance(r, list) and len(r) == 2 and all(map(_number, r)) for r in c)
        for c in v
    )
    if not ok:
        raise ValueError(f"sigma is {shape}")
    return v


class Noise(Strict):
    """Gaussian positional noise of the points, in the input's units (2x2: table coordinates)."""

    sigma: Annotated[
        float | list[float] | list[list[list[float]]],
        BeforeValidator(_sigma),
        Field(
            description="one standard deviation for every point, one per point, or a 2x2 covariance per point "
            "(in the table plane's coordinates u, v; symmetric positive semi-definite)"
        ),
    ]
    samples: StrictInt = Field(default=10_000, ge=1, description="Monte-Carlo samples (at most /v1/meta limits.max_samples)")
    seed: StrictInt = Field(default=0, ge=0, description="seed of the sampler: the same seed gives the same answer")


class StratumP(BaseModel):
    signs: SignsOut
    p: float


class StateP(BaseModel):
    label: SignsOut
    p: float


class Probabilities(BaseModel):
    strata: list[StratumP] = Field(description="every stratum reached, highest probability first (capped)")
    strata_count: int = Field(description="how many strata were reached")
    states: dict[KindOut, list[StateP]] = Field(description="kind -> every state reached, highest first")
    most_likely: str | None = Field(description="the most likely stratum")
    reported: str | None = Field(description="the stratum of the points as given (null on or near a wall)")
    p_reported: float | None = Field(description="its probability")
    p_wrong: float | None = Field(description="the probability that the reported stratum is wrong")
    wall: float = Field(description="the probability of a sample exactly on a wall (noise-free points only)")
    method: str = Field(description="`exact` (no noise at all) or `sampled`")
    samples: int
    seed: int
    interval: float = Field(description="half-width at 95 % of every probability (1.96 * 0.5 / sqrt(samples)); 0 when exact")


@exactly_one_of(ClassifyPoints=("points", "noise"), ClassifyConfigurations=("configurations",))
class ClassifyRequest(InPlane):
    """One configuration (`points`) or a batch (`configurations`); points are p1..pn in order."""

    points: list[Row | None] = Field(
        default=None, description="the configuration p1..pn; `null` marks an occluded (unknown) point"
    )
    configurations: list[list[Row | None]] = Field(default=None, description="a batch of configurations")
    tolerance: Tolerance = 0.0
    noise: Noise | None = Field(default=None, description="positional uncertainty of `points`: adds `probabilities`")

    @model_validator(mode="after")
    def _one(self):
        if (self.points is None) == (self.configurations is None):
            raise ValueError("give exactly one of 'points' and 'configurations'")
        if self.noise is not None and self.points is None:
            raise ValueError("noise applies to one configuration ('points'), not to a batch")
        if self.points is not None:
            check_rows(self.points, self.row_format, "points", allow_null=True)
        for i, c in enumerate(self.configurations or []):
            check_rows(c, self.row_format, f"configurations[{i}]", allow_null=True)
        return self


class ClassifyResult(BaseModel):
    n: int
    signs: str = Field(
        description="exact signs; `0` marks an exactly collinear triple, `?` a triple with an occluded point",
        json_schema_extra={"pattern": CLASSIFY_SIGNS_PATTERN},
    )
    degenerate: list[list[int]] = Field(
        description="triples (1-based) on a wall or within tolerance of one: the first 32 "
        "(each is a `0` in `signs`; `degenerate_count` counts them all)"
    )
    degenerate_count: int = Field(default=0, description="how many triples are degenerate (`degenerate` lists the first 32)")
    stored: bool = Field(description="whether the store holds strata of this n")
    stratum: OrbitStratum | Stratum | None = Field(description="the stratum, when no triple is degenerate and n is stored (n = 8: with its orbit)")
    consistent: list[SignsOut] = Field(description="stored strata agreeing with every non-degenerate sign (capped)")
    consistent_count: int
    states: StatesMap = Field(description="kind -> state label, where every consistent stratum agrees")
    possible: dict[str, int] = Field(
        description="how many stored strata (`strata`) and states of each kind the consistent strata cover "
        "(empty when n is not stored)"
    )
    valid: bool | None = Field(description="the signs pass every 4- and 5-point relation (n <= 12)")
    note: str | None
    occluded: list[int] = Field(description="the occluded points (1-based), given as `null`")
    probabilities: Probabilities | None = Field(description="with `noise`: probabilities of strata and states")
    warnings: list[str] = Field(
        description="empty when all is well; e.g. the points do not lie roughly in the table plane of `up`"
    )


class ClassifyBatch(BaseModel):
    results: list[ClassifyResult]
