"""Manipulation primitives on a cloth mesh in the ideal model: fold, corner fold, flip, pick-place.

Section 5 of the paper reads a task as a sequence of manipulation primitives that change the
cloth's state. This module predicts a primitive's effect geometrically, on the pose alone, in
*table coordinates* (u, v) seen from above plus a height h along the up axis:

- **fold** along a directed line a -> b: every vertex strictly left of the line (seen from above,
  d(a, b, p) > 0, an exact sign) is reflected across the line in the table plane. The moved part
  is turned over, so its layer order reverses (h -> top - h), and it rests as one rigid flap one
  ``thickness`` above the highest cloth it lands on (on the table, at the cloth's lowest height,
  when nothing is beneath it). Vertices on the line stay: they are the crease.
- **corner-fold** of corner c to ``to``: the fold along the perpendicular bisector of the corner's
  position and ``to``, directed so that the corner is on its left: the corner lands exactly on
  ``to``.
- **flip** over an axis: the whole cloth is reflected across the line and turned over.
- **pick-place** of a vertex: for a corner, the corner fold; any other grasped vertex drags the
  cloth in a way only a physical model can tell (``model: mujoco``), so the ideal model refuses it.

On a flat cloth each is an isometry: the moved part undergoes a reflection of the plane and a
reflection plus translation of the height, so every edge with both ends on one side of the line
keeps its length to float rounding; only the edges that straddle the line (the crease) change.

A pose is *degenerate* for the 4-corner configuration when a corner lands on another corner or
on the line through two others (a half fold lays p1 on p2; a diagonal fold p1 on p3): the state
of every vertex is then on a wall, and an arbitrarily small error of placement decides which
stratum the real cloth ends in. :func:`degeneracies` names these; :func:`perturbed_lines` draws
the placements of the same primitive under a small Gaussian noise, whose distributions say what
the prediction is just off the degenerate point.

>>> xy = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 1.0], [0.5, 0.5]])
>>> p = parse_primitive({"type": "fold", "line": [[1, 0], [1, 1]]})  # x < 1 is left of it
>>> out = apply_ideal(np.c_[xy, np.zeros(5)], p, [0, 1, 2, 3], thickness=0.01)
>>> out.local[:, :2].tolist(), out.moved.tolist()
([[2.0, 0.0], [2.0, 0.0], [2.0, 1.0], [2.0, 1.0], [1.5, 0.5]], [True, False, False, True, True])
>>> out.local[:, 2].tolist()
[0.01, 0.0, 0.0, 0.01, 0.01]
>>> [r for r in degeneracies(out.local[[0, 1, 2, 3], :2], 1e-9)]
['p1 lands on p2', 'p3 lands on p4']
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

from ..errors import InvalidInput
from ..geometry.frames import column_span
from ..geometry.orientation import near_walls
from .distribution import orient

__all__ = [
    "PRIMITIVE_TYPES",
    "TABLE_MARGIN",
    "DEFAULT_THICKNESS",
    "Primitive",
    "Outcome",
    "parse_primitive",
    "directed_line",
    "bisector",
    "left_of",
    "reflect",
    "fold_points",
    "apply_ideal",
    "check_on_table",
    "degeneracies",
    "crease_edges",
    "edge_lengths",
    "perturbed_lines",
]

#: the primitive types, as the ``type`` of a primitive on the wire
PRIMITIVE_TYPES = ("fold", "corner-fold", "flip", "pick-place")
#: the table reaches this many cloth diagonals beyond the cloth's bounding box (where ``to`` may be)
TABLE_MARGIN = 1.0
#: the default thickness of one layer, relative to the diagonal of the cloth's bounding box
DEFAULT_THICKNESS = 0.005


@dataclass(frozen=True)
class Primitive:
    """One primitive. ``line`` is the fold line or the flip axis (2, 2); ``corner`` is 1..4;
    ``vertex`` a 0-based vertex index; ``to`` the table point (2,) a grasped point is laid at."""

    type: str
    line: np.ndarray | None = None
    corner: int | None = None
    vertex: int | None = None
    to: np.ndarray | None = None

    def as_dict(self) -> dict:
        """The primitive as the API writes it."""
        out: dict = {"type": self.type}
        if self.type == "fold":
            out["line"] = self.line.tolist()
        elif self.type == "flip":
            out["axis"] = self.line.tolist()
        elif self.type == "corner-fold":
            out.update(corner=int(self.corner), to=self.to.tolist())
        else:
            out.update(vertex=int(self.vertex), to=self.to.tolist())
        return out


@dataclass
class Outcome:
    """What the ideal model predicts: the new pose ``local`` (N, 3) as (u, v, h), the vertices
    that were turned over (``moved``), the directed line used, and ``warnings``."""

    local: np.ndarray
    moved: np.ndarray
    line: np.ndarray
    grasped: int | None = None
    warnings: list[str] = field(default_factory=list)


def _point(value, where: str) -> np.ndarray:
    try:
        p = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInput(f"{where} must be a point [x, y]; got {value!r}") from None
    if p.shape != (2,) or not np.isfinite(p).all():
        raise InvalidInput(f"{where} must be a point [x, y] of finite numbers; got {value!r}")
    return p


def _line(value, where: str) -> np.ndarray:
    if not isinstance(value, (list, tuple, np.ndarray)) or len(value) != 2:
        raise InvalidInput(f"{where} must be two points [[x1, y1], [x2, y2]]; got {value!r}")
    line = np.stack([_point(value[0], f"{where}[0]"), _point(value[1], f"{where}[1]")])
    if (line[0] == line[1]).all():
        raise InvalidInput(
            f"{where} is two equal points {line[0].tolist()}: a line needs two distinct points [[x1, y1], [x2, y2]]"
        )
    return line


def _integer(value, where: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise InvalidInput(f"{where} must be an integer; got {value!r}")
    return int(value)


_FIELDS = {"fold": ("line",), "corner-fold": ("corner", "to"), "flip": ("axis",), "pick-place": ("vertex", "to")}


def parse_primitive(spec) -> Primitive:
    """A :class:`Primitive` from its wire form, or InvalidInput saying what to change.

    >>> parse_primitive({"type": "corner-fold", "corner": 1, "to": [0.1, 0.2]}).as_dict()
    {'type': 'corner-fold', 'corner': 1, 'to': [0.1, 0.2]}
    """
    if isinstance(spec, Primitive):
        return spec
    if not isinstance(spec, Mapping):
        raise InvalidInput(f"a primitive is an object with a `type`; got {spec!r}")
    kind = spec.get("type")
    if kind not in _FIELDS:
        raise InvalidInput(f"primitive type must be one of {', '.join(PRIMITIVE_TYPES)}; got {kind!r}")
    missing = [f for f in _FIELDS[kind] if spec.get(f) is None]
    if missing:
        raise InvalidInput(f"a {kind} primitive needs {' and '.join(map(repr, missing))}")
    extra = sorted(set(spec) - set(_FIELDS[kind]) - {"type"})
    if extra:
        raise InvalidInput(f"a {kind} primitive takes {', '.join(map(repr, _FIELDS[kind]))}; not {', '.join(map(repr, extra))}")
    if kind == "fold":
        return Primitive(kind, line=_line(spec["line"], "fold line"))
    if kind == "flip":
        return Primitive(kind, line=_line(spec["axis"], "flip axis"))
    to = _point(spec["to"], "to")
    if kind == "corner-fold":
        corner = _integer(spec["corner"], "corner")
        if not 1 <= corner <= 4:
            raise InvalidInput(f"corner is 1, 2, 3 or 4 (p1..p4, the corners in the order given); got {corner}")
        return Primitive(kind, corner=corner, to=to)
    return Primitive(kind, vertex=_integer(spec["vertex"], "vertex"), to=to)


def bisector(start: np.ndarray, to: np.ndarray) -> np.ndarray:
    """(..., 2, 2) the perpendicular bisector of ``start`` -> ``to`` ((..., 2) each), directed so
    that ``start`` lies on its left: the fold along it lays ``start`` on ``to``.

    >>> bisector(np.array([0.0, 0.0]), np.array([2.0, 0.0])).tolist()
    [[1.0, 0.0], [1.0, 2.0]]
    """
    mid = (start + to) * 0.5
    u = to - start
    d = np.stack([-u[..., 1], u[..., 0]], axis=-1)
    return np.stack([mid, mid + d], axis=-2)


def left_of(xy: np.ndarray, line: np.ndarray) -> np.ndarray:
    """Exact signs (int8) of d(a, b, p) for points (..., N, 2) and lines (..., 2, 2): +1 left of a -> b."""
    a, b = line[..., 0, :], line[..., 1, :]
    s, _ = orient(a[..., None, 0], a[..., None, 1], b[..., None, 0], b[..., None, 1], xy[..., 0], xy[..., 1])
    return s


def reflect(xy: np.ndarray, line: np.ndarray) -> np.ndarray:
    """Points (..., N, 2) reflected across lines (..., 2, 2), elementwise (the same float
    operations for one pose or a stack of them)."""
    ax, ay = line[..., 0, 0, None], line[..., 0, 1, None]
    dx, dy = line[..., 1, 0, None] - ax, line[..., 1, 1, None] - ay
    px, py = xy[..., 0] - ax, xy[..., 1] - ay
    t = (px * dx + py * dy) / (dx * dx + dy * dy)
    return np.stack([2.0 * (ax + t * dx) - xy[..., 0], 2.0 * (ay + t * dy) - xy[..., 1]], axis=-1)


def fold_points(xy: np.ndarray, lines: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(new points, moved): points (N, 2) folded along lines (..., 2, 2) -> (..., N, 2), (..., N)."""
    moved = left_of(xy, lines) > 0
    out = np.where(moved[..., None], reflect(xy, lines), xy)
    return out, moved


