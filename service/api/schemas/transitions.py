"""Bodies of the shortest-transition route."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field, model_validator

from .common import KIND_PATTERN, InPlane, Kind, KindOut, Row, Signs, SignsOut, Strict, StrictInt, check_rows, exactly_one_of

__all__ = ["SourceSpec", "TargetSpec", "StateRef", "TransitionRequest", "Crossing", "PathStep", "TargetState", "Transition", "PlanLink"]


@exactly_one_of(SourceBySigns=("signs",), SourceByPoints=("points",))
class SourceSpec(InPlane):
    """A stratum by its signs, or a configuration (which must not lie on a wall)."""

    signs: Signs = None
    points: list[Row | None] = None

    @model_validator(mode="after")
    def _one(self):
        if (self.signs is None) == (self.points is None):
            raise ValueError("give exactly one of 'signs' and 'points'")
        if self.points is not None:
            check_rows(self.points, self.row_format, "points")
        return self


@exactly_one_of(TargetBySigns=("signs",), TargetByPoints=("points",), TargetByState=("state", "kind"))
class TargetSpec(InPlane):
    """A stratum (`signs`), a configuration (`points`), or a state (`state` label and `kind`)."""

    signs: Signs = None
    points: list[Row | None] = None
    state: Signs = Field(default=None, description="a state label: the nearest member is the target")
    kind: Kind = Field(default=None, description="the state's kind (default: `over`, else `sn`)")

    @model_validator(mode="after")
    def _one(self):
        given = [x is not None for x in (self.signs, self.points, self.state)]
        if sum(given) != 1:
            raise ValueError("give exactly one of 'signs', 'points' and 'state'")
        if self.kind is not None and self.state is None:
            raise ValueError("'kind' goes with 'state'")
        if self.points is not None:
            check_rows(self.points, self.row_format, "points")
        return self


class StateRef(Strict):
    label: Signs
    kind: Kind = Field(default=None, description="the state's kind (default: `over`, else `sn`)")


class TransitionRequest(Strict):
    source: SourceSpec
    target: TargetSpec
    over: str = Field(
        default="strata",
        max_length=64,
        description="`strata`, or a state kind to search its quotient graph",
        json_schema_extra={"pattern": "^strata$|" + KIND_PATTERN},
    )
    movable: list[StrictInt] | None = Field(
        default=None, max_length=64, description="points (1-based) allowed to move: every crossing's triple contains one"
    )
    avoid: list[Signs] | None = Field(
        default=None, max_length=1_000, description="strata (or, over a state kind, state labels) the path may not visit"
    )
    avoid_states: list[StateRef] | None = Field(
        default=None, max_length=1_000, description="states whose strata the path may not visit (over a kind: states of that kind)"
    )


class Crossing(BaseModel):
    triple: list[int]
    alignment: str
    movers: list[int] = Field(description="points of the triple allowed to move (any one of them can cross)")
    witness: list[list[int]]
    from_: SignsOut = Field(alias="from", description="the stratum left (over a state kind: a member of the previous state)")
    to: SignsOut = Field(description="the stratum entered")

    model_config = ConfigDict(populate_by_name=True)


class PathStep(BaseModel):
    signs: SignsOut = Field(description="the stratum (or state label) reached")
    crossed: Crossing | None = Field(description="the wall crossed to reach it; null for the start")


class TargetState(BaseModel):
    kind: KindOut
    label: str


class PlanLink(BaseModel):
    href: str
    method: str
    body: dict


class Transition(BaseModel):
    n: int
    over: str
    source: SignsOut = Field(description="the source stratum (over a state kind: its state's label)")
    target: SignsOut = Field(description="where the path ends: the target stratum, the nearest member of the target state, or over a kind the target state")
    target_state: TargetState | None = Field(description="the target state, when the target was given as one")
    length: int
    path: list[PathStep]
    plan: PlanLink | None = Field(
        default=None,
        description="when the source is given as points: the execute-ready request of POST /v1/plans/motion "
        "(`href`, `method`, `body`), whose answer says which point to move, from where to where, step by step",
    )
