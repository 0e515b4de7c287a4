"""Request and response bodies of the API (pydantic), strict at the edge.

Numbers are strict: a boolean or a string is never a number, NaN and infinity are refused, and
an integer coordinate must satisfy |x| <= 2**53 so that it is represented exactly. Every list of
points has rows of one length (2 or 3). Counts beyond the documented limits are 413, checked by
the operations (``service.ops.Limits``), not here, so that they are not reported as 422.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, model_validator

__all__ = [
    "Coord",
    "Point",
    "ClassifyRequest",
    "ClassifyResult",
    "ClassifyBatch",
    "Stratum",
    "Neighbors",
    "TransitionRequest",
    "Transition",
    "StatesList",
    "StateGraph",
    "MeshRequest",
    "MeshDistribution",
    "MeshDistanceRequest",
    "MeshDistance",
    "Meta",
    "Live",
    "Ready",
]

_EXACT_INT = 2**53


def _coord(v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ValueError("a coordinate is a number (not a boolean or a string)")
    if isinstance(v, int):
        if abs(v) > _EXACT_INT:
            raise ValueError("an integer coordinate must have |x| <= 2**53 to be represented exactly")
        return float(v)
    if not math.isfinite(v):
        raise ValueError("a coordinate must be finite (no NaN or infinity)")
    return v


def _strict_int(v: Any) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise ValueError("an integer is required (not a boolean, float or string)")
    return v


Coord = Annotated[float, BeforeValidator(_coord)]
StrictInt = Annotated[int, BeforeValidator(_strict_int)]
Point = Annotated[list[Coord], Field(min_length=2, max_length=3, description="[x, y] or [x, y, z]")]
Signs = Annotated[
    str, Field(max_length=1140, description="a sign vector: `+`/`-` in the paper's triple order (n <= 20)")
]
Normal = Annotated[
    list[Coord],
    Field(min_length=3, max_length=3, description="normal of the projection plane (3D input; default [0, 0, 1]: the table seen from above)"),
]
Tolerance = Annotated[
    float,
    BeforeValidator(_coord),
    Field(ge=0, description="triples with a point within this distance of the line through the other two count as degenerate"),
]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


def _same_dim(points: list[list[float]], where: str) -> None:
    dims = {len(p) for p in points}
    if len(dims) > 1:
        raise ValueError(f"{where}: every point must have the same number of coordinates (2 or 3); got {sorted(dims)}")


class ClassifyRequest(_Strict):
    """One configuration (`points`) or a batch (`configurations`); points are p1..pn in order."""

    points: list[Point] | None = Field(default=None, description="the configuration p1..pn")
    configurations: list[list[Point]] | None = Field(default=None, description="a batch of configurations")
    tolerance: Tolerance = 0.0
    normal: Normal | None = None

    @model_validator(mode="after")
    def _one(self):
        if (self.points is None) == (self.configurations is None):
            raise ValueError("give exactly one of 'points' and 'configurations'")
        if self.points is not None:
            _same_dim(self.points, "points")
        for i, c in enumerate(self.configurations or []):
            _same_dim(c, f"configurations[{i}]")
        return self


class Stratum(BaseModel):
    n: int
    signs: str
    minus_count: int = Field(description="Hamming distance from sigma*, the all-`+` stratum")
    degree: int = Field(description="number of adjacent strata")
    internal: bool = Field(description="some point lies inside the triangle of three others")
    witness: list[list[int]] = Field(description="an integer configuration realising exactly these signs")
    states: dict[str, str] = Field(description="kind -> label of the state containing the stratum")


class ClassifyResult(BaseModel):
    n: int
    signs: str = Field(description="exact signs; `0` marks an exactly collinear triple")
    degenerate: list[list[int]] = Field(description="triples (1-based) on a wall or within tolerance of one")
    stored: bool = Field(description="whether the store holds strata of this n")
    stratum: Stratum | None = Field(description="the stratum, when no triple is degenerate and n is stored")
    consistent: list[str] = Field(description="stored strata agreeing with every non-degenerate sign (capped)")
    consistent_count: int
    states: dict[str, str] = Field(description="kind -> state label, where every consistent stratum agrees")
    valid: bool | None = Field(description="the signs pass every 4- and 5-point relation (n <= 12)")
    note: str | None


class ClassifyBatch(BaseModel):
    results: list[ClassifyResult]


class NeighborItem(BaseModel):
    signs: str
    triple: list[int] = Field(description="the crossed wall: d_ijk changes sign (1-based, i<j<k)")
    alignment: str = Field(description="`i-j-k`: on the wall p_j lies between p_i and p_k (appendix A)")
    witness: list[list[int]] = Field(description="exactly this triple collinear, every other sign as in both strata")


class Neighbors(BaseModel):
    signs: str
    neighbors: list[NeighborItem]


class SourceSpec(_Strict):
    """A stratum by its signs, or a configuration (which must not lie on a wall)."""

    signs: Signs | None = None
    points: list[Point] | None = None
    normal: Normal | None = None

    @model_validator(mode="after")
    def _one(self):
        if (self.signs is None) == (self.points is None):
            raise ValueError("give exactly one of 'signs' and 'points'")
        if self.points is not None:
            _same_dim(self.points, "points")
        return self


class TargetSpec(_Strict):
    """A stratum (`signs`), a configuration (`points`), or a state (`state` label and `kind`)."""

    signs: Signs | None = None
    points: list[Point] | None = None
    normal: Normal | None = None
    state: Signs | None = Field(default=None, description="a state label: the nearest member is the target")
    kind: str | None = Field(default=None, max_length=64, description="the state's kind (default: `over`, else `sn`)")

    @model_validator(mode="after")
    def _one(self):
        given = [x is not None for x in (self.signs, self.points, self.state)]
        if sum(given) != 1:
            raise ValueError("give exactly one of 'signs', 'points' and 'state'")
        if self.kind is not None and self.state is None:
            raise ValueError("'kind' goes with 'state'")
        if self.points is not None:
            _same_dim(self.points, "points")
        return self


class StateRef(_Strict):
    label: Signs
    kind: str | None = Field(default=None, max_length=64, description="default: `over`, else `sn`")


class TransitionRequest(_Strict):
    source: SourceSpec
    target: TargetSpec
    over: str = Field(default="strata", max_length=64, description="`strata`, or a state kind to search its quotient graph")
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
    from_: str = Field(alias="from", description="the stratum left (over a state kind: a member of the previous state)")
    to: str = Field(description="the stratum entered")

    model_config = ConfigDict(populate_by_name=True)


class PathStep(BaseModel):
    signs: str = Field(description="the stratum (or state label) reached")
    crossed: Crossing | None = Field(description="the wall crossed to reach it; null for the start")


class TargetState(BaseModel):
    kind: str
    label: str


class Transition(BaseModel):
    n: int
    over: str
    source: str = Field(description="the source stratum (over a state kind: its state's label)")
    target: str = Field(description="where the path ends: the target stratum, the nearest member of the target state, or over a kind the target state")
    target_state: TargetState | None = Field(description="the target state, when the target was given as one")
    length: int
    path: list[PathStep]


class StateItem(BaseModel):
    label: str
    size: int = Field(description="number of strata in the state")
    internal: bool
    self_loop: bool = Field(description="two adjacent strata share this state")
    degree: int = Field(description="adjacent states, self excluded")


class StatesList(BaseModel):
    n: int
    kind: str
    description: str
    count: int
    states: list[StateItem]


class StateGraph(BaseModel):
    """networkx node-link JSON (``links``); node ids are state labels."""

    model_config = ConfigDict(extra="allow")

    directed: bool
    multigraph: bool
    graph: dict[str, Any]
    nodes: list[dict[str, Any]]
    links: list[dict[str, Any]]


class MeshBody(_Strict):
    vertices: list[Point] = Field(description="(N, 2) or (N, 3) vertex positions, 0-based indices")
    corners: list[StrictInt] = Field(min_length=4, max_length=4, description="the 4 corner vertex indices, in order: p1..p4")

    @model_validator(mode="after")
    def _dims(self):
        _same_dim(self.vertices, "vertices")
        return self


class MeshRequest(MeshBody):
    kind: str = Field(default="sn", max_length=64, description="a state kind of n = 5: sn, sigma, cyclic, gamma_mn_4, gamma_nm_4")
    m: StrictInt = Field(default=5, description="subset size: the 4 corners and one vertex (only 5)")
    normal: Normal | None = None


class MeshDistribution(BaseModel):
    kind: str
    m: int
    n_vertices: int
    binned: int = Field(description="vertices given a zone")
    labels: list[str] = Field(description="every state of the kind, ascending")
    counts: list[int]
    histogram: list[float] = Field(description="counts / binned (zeros when nothing is binned)")
    zones: list[str | None] = Field(description="per vertex: its state label; null for corners and wall vertices")
    on_wall: list[int] = Field(description="vertices with a zero sign (collinear with two corners)")


class MeshDistanceRequest(_Strict):
    meshes: list[MeshBody] = Field(min_length=1)
    kind: str = Field(default="sn", max_length=64)
    m: StrictInt = 5
    normal: Normal | None = None


class MeshDistance(BaseModel):
    kind: str
    m: int
    labels: list[str]
    histograms: list[list[float]]
    binned: list[int]
    on_wall: list[int]
    distances: list[list[float]] = Field(description="Euclidean distances between the histograms")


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