def directed_line(prim: Primitive, xy: np.ndarray, corners) -> tuple[np.ndarray, int | None]:
    """(the directed line (2, 2), the grasped vertex or None) of a primitive on points (N, 2)."""
    if prim.type in ("fold", "flip"):
        return prim.line, None
    corners = [int(c) for c in corners]
    if prim.type == "corner-fold":
        grasped = corners[prim.corner - 1]
        where = f"corner p{prim.corner} (vertex {grasped})"
    else:
        grasped = prim.vertex
        if not 0 <= grasped < xy.shape[0]:
            raise InvalidInput(f"vertex must be a vertex index in 0..{xy.shape[0] - 1} (0-based); got {grasped}")
        if grasped not in corners:
            raise InvalidInput(
                f"pick-place of vertex {grasped}, which is not a corner, needs a physical model: send "
                "\"model\": \"mujoco\" (pip install 'clothstrata[sim]'). The ideal model carries only a corner "
                f"(vertices {corners}): that is a corner fold"
            )
        where = f"vertex {grasped} (corner p{corners.index(grasped) + 1})"
    start = xy[grasped]
    if (start == prim.to).all():
        raise InvalidInput(f"`to` {prim.to.tolist()} is where {where} already lies: nothing to fold; give another point")
    return bisector(start, prim.to), grasped


