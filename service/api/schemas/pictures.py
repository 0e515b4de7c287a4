"""Bodies of the picture routes: the mesh bodies, plus what only a picture needs."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

from ...ops.pictures import MAX_NAME, MAX_PICTURE_MESHES, MAX_TITLE
from .mesh import MeshDistanceRequest, MeshRequest, MeshVertices

__all__ = ["ZonesPictureRequest", "DistancesPictureRequest"]


class ZonesPictureRequest(MeshRequest):
    rest_vertices: MeshVertices | None = Field(
        default=None, description="the cloth's rest layout (same rows as `vertices`): the picture is drawn on it when given"
    )
    title: str | None = Field(default=None, max_length=MAX_TITLE)


class DistancesPictureRequest(MeshDistanceRequest):
    names: list[Annotated[str, Field(max_length=MAX_NAME)]] | None = Field(
        default=None, max_length=MAX_PICTURE_MESHES,
        description=f"one name per mesh for the axes, at most {MAX_NAME} characters each (default mesh 0, mesh 1, ...)",
    )
