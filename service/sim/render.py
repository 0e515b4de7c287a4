"""What a camera above the table sees of a cloth mesh: a depth image, the corner keypoints, zones.

**Camera.** Orthographic, looking down the up axis (``up``, default ``"z"``: "seen from above"
as :mod:`service.core.geometry.frames` defines it, so the image is never mirrored), from a plane
``camera_height`` (default :data:`CAMERA_HEIGHT` = 1 m) above the table plane, which is at
height ``table`` (default 0) along the up axis. A pixel holds, in float32 metres, the distance
from the camera plane to the first surface along its ray: ``camera_height - (h - table)`` for a
cloth point at height ``h``. The bare table is therefore exactly ``camera_height``
(:data:`TABLE_DEPTH` with the defaults); smaller is nearer the camera. Cloth below the table
plane is hidden by the table.

**Pixels.** The image is ``size`` x ``size`` pixels over the square window
``[x0, x0 + side] x [y0, y0 + side]`` of table coordinates (u, v). Pixel (row r, column c) is
centred at ``u = x0 + (c + 0.5) * side / size``, ``v = y0 + side - (r + 0.5) * side / size``: row
0 is the far edge (largest v), so the image shows the table as seen from above, u to the right
and v up. A keypoint is ``(col, row)`` in continuous pixel units: pixel (r, c) spans
``[c, c + 1) x [r, r + 1)``, so ``floor`` gives its indices. :func:`window` centres a window of
a fixed side (:data:`SIDE` = 0.8 m, a 0.6 m x 0.4 m cloth in any rotation) on a mesh.

**Rasterisation.** A z-buffer over the mesh triangles: a pixel is covered by a triangle when
its centre lies in the triangle's projection (edges included), its height is the triangle's
linear interpolation there, and the highest covering triangle wins (ties: the lowest triangle
index). Triangles seen edge-on (zero projected area) cover nothing. All in numpy: triangles are
grouped by the size of their pixel bounding box and each group is tested against its boxes at
once.

**Keypoints.** ``keypoints[k]`` is corner k's (col, row); ``visible[k]`` says that the corner is
the top layer where it lies: it is inside the image, not below the table, and no triangle other
than its own covers its (u, v) point more than ``layer`` (default :data:`LAYER` = 1 mm) above
it. An occluded corner is what classify's ``null`` points are for.

**Zones.** :meth:`Render.zone_image` maps per-vertex zones (the exact m = 5 zones of
:mod:`service.core.mesh.distribution`: an index into the distribution's ``labels``, -1 for a corner or a
vertex on a wall) to an int16 image: each cloth pixel takes the zone of the vertex of its top
triangle nearest to the pixel centre (largest barycentric weight); :data:`TABLE` (-1) marks the
bare table and :data:`NO_ZONE` (-2) cloth whose vertex has no zone.

>>> v = np.array([[0.0, 0.0, 0.0], [0.4, 0.0, 0.0], [0.4, 0.4, 0.0], [0.0, 0.4, 0.02]])
>>> r = render(v, [[0, 1, 2], [0, 2, 3]], corners=[0, 1, 2, 3], size=5, origin=(-0.05, -0.05), side=0.5)
>>> [round(float(x), 3) for x in r.depth[0]]  # the far row, v = 0.4: the last corner is 2 cm up
[0.98, 0.985, 0.99, 0.995, 1.0]
>>> r.keypoints.tolist(), r.visible.tolist()
([[0.5, 4.5], [4.5, 4.5], [4.5, 0.5], [0.5, 0.5]], [True, True, True, True])
>>> r.vertex[2].tolist()  # the middle row: the nearest vertex of each pixel's triangle
[0, 0, 0, 2, 1]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.errors import InvalidInput
from ..core.geometry.frames import check_up, plane_basis

__all__ = ["Render", "render", "window", "CAMERA_HEIGHT", "TABLE_DEPTH", "SIDE", "LAYER", "TABLE", "NO_ZONE", "MAX_SIZE"]

#: the camera plane's height above the table (metres); the bare table's depth
CAMERA_HEIGHT = 1.0
TABLE_DEPTH = CAMERA_HEIGHT
#: the default window side (metres): a 0.6 m x 0.4 m cloth in any rotation, with a margin
SIDE = 0.8
#: how far (metres) a surface must be above a corner to hide it
LAYER = 1e-3
#: zone image values that are no zone index
TABLE = -1
NO_ZONE = -2
#: the largest image side accepted (pixels)
MAX_SIZE = 1024
_EDGE = -1e-12  # barycentric slack: a centre on a shared edge is inside both triangles


@dataclass(frozen=True)
class Render:
    """One rendered pose.

    - ``depth`` (size, size) float32: metres from the camera plane (the table: ``camera_height``);
    - ``face`` (size, size) int32: the top triangle per pixel, -1 for the table;
    - ``vertex`` (size, size) int32: the top triangle's vertex nearest the pixel centre, -1 for the table;
    - ``keypoints`` (4, 2) float32 (col, row) and ``visible`` (4,) bool: the corners (see the module);
    - ``origin`` (x0, y0) and ``side``: the window; ``pixel`` = side / size (metres).
    """

    depth: np.ndarray
    face: np.ndarray
    vertex: np.ndarray
    keypoints: np.ndarray
    visible: np.ndarray
    origin: tuple[float, float]
    side: float

    @property
    def pixel(self) -> float:
        return self.side / self.depth.shape[0]

    def zone_image(self, zones) -> np.ndarray:
        """(size, size) int16: per pixel the zone of its vertex (``zones[v]``, an index into the
        distribution's labels, -1 for none), :data:`NO_ZONE` for cloth whose vertex has none,
        :data:`TABLE` for the table."""
        z = np.asarray(zones)
        if z.ndim != 1 or z.dtype.kind not in "iu":
            raise InvalidInput("zones must be one integer per vertex")
        if self.vertex.size and int(self.vertex.max()) >= z.size:
            raise InvalidInput(f"zones has {z.size} entries but the mesh has a vertex {int(self.vertex.max())}")
        per_vertex = np.where(z >= 0, z, NO_ZONE).astype(np.int16)
        out = np.full(self.vertex.shape, TABLE, dtype=np.int16)
        cloth = self.vertex >= 0
        out[cloth] = per_vertex[self.vertex[cloth]]
        return out


def _frame(vertices, up) -> np.ndarray:
    """(N, 3) (u, v, height) of (N, 3) vertices seen from above along ``up``."""
    v = np.asarray(vertices, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != 3:
        raise InvalidInput(f"vertices must be (N, 3) rows [x, y, z]; got shape {list(v.shape)}")
    if not np.isfinite(v).all():
        raise InvalidInput("vertices must be finite numbers (no NaN or infinity)")
    frame = check_up(up)
    if not isinstance(frame, str):
        raise InvalidInput("rendering looks down an axis: up is one of z, -z, y, -y, x, -x")
    return v if frame == "z" else v @ plane_basis(frame).T  # 0 / +-1 entries: an exact selection


def window(vertices, side: float = SIDE, up=None) -> tuple[tuple[float, float], float]:
    """((x0, y0), side): a square window of ``side`` metres centred on the mesh's bounding box."""
    return _centred(_frame(vertices, up), side), float(side)


def _centred(uvw: np.ndarray, side: float) -> tuple[float, float]:
    lo, hi = uvw[:, :2].min(axis=0), uvw[:, :2].max(axis=0)
    c = (lo + hi) / 2
    return float(c[0] - side / 2), float(c[1] - side / 2)


def _check(size, side, camera_height, layer) -> int:
    if isinstance(size, bool) or not isinstance(size, (int, np.integer)) or not 1 <= size <= MAX_SIZE:
        raise InvalidInput(f"size must be an integer number of pixels in 1..{MAX_SIZE}; got {size!r}")
    for name, value in (("side", side), ("camera_height", camera_height)):
        if not (isinstance(value, (int, float, np.floating)) and np.isfinite(value) and value > 0):
            raise InvalidInput(f"{name} must be a positive number of metres; got {value!r}")
    if not (np.isfinite(layer) and layer >= 0):
        raise InvalidInput(f"layer must be a number of metres >= 0; got {layer!r}")
    return int(size)


def render(
    vertices,
    faces,
    corners=None,
    size: int = 64,
    origin: tuple[float, float] | None = None,
    side: float = SIDE,
    *,
    up=None,
    table: float = 0.0,
    camera_height: float = CAMERA_HEIGHT,
    layer: float = LAYER,
) -> Render:
    """Render (N, 3) ``vertices`` and (F, 3) triangle ``faces`` (0-based) as seen from above.

    ``origin`` (x0, y0) is the window's corner (default: :func:`window` centres it on the mesh);
    ``corners`` (4 vertex indices) give the keypoints (none: an empty (0, 2) array).
    """
    size = _check(size, side, camera_height, layer)
    uvw = _frame(vertices, up)
    f = np.asarray(faces)
    if f.ndim != 2 or f.shape[1] != 3 or f.dtype.kind not in "iu":
        raise InvalidInput("faces must be (F, 3) vertex indices")
    if f.size and (int(f.min()) < 0 or int(f.max()) >= uvw.shape[0]):
        raise InvalidInput(f"face indices must be in 0..{uvw.shape[0] - 1} (0-based)")
    if origin is None:
        origin = _centred(uvw, side)
    x0, y0 = float(origin[0]), float(origin[1])
    scale = size / side
    # pixel space: column and row coordinates in which pixel (r, c) is centred at (c, r)
    px = (uvw[:, 0] - x0) * scale - 0.5
    py = (y0 + side - uvw[:, 1]) * scale - 0.5
    h = uvw[:, 2] - table if table else uvw[:, 2]
    n_pix = size * size
    depth = np.full(n_pix, camera_height, dtype=np.float32)
    face = np.full(n_pix, -1, dtype=np.int32)
    vert = np.full(n_pix, -1, dtype=np.int32)
    pk, pt, height, near = _rasterise(px, py, h, f, size)
    above = height >= 0  # cloth below the table plane is hidden by it
    if not above.all():
        pk, pt, height, near = pk[above], pt[above], height[above], near[above]
    depth[pk] = camera_height - height
    face[pk] = pt
    vert[pk] = near
    keypoints = np.zeros((0, 2), dtype=np.float32)
    visible = np.zeros(0, dtype=bool)
    if corners is not None:
        c = np.asarray(corners)
        if c.shape != (4,) or c.dtype.kind not in "iu" or int(c.min()) < 0 or int(c.max()) >= uvw.shape[0]:
            raise InvalidInput(f"corners must be 4 vertex indices in 0..{uvw.shape[0] - 1}")
        keypoints = np.stack([px[c] + 0.5, py[c] + 0.5], axis=1).astype(np.float32)
        inside = (keypoints >= 0).all(axis=1) & (keypoints < size).all(axis=1)
        visible = _visible(uvw, h, f, c, layer) & inside
    return Render(depth.reshape(size, size), face.reshape(size, size), vert.reshape(size, size), keypoints, visible,
                  (x0, y0), float(side))


def _planes(tx, ty, tv):
    """(alpha, beta, gamma) (F, 3) and the doubled signed area (F,): l0, l1 and the values
    ``tv`` interpolated, as linear functions alpha * x + beta * y + gamma of pixel coordinates."""
    x0, x1, x2 = tx[:, 0], tx[:, 1], tx[:, 2]
    y0, y1, y2 = ty[:, 0], ty[:, 1], ty[:, 2]
    den = (y1 - y2) * (x0 - x2) + (x2 - x1) * (y0 - y2)
    inv = 1.0 / den  # callers keep den != 0
    a0, b0 = (y1 - y2) * inv, (x2 - x1) * inv
    a1, b1 = (y2 - y0) * inv, (x0 - x2) * inv
    g0 = -(a0 * x2 + b0 * y2)
    g1 = -(a1 * x2 + b1 * y2)
    d0, d1 = tv[:, 0] - tv[:, 2], tv[:, 1] - tv[:, 2]
    alpha = np.stack([a0, a1, a0 * d0 + a1 * d1], 1)
    beta = np.stack([b0, b1, b0 * d0 + b1 * d1], 1)
    gamma = np.stack([g0, g1, g0 * d0 + g1 * d1 + tv[:, 2]], 1)
    return alpha, beta, gamma


def _rasterise(px, py, h, f, size):
    """(pixels, top triangle, its height, its vertex nearest the pixel centre) of every covered
    pixel (flat index row * size + col), in ascending pixel order."""
    empty = np.zeros(0, dtype=np.int64)
    tx, ty = px[f], py[f]  # (F, 3)
    c0, c1 = np.ceil(tx.min(axis=1)), np.floor(tx.max(axis=1))
    r0, r1 = np.ceil(ty.min(axis=1)), np.floor(ty.max(axis=1))
    np.maximum(c0, 0, out=c0)
    np.maximum(r0, 0, out=r0)
    np.minimum(c1, size - 1, out=c1)
    np.minimum(r1, size - 1, out=r1)
    den = (ty[:, 1] - ty[:, 2]) * (tx[:, 0] - tx[:, 2]) + (tx[:, 2] - tx[:, 1]) * (ty[:, 0] - ty[:, 2])
    keep = np.flatnonzero((c1 >= c0) & (r1 >= r0) & (den != 0) & np.isfinite(den))  # NaN compares False
    if keep.size == 0:
        return empty, empty, np.zeros(0), empty
    alpha, beta, gamma = _planes(tx[keep], ty[keep], h[f[keep]])
    c0, c1, r0, r1 = c0[keep].astype(np.int64), c1[keep].astype(np.int64), r0[keep].astype(np.int64), r1[keep].astype(np.int64)
    span = np.maximum(c1 - c0, r1 - r0) + 1
    # groups by the box's side rounded up to a power of two: each group is one array operation
    bucket = np.zeros(keep.size, dtype=np.int64) if span.max() == 1 else np.ceil(np.log2(span)).astype(np.int64)
    groups = [np.arange(keep.size)] if bucket.min() == bucket.max() else [np.flatnonzero(bucket == b) for b in np.unique(bucket)]
    keys, heights, tris = [], [], []
    for t in groups:
        k = 1 << int(bucket[t[0]])
        d = np.arange(k)
        cols, rows = c0[t, None] + d, r0[t, None] + d  # (T, k)
        ax = alpha[t][:, :, None] * cols[:, None, :]  # (T, 3, k): alpha * x per column
        by = beta[t][:, :, None] * rows[:, None, :] + gamma[t][:, :, None]  # (T, 3, k): beta * y + gamma per row
        l0 = by[:, 0, :, None] + ax[:, 0, None, :]  # (T, k rows, k cols)
        l1 = by[:, 1, :, None] + ax[:, 1, None, :]
        inside = (l0 >= _EDGE) & (l1 >= _EDGE) & (l0 + l1 <= 1 - _EDGE)
        if k > 1:
            inside &= (cols <= c1[t, None])[:, None, :] & (rows <= r1[t, None])[:, :, None]
        idx = np.flatnonzero(inside)
        ti, rest = np.divmod(idx, k * k)
        ri, ci = np.divmod(rest, k)
        tt = t[ti]
        keys.append((r0[tt] + ri) * size + c0[tt] + ci)
        heights.append((by[:, 2, :, None] + ax[:, 2, None, :]).reshape(-1)[idx])
        tris.append(tt)
    key, height, tri = (np.concatenate(x) for x in (keys, heights, tris)) if len(groups) > 1 else (keys[0], heights[0], tris[0])
    if key.size == 0:
        return empty, empty, np.zeros(0), empty
    # the z-buffer: per pixel the highest sample; on a tie the lowest triangle index
    n_pix = size * size
    zbuf = np.full(n_pix, -np.inf)
    np.maximum.at(zbuf, key, height)
    win = height == zbuf[key]
    tbuf = np.full(n_pix, keep.size, dtype=np.int64)
    np.minimum.at(tbuf, key[win], tri[win])
    pk = np.flatnonzero(tbuf < keep.size)
    pt = tbuf[pk]
    x, y = (pk % size).astype(np.float64), (pk // size).astype(np.float64)
    l0 = alpha[pt, 0] * x + beta[pt, 0] * y + gamma[pt, 0]
    l1 = alpha[pt, 1] * x + beta[pt, 1] * y + gamma[pt, 1]
    nearest = np.where(l0 >= l1, np.where(l0 >= 1 - l0 - l1, 0, 2), np.where(l1 >= 1 - l0 - l1, 1, 2))
    top = keep[pt]
    return pk, top, zbuf[pk], f[top, nearest]


def _visible(uvw, h, f, corners, layer) -> np.ndarray:
    """(4,) bool: no triangle but the corner's own covers its point more than ``layer`` above it."""
    out = h[corners] >= -layer
    tx, ty = uvw[f, 0], uvw[f, 1]  # (F, 3)
    lo_x, hi_x, lo_y, hi_y = tx.min(axis=1), tx.max(axis=1), ty.min(axis=1), ty.max(axis=1)
    for k, v in enumerate(corners.tolist()):
        qx, qy = uvw[v, 0], uvw[v, 1]
        cand = np.flatnonzero((lo_x <= qx) & (qx <= hi_x) & (lo_y <= qy) & (qy <= hi_y) & (h[f].max(axis=1) > h[v] + layer))
        cand = cand[~(f[cand] == v).any(axis=1)]
        if cand.size == 0:
            continue
        x, y, z = tx[cand], ty[cand], h[f[cand]]
        den = (y[:, 1] - y[:, 2]) * (x[:, 0] - x[:, 2]) + (x[:, 2] - x[:, 1]) * (y[:, 0] - y[:, 2])
        ok = den != 0
        x, y, z, den = x[ok], y[ok], z[ok], den[ok]
        l0 = ((y[:, 1] - y[:, 2]) * (qx - x[:, 2]) + (x[:, 2] - x[:, 1]) * (qy - y[:, 2])) / den
        l1 = ((y[:, 2] - y[:, 0]) * (qx - x[:, 2]) + (x[:, 0] - x[:, 2]) * (qy - y[:, 2])) / den
        l2 = 1.0 - l0 - l1
        over = (l0 >= 0) & (l1 >= 0) & (l2 >= 0) & (l0 * z[:, 0] + l1 * z[:, 1] + l2 * z[:, 2] > h[v] + layer)
        out[k] &= not over.any()
    return out