def check_on_table(to: np.ndarray, xy: np.ndarray) -> None:
    """InvalidInput unless ``to`` lies on the table: within :data:`TABLE_MARGIN` diagonals of the
    cloth's bounding box."""
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    diag = float(np.hypot(*(hi - lo)))
    off = float(np.hypot(*np.maximum(np.maximum(lo - to, to - hi), 0.0)))
    if off > TABLE_MARGIN * diag:
        raise InvalidInput(
            f"`to` {to.tolist()} is {off:.4g} off the cloth's bounding box [{lo.tolist()}, {hi.tolist()}]; it must lie on "
            f"the table, within {TABLE_MARGIN * diag:.4g} (one cloth diagonal) of it"
        )


def _landing_height(xy_landed: np.ndarray, xy_rest: np.ndarray, h_rest: np.ndarray, cell: float) -> float | None:
    """The highest ``h_rest`` among the points of ``xy_rest`` within about ``cell`` of a landed
    point (a grid of that cell size, neighbouring cells included); None when none is."""
    if xy_rest.shape[0] == 0 or not cell > 0:
        return None
    origin = np.minimum(xy_landed.min(axis=0), xy_rest.min(axis=0))
    landed = np.floor((xy_landed - origin) / cell).astype(np.int64)
    rest = np.floor((xy_rest - origin) / cell).astype(np.int64)
    width = int(max(landed[:, 0].max(), rest[:, 0].max())) + 3
    occupied = np.unique((landed[:, 0] + 1) * width + landed[:, 1] + 1)
    near = np.unique((occupied[:, None] + np.array([dx * width + dy for dx in (-1, 0, 1) for dy in (-1, 0, 1)])).ravel())
    keys = (rest[:, 0] + 1) * width + rest[:, 1] + 1
    under = np.isin(keys, near)
    return float(h_rest[under].max()) if under.any() else None


