"""Bodies of the motion-plan route (and of the plan picture, which takes the same request)."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field, model_validator

from .common import Coord, InPlane, Row, Signs, Strict, StrictInt, check_rows

__all__ = ["PlanTarget", "PlanRequest", "PlanCrossing", "PlanStep", "PlanTargetState", "MotionPlan"]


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
