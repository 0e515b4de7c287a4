"""Request and response bodies of the API (pydantic), strict at the edge.

Numbers are strict: a boolean or a string is never a number, NaN and infinity are refused, and
an integer coordinate must satisfy |x| <= 2**53 so that it is represented exactly. Every list of
points has rows of one length (2 or 3). Counts beyond the documented limits are 413, checked by
the operations (``service.ops.Limits``), not here, so that they are not reported as 422.
"""

from __future__ import annotations

import math
from typing import Annotated, Any

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field

__all__ = ["Coord", "StrictInt", "Point", "Signs", "Normal", "Tolerance", "Strict", "same_dim"]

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


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


def same_dim(points: list[list[float]], where: str) -> None:
    dims = {len(p) for p in points}
    if len(dims) > 1:
        raise ValueError(f"{where}: every point must have the same number of coordinates (2 or 3); got {sorted(dims)}")
