"""Bodies of the mesh routes: distribution and distance.

Vertices are parsed as arrays: a nested ``[[x, y, z], ...]`` or a flat ``[x, y, z, x, y, z, ...]``
list (with ``dim``) of strict finite floats, validated by pydantic's core in one pass (no
per-coordinate Python validator), then handed to numpy. Row lengths are checked there.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, Field

from ...core.mesh.distribution import DEFAULT_TOLERANCE
from .common import InPlane, Kind, KindOut, Strict, StrictInt

__all__ = [
    "FiniteFloat",
    "MeshVertices",
    "MeshCorners",
    "MeshParams",
    "MeshBody",
    "MeshRequest",
    "MeshDistribution",
    "MeshDistanceRequest",
    "MeshDistance",
]

FiniteFloat = Annotated[float, Field(strict=True, allow_inf_nan=False)]
_Row = Annotated[list[FiniteFloat], Field(min_length=2, max_length=4)]
MeshVertices = Annotated[
    list[_Row] | list[FiniteFloat],
    Field(
        description="(N, 2) or (N, 3) vertex positions as rows ((N, 4) with `row_format` xyzw), or flat "
        "(then `dim` gives the row length); 0-based indices"
    ),
]
MeshCorners = Annotated[
    Annotated[list[StrictInt], Field(min_length=4, max_length=4)] | Literal["auto"],
    Field(
        description='the 4 corner vertex indices (0-based), in order: p1..p4; or "auto": the corners of the '
        "boundary loop of `faces`, in the loop's direction from the smallest index (see the README)"
    ),
]
MeshFaces = Annotated[
    list[Annotated[list[Annotated[int, Field(strict=True, ge=0, lt=2**31)]], Field(min_length=3, max_length=3)]],
    Field(description='(F, 3) triangles as vertex indices; needed by corners "auto"'),
]
MeshTolerance = Annotated[
    float,
    Field(
        ge=0,
        strict=True,
        allow_inf_nan=False,
        description=(
            "relative to the diagonal of the projected vertices' bounding box: a triple whose triangle "
            "has an altitude <= tolerance x diagonal is a wall (default 1e-5; 0 = exact signs only)"
        ),
    ),
]


class MeshParams(InPlane):
    kind: Kind = Field(default="sn", description="a state kind of n = m: sn, sigma, cyclic, gamma_mn_4, gamma_nm_4")
    m: StrictInt = Field(default=5, description="subset size: the 4 corners and m - 4 vertices (5, 6 or 7)")
    tolerance: MeshTolerance = DEFAULT_TOLERANCE
    method: Literal["auto", "exact", "sampled"] = Field(
        default="auto", description="m > 5: every subset (exact), or `samples` random ones; auto: exact within the budget (2,000,000 subsets)"
    )
    samples: StrictInt | None = Field(default=None, description="subsets drawn when sampling (default 100,000)")
    seed: StrictInt = Field(default=0, ge=0, description="seed of the sampling: the same seed draws the same subsets")


class MeshBody(Strict):
    vertices: MeshVertices
    dim: Literal[2, 3, 4] | None = Field(default=None, description="row length of a flat `vertices` list")
    corners: MeshCorners
    faces: MeshFaces | None = None


class MeshRequest(MeshParams, MeshBody):
    pass


class MeshDistribution(BaseModel):
    kind: KindOut
    m: int
    n_vertices: int
    corners: list[int] = Field(description="the corner indices used, p1..p4 (those found when `auto`)")
    method: Literal["exact", "sampled"]
    subsets: int = Field(description="how many subsets of m - 4 free vertices the mesh has (m = 5: the free vertices)")
    evaluated: int = Field(description="how many were looked at (all of them when exact)")
    binned: int = Field(description="subsets (m = 5: vertices) given a state")
    labels: list[str] = Field(description="every state of the kind, ascending")
    counts: list[int]
    histogram: list[float] = Field(description="counts / binned (zeros when nothing is binned)")
    zones: list[str | None] | None = Field(description="m = 5, per vertex: its state label; null for corners and wall vertices (null for m > 5)")
    on_wall: list[int] = Field(description="vertices on a wall with the corners (collinear with two), or within the tolerance of one")
    on_wall_count: int = Field(description="m = 5: len(on_wall); m > 5: evaluated subsets on a wall (not binned)")
    intervals: list[list[float]] | None = Field(default=None, description="sampled: a 95 % Wilson interval of each histogram entry")
    samples: int | None = None
    seed: int | None = None
    note: str | None = None
    tolerance: float = Field(description="the relative tolerance applied")
    tolerance_absolute: float = Field(description="the tolerance in the input's units (relative x bounding-box diagonal)")
    warnings: list[str] = Field(default_factory=list)


class MeshDistanceRequest(MeshParams):
    meshes: list[MeshBody] = Field(min_length=1)


class MeshDistance(BaseModel):
    kind: KindOut
    m: int
    labels: list[str]
    histograms: list[list[float]]
    binned: list[int]
    on_wall: list[int] = Field(description="per mesh: how many vertices (m > 5: subsets) were on a wall")
    methods: list[str]
    distances: list[list[float]] = Field(description="Euclidean distances between the histograms")
    tolerance: float
    warnings: list[str] = Field(default_factory=list)
    note: str | None = None
