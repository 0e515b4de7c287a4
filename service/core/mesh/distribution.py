"""The distribution of a cloth mesh's vertices over states (section 4, Figs 11-13).

With m = 5, every vertex that is not a corner forms a 5-point configuration with the cloth's
4 corners: the corners are p1..p4 in the order given and the vertex is p5. Its exact sign vector
names a stratum of Conf_5(R^2), whose state (of a chosen kind) is the vertex's *zone*. Vertices
on a wall (collinear with two corners, or within the tolerance of such a line; or all of them
when three corners are) get no zone and are listed apart. The counts per state, over every state
of the kind in ascending label order, and their normalisation give the mesh's distribution;
Euclidean distances between distributions compare poses (Fig 13). Subsets of m = 6 and 7 points
(the corners and 2 or 3 vertices) live in :mod:`service.core.mesh.subsets`.

The kernel evaluates the 4 corner-only determinants once and then, per vertex, only the 6 new
ones d_{i j 5} (i < j corners), on (6, N) arrays without gathering (N, 10, 2) copies: a float
evaluation whose sign is kept where Shewchuk's a-priori bound proves it, and the exact fallback
of :func:`service.core.geometry.orientation.orientation_signs` for the others.

**Tolerance** is relative to the cloth's size: a triple counts as a wall when the smallest
altitude of its triangle (the distance of one point from the line through the other two, the
rule of :func:`service.core.geometry.orientation.near_walls`) is at most ``tolerance`` times the diagonal
of the bounding box of the projected vertices. The default, :data:`DEFAULT_TOLERANCE` = 1e-5, is
7 micrometres on a 0.6 m x 0.4 m cloth: far above float noise and the rounding of a mesh file
written with 6 decimals, far below the spacing of any mesh a simulator produces. 0 means exact.

3D vertices are seen from above along the up axis (default z: drop z) or a normal, as
:mod:`service.core.geometry.frames` defines; an axis is an exact coordinate selection, another normal a
float rotation (signs are then exact for the projected floats). SoftGym rows of 4 need
``row_format="xyzw"``.

>>> project(np.array([[1.0, 2.0, 3.0]])).tolist()
[[1.0, 2.0]]
>>> project(np.array([[1.0, 2.0, 3.0]]), normal=(0, 0, -1)).tolist()  # seen from below: mirrored
[[1.0, -2.0]]
>>> vs = vertex_signs(np.array([[0, 0], [2, 0], [2, 2], [0, 2], [1, 1], [1, 0.5]]), [0, 1, 2, 3], 0.0)
>>> vs.corner_signs.tolist(), vs.signs.tolist(), vs.near.tolist()  # (1, 1) is on both diagonals
([1, 1, 1, 1], [[1, 0, -1, 1, 0, 1], [1, -1, -1, 1, 1, 1]], [True, False])
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..errors import InvalidInput
from ..geometry.frames import column_span, to_plane
from ..geometry.orientation import CCW_ERRBOUND_A, near_walls, orientation_signs
from ..strata.model import Stratification

__all__ = [
    "MeshDistribution",
    "VertexSigns",
    "project",
    "vertex_signs",
    "mesh_signs",
    "check_corners",
    "absolute_tolerance",
    "orient",
    "distribution",
    "distance_matrix",
    "zone_table",
    "bin_zones",
    "M",
    "DEFAULT_TOLERANCE",
    "CORNER_PAIRS",
]

#: the subset size of a per-vertex zone: the 4 corners and one vertex
M = 5
#: default tolerance of the mesh routes, relative to the bounding-box diagonal of the vertices
DEFAULT_TOLERANCE = 1e-5
#: the corner pairs (i, j) of the 6 triples (i, j, 5) in the paper's order (0-based)
CORNER_PAIRS = ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3))
_TINY = 2.0**-400
_VERTEX_BLOCK = 8192  # vertices per block of the kernel


def project(vertices, normal=None, up=None, row_format=None) -> np.ndarray:
    """(N, 2) table coordinates of (N, 2), (N, 3) or (with ``row_format="xyzw"``) (N, 4) vertices,
    seen from above along ``up`` (default ``"z"``) or ``normal``: :func:`service.core.geometry.frames.to_plane`."""
    v = to_plane(vertices, up, normal, row_format)
    if v.ndim != 2:
        raise InvalidInput(f"vertices must be rows (N, 2), (N, 3) or (N, 4); got shape {list(np.shape(vertices))}")
    return v


def absolute_tolerance(points: np.ndarray, tolerance: float) -> float:
    """``tolerance`` (relative) times the bounding-box diagonal of the (N, 2) points."""
    if not (isinstance(tolerance, (int, float)) and np.isfinite(tolerance) and tolerance >= 0):
        raise InvalidInput(f"tolerance must be a finite number >= 0; got {tolerance!r}")
    if tolerance == 0 or points.shape[0] == 0:
        return 0.0
    span = column_span(points)
    return float(tolerance * np.hypot(span[0], span[1]))


def orient(ax, ay, bx, by, cx, cy, atol: float = 0.0, bound: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(signs, near) of d(a, b, c) for broadcastable float arrays of coordinates.

    ``signs`` is exact (int8: +1, -1, 0); ``near`` marks exact zeros and, when ``atol`` > 0,
    triples whose triangle has an altitude <= ``atol`` (|det| <= atol * longest side).
    ``bound``, when given, is at least every triangle's longest side (a prefilter).
    """
    with np.errstate(over="ignore", invalid="ignore", under="ignore"):
        ux, uy, vx, vy = ax - cx, ay - cy, bx - cx, by - cy
        left = ux * vy
        right = uy * vx
        det = left - right
        detsum = np.abs(left) + np.abs(right)
        sure = (np.abs(det) > CCW_ERRBOUND_A * detsum) & (detsum > _TINY) & np.isfinite(detsum)
    signs = np.sign(det).astype(np.int8)
    if not sure.all():
        shape = det.shape
        full = [np.broadcast_to(x, shape) for x in (ax, ay, bx, by, cx, cy)]
        idx = np.nonzero(~sure)
        tri = np.stack([np.stack([full[0][idx], full[1][idx]], -1), np.stack([full[2][idx], full[3][idx]], -1),
                        np.stack([full[4][idx], full[5][idx]], -1)], axis=1)
        signs[idx] = orientation_signs(tri)[:, 0]
    near = signs == 0
    if atol > 0:
        # the longest side is at most the bounding box's diagonal when atol comes from it, so a
        # cheap bound on |det| picks the few candidates whose sides are then measured
        with np.errstate(over="ignore", invalid="ignore"):
            cand = np.abs(det) <= atol * bound if bound is not None else np.ones(det.shape, dtype=bool)
            if cand.any():
                idx = np.nonzero(cand)
                full = [np.broadcast_to(x, det.shape)[idx] for x in (ax, ay, bx, by, cx, cy)]
                pax, pay, pbx, pby, pcx, pcy = full
                longest2 = np.maximum(np.maximum((pax - pcx) ** 2 + (pay - pcy) ** 2, (pbx - pcx) ** 2 + (pby - pcy) ** 2),
                                      (pax - pbx) ** 2 + (pay - pby) ** 2)
                near[idx] |= det[idx] ** 2 <= (atol * atol) * longest2
    return signs, near


