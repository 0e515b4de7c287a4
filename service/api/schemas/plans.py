"""Bodies of the motion-plan route (and of the plan picture, which takes the same request)."""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from .classify import Noise
from .common import Coord, InPlane, Row, Signs, Strict, StrictInt, check_rows

__all__ = ["PlanTarget", "PlanRequest", "PlanCrossing", "PlanStep", "PlanTargetState", "MotionPlan", "Actuation"]


class Actuation(Strict):
    """Where a placed point really lands: a Gaussian around `to` (table coordinates)."""

    sigma: Coord | None = Field(default=None, description="one standard deviation in every direction (>= 0)")
    covariance: list[list[Coord]] | None = Field(
        default=None, min_length=2, max_length=2,
        description="a 2x2 covariance [[a, b], [b, d]], symmetric positive definite")

    @model_validator(mode="after")
    def _one(self):
        if (self.sigma is None) == (self.covariance is None):
            raise ValueError("give exactly one of 'sigma' and 'covariance'")
        return self


class PlanTarget(Strict):
    """A stratum (`signs`) or a state (`state` label and `kind`, default `sn`)."""

    signs: Signs | None = None
    state: Signs | None = Field(default=None, description="a state label: any member is a target")
    kind: str | None = Field(default=None, max_length=64, description="the state's kind (default `sn`)")

    @model_validator(mode="after")
    def _one(self):
        if (self.signs is None) == (self.state is None):
            raise ValueError("give exactly one of 'signs' and 'state'")
        if self.kind is not None and self.state is None:
            raise ValueError("'kind' goes with 'state'")
        return self


class PlanRequest(InPlane):
    points: list[Row] = Field(min_length=3, description="the current configuration p1..pn (as for /v1/classify)")
    target: PlanTarget
    movable: list[StrictInt] | None = Field(
        default=None, min_length=1, max_length=64,
        description="points (1-based) the robot may move (default: all); every other point stays exactly where it is",
    )
    clearance: Coord = Field(
        default=0.0, ge=0,
        description="every point placed keeps at least this distance from every wall through it, relative to the "
        "bounding-box diagonal of `points` (the distance of a triple is its triangle's smallest height)",
    )
    bounds: list[list[Coord]] | None = Field(
        default=None, min_length=2, max_length=2,
        description="[[xmin, ymin], [xmax, ymax]] in table coordinates: the box every point stays in (the table); "
        "default: the points' bounding box grown by its diagonal (further only when a needed cell lies beyond)",
    )
    max_steps: StrictInt | None = Field(default=None, ge=0, description="at most this many steps (crossings and repositions)")
    noise: Noise | None = Field(
        default=None, description="how well the points are seen (as for /v1/classify): gives `p_start`, and the "
        "other points' uncertainty enters each step's `p_success` (to first order)")
    actuation: Actuation | None = Field(
        default=None, description="where a placed point lands, around `to`: each step's `p_success` is the "
        "probability that it lands in the planned cell")
    objective: Literal["shortest", "robust"] = Field(
        default="shortest", description="`shortest`: the fewest crossings; `robust`: the fewest crossings, each `to` "
        "placed where it most likely lands in its cell, and the most probable of the shortest plans found "
        "(needs `actuation` or `noise`)")
    min_success: Coord | None = Field(
        default=None, description="refuse (422 `no-plan`, reason `success`) a plan whose `p_success` is below this "
        "probability in (0, 1]")

    @model_validator(mode="before")
    @classmethod
    def _actuation_needs_a_target(cls, data):
        if isinstance(data, dict) and data.get("actuation") is not None and data.get("target") is None:
            raise ValueError('actuation describes where a placed point of a plan lands: it needs a plan `target` '
                             '({"signs": ...} or {"state": ..., "kind": ...})')
        return data

    @model_validator(mode="after")
    def _rows(self):
        check_rows(self.points, self.row_format, "points")
        if self.bounds is not None and any(len(b) != 2 for b in self.bounds):
            raise ValueError("bounds is [[xmin, ymin], [xmax, ymax]]")
        return self


class PlanCrossing(BaseModel):
    triple: list[int] = Field(description="the wall crossed (1-based, ascending)")
    alignment: str = Field(description="`i-j-k`: at the crossing p_j lies between p_i and p_k")


class PlanStep(BaseModel):
    move: int = Field(description="the point moved (1-based)")
    from_: list[float] = Field(alias="from", description="where it starts (the input's frame and row format)")
    to: list[float] = Field(description="where it ends, along a straight segment")
    crosses: PlanCrossing | None = Field(description="the one wall the segment crosses; null for a reposition")
    reposition: bool = Field(description="a move inside the point's cell (no sign changes) that opens a later crossing")
    signs: str = Field(description="the stratum after the step")
    p_success: float = Field(description="the probability that the moved point lands in the planned cell (1 when "
                             "nothing is uncertain)")
    bound: float = Field(description="|p_success - the exact Gaussian mass of the cell| <= bound")

    model_config = ConfigDict(populate_by_name=True)


class PlanTargetState(BaseModel):
    kind: str
    label: str


class MotionPlan(BaseModel):
    n: int
    source: str = Field(description="the stratum of `points`")
    target: str = Field(description="the stratum the plan ends in")
    target_state: PlanTargetState | None = Field(description="the target state, when the target was given as one")
    length: int = Field(description="the number of wall crossings")
    minimal: bool = Field(description="`length` equals the combinatorial shortest length under the same movable points")
    shortest: int = Field(description="that combinatorial shortest length (/v1/transitions/shortest with `movable`)")
    steps: list[PlanStep]
    waypoints: list[list[list[float]]] = Field(description="the full configuration after each step")
    clearance: float = Field(description="the smallest relative clearance of any triple over the waypoints (the start's without steps)")
    start_clearance: float = Field(description="the same for the start configuration")
    distance: float = Field(description="the total distance moved, in table units")
    warnings: list[str]
    objective: str = Field(description="`shortest` or `robust`")
    p_success: float = Field(description="the product of the steps' `p_success`")
    p_start: float = Field(description="the probability that the observed start stratum is the true one (1 without noise)")
    p_start_method: str = Field(description="`exact` or `sampled` (classify's Monte-Carlo estimate)")
    p_start_interval: float = Field(description="half-width at 95 % of `p_start` when sampled")
    method: str = Field(description="how `p_success` is computed (`deterministic` when nothing is uncertain)")
    bound: float = Field(description="|p_success - the product of the exact cell masses| <= bound")
    model: str = Field(description="how to read the probabilities, in words")
