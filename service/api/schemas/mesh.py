"""Bodies of the mesh routes: distribution and distance."""

from __future__ import annotations

from pydantic import BaseModel, Field, model_validator

from .common import Normal, Point, Strict, StrictInt, same_dim

__all__ = ["MeshBody", "MeshRequest", "MeshDistribution", "MeshDistanceRequest", "MeshDistance"]


class MeshBody(Strict):
    vertices: list[Point] = Field(description="(N, 2) or (N, 3) vertex positions, 0-based indices")
    corners: list[StrictInt] = Field(min_length=4, max_length=4, description="the 4 corner vertex indices, in order: p1..p4")

    @model_validator(mode="after")
    def _dims(self):
        same_dim(self.vertices, "vertices")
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


class MeshDistanceRequest(Strict):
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