def check_corners(corners, n_vertices: int) -> np.ndarray:
    """The 4 corner indices as int64, or InvalidInput saying what is wrong (and if 1-based)."""
    c = np.asarray(corners)
    if c.shape != (4,) or c.dtype.kind not in "iu":
        raise InvalidInput("corners must be 4 vertex indices")
    bad = [int(x) for x in c if not 0 <= int(x) < n_vertices]
    if bad:
        hint = ""
        if int(c.min()) >= 1 and int(c.max()) == n_vertices:
            hint = f"; indices are 0-based and these look 1-based: did you mean {(c - 1).tolist()}?"
        raise InvalidInput(
            f"corner indices must be in 0..{n_vertices - 1} (0-based); got {', '.join(map(str, bad))}{hint}"
        )
    if len(set(c.tolist())) != 4:
        raise InvalidInput(f"the 4 corner indices must be distinct; got {c.tolist()}")
    return c.astype(np.int64)


@dataclass(frozen=True)
class VertexSigns:
    """The exact signs of every vertex against the 4 corners (the m = 5 configurations).

    - ``corners`` (4,) int64 and ``corner_signs`` (4,) int8: d_123, d_124, d_134, d_234;
      ``corner_near``: some corner triple is on a wall (or within tolerance): every subset is;
    - ``others`` (N',) int64: the non-corner vertices, ascending;
    - ``signs`` (N', 6) int8: d_{i j 5} for the corner pairs of :data:`CORNER_PAIRS`;
    - ``near`` (N',) bool: some of the 10 signs is 0 or within tolerance;
    - ``atol``: the absolute tolerance used.
    """

    corners: np.ndarray
    corner_signs: np.ndarray
    corner_near: bool
    others: np.ndarray
    signs: np.ndarray
    near: np.ndarray
    atol: float
    bound: float | None = None  # the points' bounding-box diagonal: no triangle has a longer side

    def codes(self) -> np.ndarray:
        """(N',) 10-bit codes of the 5-point sign vectors (meaningless where ``near``)."""
        corner = int(((self.corner_signs < 0).astype(np.int64) << np.arange(3, -1, -1)).sum())
        bits = np.packbits(self.signs < 0, axis=1).reshape(-1) >> 2  # the 6 signs, d_125 highest
        return (corner << 6) | bits.astype(np.int64)


