"""Bodies of the picture routes: the mesh bodies, plus what only a picture needs."""

from __future__ import annotations

from pydantic import Field

from .mesh import MeshDistanceRequest, MeshRequest, MeshVertices

__all__ = ["ZonesPictureRequest", "DistancesPictureRequest"]


class ZonesPictureRequest(MeshRequest):
    rest_vertices: MeshVertices | None = Field(
        default=None, description="the cloth's rest layout (same rows as `vertices`): the picture is drawn on it when given"
    )
    title: str | None = Field(default=None, max_length=200)


class DistancesPictureRequest(MeshDistanceRequest):
    names: list[str] | None = Field(default=None, description="one name per mesh for the axes (default mesh 0, mesh 1, ...)")