def apply_ideal(local: np.ndarray, prim: Primitive, corners, thickness: float) -> Outcome:
    """The ideal model of one primitive on a pose ``local`` (N, 3) = (u, v, h) (see the module)."""
    local = np.asarray(local, dtype=np.float64)
    xy, h = local[:, :2], local[:, 2]
    if not (np.isfinite(thickness) and thickness >= 0):
        raise InvalidInput(f"thickness must be a finite number >= 0; got {thickness!r}")
    if prim.to is not None:
        check_on_table(prim.to, xy)
    line, grasped = directed_line(prim, xy, corners)
    floor, top = float(h.min()), float(h.max())
    if prim.type == "flip":
        out = np.empty_like(local)
        out[:, :2] = reflect(xy, line)
        out[:, 2] = floor + (top - h)
        return Outcome(out, np.ones(xy.shape[0], dtype=bool), line, None)
    new_xy, moved = fold_points(xy, line)
    warnings = []
    out = local.copy()
    if not moved.any():
        warnings.append("the fold line misses the cloth: no vertex lies left of it, so nothing moved")
        return Outcome(out, moved, line, grasped, warnings)
    if moved.all():
        warnings.append("the whole cloth lies left of the fold line: it was turned over as a whole (a flip)")
    out[moved, :2] = new_xy[moved]
    hm = h[moved]
    span = column_span(xy)
    cell = 2.0 * float(np.sqrt(max(span[0] * span[1], 1e-300) / xy.shape[0])) if xy.shape[0] else 0.0
    beneath = _landing_height(new_xy[moved], xy[~moved], h[~moved], cell)
    base = floor if beneath is None else beneath + thickness
    out[moved, 2] = base + (float(hm.max()) - hm)
    return Outcome(out, moved, line, grasped, warnings)


def degeneracies(corner_xy: np.ndarray, atol: float) -> list[str]:
    """Why a 4-corner configuration (4, 2) is degenerate: a corner within ``atol`` of another, or
    of the line through two others (a wall); empty when it is not."""
    out, close = [], set()
    for i in range(4):
        for j in range(i + 1, 4):
            if float(np.hypot(*(corner_xy[i] - corner_xy[j]))) <= atol:
                out.append(f"p{i + 1} lands on p{j + 1}")
                close.add((i, j))
    near = near_walls(corner_xy, atol)
    for (i, j, k), flag in zip(((0, 1, 2), (0, 1, 3), (0, 2, 3), (1, 2, 3)), near.tolist()):
        if flag and not {(i, j), (i, k), (j, k)} & close:
            # name the point between the other two: the one off the triple's longest side
            sides = [((x, y), float(np.hypot(*(corner_xy[x] - corner_xy[y])))) for x, y in ((i, j), (i, k), (j, k))]
            (x, y), _ = max(sides, key=lambda t: t[1])
            z = ({i, j, k} - {x, y}).pop()
            out.append(f"p{z + 1} lies on the line through p{x + 1} and p{y + 1} (a wall)")
    return out


def edge_lengths(points: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(edges (E, 2) with i < j, their lengths (E,)) of a triangle mesh."""
    f = np.asarray(faces, dtype=np.int64)
    e = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    e = np.unique(np.sort(e, axis=1), axis=0)
    return e, np.linalg.norm(points[e[:, 0]] - points[e[:, 1]], axis=1)


def crease_edges(faces: np.ndarray, moved: np.ndarray) -> np.ndarray:
    """(E', 2), i < j: the edges with one end turned over and the other not (they straddle the line)."""
    f = np.asarray(faces, dtype=np.int64)
    a, b = f.ravel(), np.roll(f, -1, axis=1).ravel()
    cut = moved[a] != moved[b]
    lo, hi = np.minimum(a[cut], b[cut]), np.maximum(a[cut], b[cut])
    keys = np.unique(lo * moved.size + hi)
    return np.stack([keys // moved.size, keys % moved.size], axis=1)


def perturbed_lines(prim: Primitive, xy: np.ndarray, corners, sigma: float, samples: int, seed: int) -> np.ndarray:
    """(samples, 2, 2): the directed lines of the primitive under a placement noise: each end of
    a fold line or flip axis, or the point ``to`` of a grasp, moved by an isotropic Gaussian of
    standard deviation ``sigma`` (in the coordinates' units), from a seeded generator."""
    rng = np.random.default_rng(seed)
    if prim.type in ("fold", "flip"):
        lines = prim.line[None] + rng.normal(0.0, sigma, size=(samples, 2, 2))
        same = (lines[:, 0] == lines[:, 1]).all(axis=1)
        lines[same] = prim.line  # measure zero; keep every line a line
        return lines
    _, grasped = directed_line(prim, xy, corners)
    to = prim.to[None] + rng.normal(0.0, sigma, size=(samples, 2))
    start = np.broadcast_to(xy[grasped], to.shape)
    same = (to == start).all(axis=1)
    to[same] = prim.to
    return bisector(start, to)