def vertex_signs(points: np.ndarray, corners, atol: float = 0.0) -> VertexSigns:
    """:class:`VertexSigns` of (N, 2) float points; ``atol`` is an absolute tolerance."""
    p = np.asarray(points, dtype=np.float64)
    c = check_corners(corners, p.shape[0])
    cp = p[c]
    corner_signs = orientation_signs(cp)
    corner_near = bool((corner_signs == 0).any() or (atol > 0 and near_walls(cp, atol).any()))
    mask = np.ones(p.shape[0], dtype=bool)
    mask[c] = False
    others = np.nonzero(mask)[0]
    q = p[others]
    a = cp[[i for i, _ in CORNER_PAIRS]]  # (6, 2)
    b = cp[[j for _, j in CORNER_PAIRS]]
    span = column_span(p) if p.size else np.zeros(2)
    bound = float(np.hypot(span[0], span[1])) * (1 + 1e-9)
    s = np.empty((q.shape[0], 6), dtype=np.int8)
    near_v = np.empty(q.shape[0], dtype=bool)
    qx, qy = np.ascontiguousarray(q[:, 0]), np.ascontiguousarray(q[:, 1])
    ax, ay, bx, by = a[:, :1], a[:, 1:], b[:, :1], b[:, 1:]
    for lo in range(0, q.shape[0], _VERTEX_BLOCK):  # (6, block) temporaries stay in cache
        hi = lo + _VERTEX_BLOCK
        sb, nb = orient(ax, ay, bx, by, qx[None, lo:hi], qy[None, lo:hi], atol, bound)
        s[lo:hi] = sb.T
        near_v[lo:hi] = nb.any(axis=0)
    near_v |= corner_near
    return VertexSigns(c, corner_signs, corner_near, others.astype(np.int64), s, near_v, atol, bound)


def mesh_signs(points: np.ndarray, corners) -> tuple[np.ndarray, np.ndarray]:
    """(others, signs): the non-corner vertex indices and their (N-4, 10) exact sign vectors."""
    vs = vertex_signs(points, corners)
    signs = np.empty((vs.others.size, 10), dtype=np.int8)
    signs[:, :4] = vs.corner_signs
    signs[:, 4:] = vs.signs
    return vs.others, signs


