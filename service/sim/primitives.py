"""The manipulation primitives as grasps and paths for the simulator.

A primitive is the dict of the API contract (see ``/v1/mesh/apply``); :func:`plan` turns it,
for a cloth in the simulation frame (table at z = 0, z up), into *stages*: which vertices are
grasped and the path segments they follow before they are released.

- ``{"type": "fold", "line": [[x1, y1], [x2, y2]]}``: the boundary vertices strictly left of
  the directed line, seen from above, are grasped and turned rigidly by 180 degrees about the
  line (raised so that they land on their mirror images a little more than one thickness above
  the highest vertex that stays: 1.5 flex radii above the table for a flat cloth), and are let
  go. The rest of the cloth follows them.
- ``{"type": "corner-fold", "corner": c, "to": [x, y]}``: ``pick-place`` of corner c (1..4).
- ``{"type": "pick-place", "vertex": v, "to": [x, y]}``: vertex v is carried on an arc (at
  least ``SimParams.lift_height`` high, and ``lift_ratio`` of the distance) to ``to``,
  lowered to 1.25 thicknesses above the highest vertex near ``to`` (at least 1.75 above the
  table), and let go.
- ``{"type": "flip", "axis": [[x1, y1], [x2, y2]]}``: every boundary vertex is grasped; the
  cloth is lifted clear of the table, turned by 180 degrees about the axis and laid down, so
  it lands mirrored across the axis with its layer order reversed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from service.core.errors import InvalidInput

from . import motions
from .mesh import boundary_vertices
from .params import SimParams

__all__ = ["Stage", "plan", "PRIMITIVE_TYPES"]

PRIMITIVE_TYPES = ("fold", "corner-fold", "flip", "pick-place")


@dataclass
class Stage:
    """Grasp ``vertices``, follow ``segments``, let go."""

    vertices: list[int]
    segments: list = field(default_factory=list)


def _point2(value, what: str) -> np.ndarray:
    try:
        p = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidInput(f"{what} must be a point [x, y]") from exc
    if p.shape != (2,) or not np.isfinite(p).all():
        raise InvalidInput(f"{what} must be a point [x, y] of two finite numbers")
    return p


def _line(value, what: str) -> tuple[np.ndarray, np.ndarray]:
    if not isinstance(value, (list, tuple, np.ndarray)) or len(value) != 2:
        raise InvalidInput(f"{what} must be two points [[x1, y1], [x2, y2]]")
    a, b = _point2(value[0], f"{what}[0]"), _point2(value[1], f"{what}[1]")
    if np.linalg.norm(b - a) == 0:
        raise InvalidInput(f"{what} must be two different points")
    return a, b


def _left(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    d = b - a
    cross = d[0] * (points[:, 1] - a[1]) - d[1] * (points[:, 0] - a[0])
    return cross > 1e-12 * float(np.linalg.norm(d)) * (1 + np.abs(points[:, :2]).max())


def _int(value, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InvalidInput(f"{what} must be an integer")
    return int(value)


def _spacing(pos: np.ndarray, faces: np.ndarray) -> float:
    """The median edge length of the first faces (a local length scale of the mesh)."""
    f = np.asarray(faces[:256])
    return float(np.median(np.linalg.norm(pos[f[:, 0]] - pos[f[:, 1]], axis=1)))


def _check_reach(pos: np.ndarray, to: np.ndarray) -> None:
    lo, hi = pos[:, :2].min(axis=0), pos[:, :2].max(axis=0)
    size = float(np.linalg.norm(hi - lo))
    outside = float(np.linalg.norm(np.maximum(lo - to, 0) + np.maximum(to - hi, 0)))
    if outside > size:
        raise InvalidInput(
            f"'to' lies {outside:.3g} m from the cloth, more than the cloth's size ({size:.3g} m);"
            " choose a point on or near the cloth")


def plan(positions: np.ndarray, faces: np.ndarray, corners, primitive: dict,
         params: SimParams) -> tuple[list[Stage], list[str]]:
    """The stages of ``primitive`` for a cloth at ``positions`` (simulation frame), and
    warnings (e.g. a fold line that misses the cloth)."""
    if not isinstance(primitive, dict):
        raise InvalidInput("primitive must be an object with a 'type'")
    kind = primitive.get("type")
    if kind not in PRIMITIVE_TYPES:
        raise InvalidInput(f"primitive type must be one of {', '.join(PRIMITIVE_TYPES)}, got {kind!r}")
    pos = np.asarray(positions, dtype=np.float64)
    radius = params.material.thickness / 2
    zmin = float(pos[:, 2].min())
    warnings: list[str] = []

    if kind in ("corner-fold", "pick-place"):
        if kind == "corner-fold":
            c = _int(primitive.get("corner"), "corner")
            if not 1 <= c <= 4:
                raise InvalidInput(f"corner must be 1, 2, 3 or 4 (p1..p4), got {c}")
            if corners is None:
                raise InvalidInput("a corner-fold needs the cloth's 4 corners")
            vertex = int(corners[c - 1])
        else:
            vertex = _int(primitive.get("vertex"), "vertex")
            if not 0 <= vertex < len(pos):
                raise InvalidInput(f"vertex must be a vertex index in 0..{len(pos) - 1}, got {vertex}")
        to = _point2(primitive.get("to"), "to")
        _check_reach(pos, to)
        start = pos[vertex]
        # laid one thickness and a bit above whatever lies near ``to`` (the table, or layers)
        near = np.linalg.norm(pos[:, :2] - to, axis=1) < max(4 * radius, _spacing(pos, faces))
        near[vertex] = False
        below = float(pos[near, 2].max()) if near.any() else radius
        goal = np.array([to[0], to[1], max(3.5 * radius, below + 2.5 * radius)])
        dist = float(np.linalg.norm(goal[:2] - start[:2]))
        height = max(params.lift_height, params.lift_ratio * dist)
        return [Stage([vertex], [motions.arc(goal[None, :], height, params.speed)])], warnings

    boundary = boundary_vertices(faces)
    if kind == "fold":
        a, b = _line(primitive.get("line"), "line")
        grasped = boundary[_left(pos[boundary], a, b)]
        if len(grasped) == 0:
            warnings.append("the fold line misses the cloth: no boundary vertex lies to its left,"
                            " so nothing was folded")
            return [], warnings
        if _left(pos, a, b).all():
            warnings.append("the whole cloth lies left of the fold line: it was turned over, not folded")
        # the hinge's height: each grasped vertex lands at 2 h - z, above what stays (by 2.5 radii)
        staying = np.ones(len(pos), dtype=bool)
        staying[grasped] = False
        staying &= ~_left(pos, a, b)
        top = float(pos[staying, 2].max()) if staying.any() else zmin
        h = max(zmin + 1.5 * radius, 0.5 * (top + 2.5 * radius + float(pos[grasped, 2].min())))
        axis_point = np.array([a[0], a[1], h])
        axis = np.array([b[0] - a[0], b[1] - a[1], 0.0])
        return [Stage(grasped.tolist(), [motions.rotate(axis_point, axis, math.pi, params.speed)])], warnings

    # flip
    a, b = _line(primitive.get("axis"), "axis")
    u = (b - a) / np.linalg.norm(b - a)
    rel = pos[:, :2] - a
    reach = float(np.abs(rel[:, 0] * u[1] - rel[:, 1] * u[0]).max())
    zg = pos[boundary, 2]
    centre = 0.5 * (float(zg.min()) + float(zg.max()))
    clear = reach + max(0.05, 4 * radius)
    axis_point = np.array([a[0], a[1], centre + clear])
    segments = [
        motions.translate(np.array([0.0, 0.0, clear]), params.speed),
        motions.rotate(axis_point, np.array([u[0], u[1], 0.0]), math.pi, params.speed),
        motions.translate(np.array([0.0, 0.0, -(clear - 0.5 * radius)]), params.speed),
    ]
    return [Stage(boundary.tolist(), segments)], warnings
