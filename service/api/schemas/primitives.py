"""Bodies of /v1/mesh/apply and /v1/mesh/plans: the mesh body plus a primitive, or a target."""

from __future__ import annotations

from typing import Annotated, Any, Literal, Union

from pydantic import BaseModel, Field

from .common import Strict, StrictInt
from .mesh import FiniteFloat, MeshCorners, MeshDistribution, MeshFaces, MeshRequest, MeshVertices

__all__ = [
    "FoldPrimitive",
    "CornerFoldPrimitive",
    "FlipPrimitive",
    "PickPlacePrimitive",
    "PrimitiveBody",
    "PlacementNoise",
    "ApplyRequest",
    "ApplyAnswer",
    "TargetCounts",
    "TargetMesh",
    "TargetGoal",
    "MeshPlanRequest",
    "MeshPlanAnswer",
    "MeshPlanPictureRequest",
]

TablePoint = Annotated[list[FiniteFloat], Field(min_length=2, max_length=2, description="[x, y] in table coordinates (seen from above)")]
TableLine = Annotated[list[TablePoint], Field(min_length=2, max_length=2, description="two distinct points [[x1, y1], [x2, y2]]")]


class FoldPrimitive(Strict):
    type: Literal["fold"]
    line: TableLine = Field(description="the directed fold line: the part of the cloth left of it (seen from above) is turned over onto the rest")


class CornerFoldPrimitive(Strict):
    type: Literal["corner-fold"]
    corner: StrictInt = Field(description="the grasped corner, 1..4 (p1..p4: the corners in the order given)")
    to: TablePoint = Field(description="where the corner is laid; ideal model: the fold along the perpendicular bisector of corner -> to")


class FlipPrimitive(Strict):
    type: Literal["flip"]
    axis: TableLine = Field(description="the whole cloth is turned over this line")


class PickPlacePrimitive(Strict):
    type: Literal["pick-place"]
    vertex: StrictInt = Field(description="the grasped vertex (0-based); ideal model: a corner only (a corner fold)")
    to: TablePoint


PrimitiveBody = Annotated[
    Union[FoldPrimitive, CornerFoldPrimitive, FlipPrimitive, PickPlacePrimitive], Field(discriminator="type")
]


class PlacementNoise(Strict):
    sigma: Annotated[float, Field(gt=0, strict=True, allow_inf_nan=False)] | None = Field(
        default=None, description="standard deviation of the placement (vertices' units; default 0.001 x the cloth's diagonal)")
    samples: Annotated[int, Field(ge=1, le=2000, strict=True)] | None = Field(default=None, description="default 200")
    seed: Annotated[int, Field(ge=0, strict=True)] | None = Field(default=None, description="default 0")


Thickness = Annotated[float, Field(ge=0, strict=True, allow_inf_nan=False)]


class ApplyRequest(MeshRequest):
    primitive: PrimitiveBody
    model: Literal["ideal", "mujoco"] = Field(default="ideal", description="ideal: the geometric model (exact); mujoco: the cloth simulator (approximate; the [sim] extra)")
    thickness: Thickness | None = Field(default=None, description="ideal: one layer's thickness (default 0.005 x the cloth's diagonal)")
    rest_vertices: MeshVertices | None = Field(default=None, description="mujoco: the cloth's rest layout (natural edge lengths); default the pose as given")
    noise: PlacementNoise | None = Field(default=None, description="the placement noise of `nearby`, used when the prediction is degenerate")
    params: dict[str, Any] | None = Field(default=None, description="mujoco: simulator parameters (material, time step; see the docs)")


class ChangeItem(BaseModel):
    label: str
    before: int
    after: int
    change: int


class NearbyOutcome(BaseModel):
    corner_signs: str = Field(description="the 4 corners' signs d_123, d_124, d_134, d_234 in this outcome")
    p: float = Field(description="the share of the noisy placements that end here")
    interval: list[float] = Field(description="95 % Wilson interval of p")
    degenerate: bool
    counts: list[float] = Field(description="mean counts of these placements")
    histogram: list[float]
    distance: float = Field(description="from the mean counts to the input's counts")


class Nearby(BaseModel):
    method: Literal["sampled"]
    sigma: float
    samples: int
    seed: int
    labels: list[str]
    outcomes: list[NearbyOutcome] = Field(description="most likely first")
    counts: list[float] = Field(description="mean counts over all placements")
    histogram: list[float]
    degenerate: float = Field(description="share of the placements still degenerate")


class ApplyAnswer(BaseModel):
    model: Literal["ideal", "mujoco"]
    primitive: dict[str, Any] = Field(description="the primitive applied")
    vertices: list[list[float]] = Field(description="the new pose, in the input's frame and row format")
    distribution: MeshDistribution
    before: list[int] = Field(description="the input's counts, in `distribution.labels` order")
    changes: list[ChangeItem] = Field(description="per state: counts before and after")
    distance: float = Field(description="Euclidean distance between the two count vectors")
    degenerate: list[str] = Field(description="why the predicted corners are degenerate (empty when they are not)")
    warnings: list[str]
    nearby: Nearby | None = Field(description="degenerate ideal predictions: the distributions just off the point, under placement noise")
    details: dict[str, Any] = Field(description="the model's parameters: ideal: thickness, line; mujoco: approximate, settled, simulator (version, parameters)")
    moved: int | None = Field(default=None, description="ideal: vertices turned over")
    crease_edges: int | None = Field(default=None, description="ideal, with faces: edges straddling the fold line (the only ones whose length changes)")


class TargetCounts(Strict):
    counts: dict[Annotated[str, Field(max_length=64)], Annotated[int, Field(ge=0, strict=True)]] = Field(
        description="{state label: count} of `kind` at m = 5; absent labels count 0")


class TargetMesh(Strict):
    vertices: MeshVertices
    dim: Literal[2, 3, 4] | None = None
    corners: MeshCorners | None = Field(default=None, description="default: the start's corner indices")
    faces: MeshFaces | None = None


class TargetGoal(Strict):
    goal: Literal["half-fold", "quarter-fold", "diagonal-fold", "corner-fold"]


PlanPrimitiveType = Literal["fold", "corner-fold", "flip", "pick-place"]


class MeshPlanRequest(MeshRequest):
    target: TargetCounts | TargetMesh | TargetGoal
    max_steps: Annotated[int, Field(ge=1, le=6, strict=True)] = 3
    primitives: Annotated[list[PlanPrimitiveType], Field(min_length=1, max_length=4)] | None = Field(
        default=None, description="the primitive types a plan may use (default fold, corner-fold, flip)")
    distance_tolerance: Thickness = Field(default=0.0, description="reached: the final distance is at most this")
    beam: Annotated[int, Field(ge=1, le=8, strict=True)] | None = Field(default=None, description="poses kept per depth (default 2)")
    model: Literal["ideal"] = "ideal"
    thickness: Thickness | None = None


class MeshPlanStep(BaseModel):
    primitive: dict[str, Any]
    vertices: list[list[float]]
    distribution: MeshDistribution
    distance: float = Field(description="to the target after this step")


class MeshPlanAnswer(BaseModel):
    kind: str
    m: int
    start: MeshDistribution
    start_distance: float
    target: dict[str, Any]
    steps: list[MeshPlanStep]
    distance: float
    reached: bool
    distance_tolerance: float
    search: dict[str, Any]
    warnings: list[str]


class MeshPlanPictureRequest(MeshPlanRequest):
    title: str | None = Field(default=None, max_length=200)