@dataclass(frozen=True)
class MeshDistribution:
    """Zones and the state histogram of one mesh.

    - ``labels`` (K,) int64: every state label code of the kind for n = 5, ascending;
    - ``counts`` (K,) int64 and ``histogram`` (K,) float: vertices per state, and counts / binned
      (all zeros when no vertex could be binned);
    - ``zones`` (N,) int64: index into ``labels`` per vertex; -1 for corners and wall vertices;
    - ``on_wall`` (W,) int64: vertices on a wall (or within tolerance of one), ascending;
    - ``corner_signs`` (4,) int8 and ``corner_near``: the corners' own signs (see VertexSigns).
    """

    labels: np.ndarray
    counts: np.ndarray
    histogram: np.ndarray
    zones: np.ndarray
    on_wall: np.ndarray
    corner_signs: np.ndarray | None = None
    corner_near: bool = False

    @property
    def binned(self) -> int:
        return int(self.counts.sum())


_ZONE_TABLES: dict[tuple[int, str], tuple[Stratification, np.ndarray, np.ndarray]] = {}


def zone_table(strat: Stratification, kind: str) -> tuple[np.ndarray, np.ndarray]:
    """(labels, table): the kind's label codes (ascending) and, per code of n points, the index
    of its state in ``labels`` (-1 for a code that is no stratum). Cached per stratification.

    The table has 2**C(n,3) entries (1024 for n = 5, about 10^6 for n = 6).
    """
    key = (id(strat), kind)
    hit = _ZONE_TABLES.get(key)
    if hit is not None and hit[0] is strat:
        return hit[1], hit[2]
    try:
        state = np.asarray(strat.states[kind], dtype=np.int64)
    except KeyError:
        raise InvalidInput(f"unknown state kind {kind!r} for n={strat.n}; kinds: {', '.join(strat.states)}") from None
    labels = np.unique(state)
    table = np.full(1 << _n_triples(strat.n), -1, dtype=np.int32)
    table[np.asarray(strat.codes, dtype=np.int64)] = np.searchsorted(labels, state)
    _ZONE_TABLES[key] = (strat, labels, table)
    return labels, table


@lru_cache(maxsize=None)
def _n_triples(n: int) -> int:
    return n * (n - 1) * (n - 2) // 6


def distribution(
    vertices, corners, strat5: Stratification, kind: str = "sn", normal=None, tolerance: float = DEFAULT_TOLERANCE,
    up=None,
) -> MeshDistribution:
    """The distribution of a mesh's vertices over the states of ``kind`` (n = 5, m = 5).

    ``tolerance`` is relative to the bounding-box diagonal of the projected vertices.
    """
    if strat5.n != M:
        raise InvalidInput(f"the mesh distribution uses the n={M} stratification; got n={strat5.n}")
    labels, table = zone_table(strat5, kind)
    points = project(vertices, normal, up)
    vs = vertex_signs(points, corners, absolute_tolerance(points, tolerance))
    return bin_zones(vs, points.shape[0], labels, table)


def bin_zones(vs: VertexSigns, n_vertices: int, labels: np.ndarray, table: np.ndarray) -> MeshDistribution:
    zone = table[vs.codes()].astype(np.int64)
    if (zone[~vs.near] < 0).any():
        # a realised sign vector that is no stratum means the stratification is incomplete
        raise InvalidInput("a vertex's sign vector is missing from the n=5 stratification")
    zone[vs.near] = -1
    zones = np.full(n_vertices, -1, dtype=np.int64)
    zones[vs.others] = zone
    counts = np.bincount(zone[zone >= 0], minlength=labels.size).astype(np.int64)
    total = counts.sum()
    hist = counts / total if total else np.zeros(labels.size)
    return MeshDistribution(labels, counts, hist, zones, vs.others[vs.near], vs.corner_signs, vs.corner_near)


def distance_matrix(histograms) -> np.ndarray:
    """(M, M) Euclidean distances between the rows of an (M, K) array of histograms.

    >>> distance_matrix([[1.0, 0.0], [0.0, 1.0]]).round(6).tolist()
    [[0.0, 1.414214], [1.414214, 0.0]]
    """
    h = np.asarray(histograms, dtype=np.float64)
    if h.ndim != 2:
        raise InvalidInput("histograms must be an (M, K) array")
    diff = h[:, None, :] - h[None, :, :]
    return np.sqrt((diff**2).sum(axis=-1))
