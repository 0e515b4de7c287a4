"""The 4 corners of a rectangular cloth mesh, found from its faces (``corners: "auto"``).

The rule, so that the labelling does not depend on the pose:

1. The boundary is made of the edges that belong to exactly one triangle. Each is directed as
   its triangle runs (a face (a, b, c) has the edges a->b, b->c, c->a), so the boundary of
   faces that are counter-clockwise seen from the front runs counter-clockwise around the cloth.
   The faces must be consistently oriented, every edge must belong to 1 or 2 faces, and the
   boundary must be one loop (one cloth without holes).
2. A corner is a boundary vertex where the boundary turns: the angles of its triangles at it
   sum to less than 135 degrees (90 at the corner of a rectangle, 180 along a side). The angles
   are measured on the rest layout when one is given, else on the mesh as given; they are
   intrinsic (folding or draping an inextensible cloth does not change them).
3. There must be exactly 4 corners. They are listed in the order the boundary loop visits
   them, starting from the smallest vertex index.

A mesh for which the rule cannot decide is refused with :class:`~service.core.errors.InvalidInput`
saying why (no faces, several boundary loops, not 4 corners, inconsistent orientation).

>>> import numpy as np
>>> v = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0], [1, 1, 0], [2, 1, 0]], dtype=float)
>>> f = np.array([[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]])   # counter-clockwise from above
>>> auto_corners(v, f).tolist()
[0, 2, 5, 3]
"""

from __future__ import annotations

import numpy as np

from ..errors import InvalidInput

__all__ = ["boundary_loops", "angle_sums", "auto_corners", "CORNER_ANGLE"]

#: a boundary vertex is a corner when its triangles' angles sum to less than this (radians)
CORNER_ANGLE = 0.75 * np.pi


def _faces(faces, n_vertices: int) -> np.ndarray:
    if faces is None:
        raise InvalidInput('corners "auto" needs the mesh\'s faces; this mesh has none (give the 4 corner indices)')
    f = np.asarray(faces)
    if f.size == 0:
        raise InvalidInput('corners "auto" needs the mesh\'s faces; this mesh has none (give the 4 corner indices)')
    if f.ndim != 2 or f.shape[1] != 3 or f.dtype.kind not in "iu":
        raise InvalidInput(f"faces must be (F, 3) vertex indices (triangles); got shape {list(f.shape)}")
    if int(f.min()) < 0 or int(f.max()) >= n_vertices:
        raise InvalidInput(f"face vertex indices must be in 0..{n_vertices - 1}")
    return f.astype(np.int64)


def boundary_loops(faces, n_vertices: int) -> list[np.ndarray]:
    """The boundary loops of a triangle mesh, each as vertex indices along the directed edges."""
    f = _faces(faces, n_vertices)
    a = f.ravel()
    b = np.roll(f, -1, axis=1).ravel()
    directed = a * n_vertices + b
    uniq, count = np.unique(directed, return_counts=True)
    if (count > 1).any():
        raise InvalidInput(
            "the faces are not consistently oriented (an edge is used twice in the same direction), "
            "so the boundary has no direction; give the 4 corner indices"
        )
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    _, inv, ucount = np.unique(lo * n_vertices + hi, return_inverse=True, return_counts=True)
    if (ucount > 2).any():
        raise InvalidInput("an edge belongs to more than 2 faces (a non-manifold mesh); give the 4 corner indices")
    on_boundary = ucount[inv] == 1
    ba, bb = a[on_boundary], b[on_boundary]
    if ba.size == 0:
        return []
    nxt = np.full(n_vertices, -1, dtype=np.int64)
    if np.unique(ba).size != ba.size:
        raise InvalidInput("the boundary touches itself at a vertex (a pinched mesh); give the 4 corner indices")
    nxt[ba] = bb
    loops, seen = [], np.zeros(n_vertices, dtype=bool)
    for start in ba.tolist():
        if seen[start]:
            continue
        loop, v = [], start
        while not seen[v]:
            seen[v] = True
            loop.append(v)
            v = int(nxt[v])
        loops.append(np.asarray(loop, dtype=np.int64))
    return loops


def angle_sums(vertices, faces) -> np.ndarray:
    """(N,) sum of the triangle angles at each vertex (radians), in 2D or 3D."""
    p = np.asarray(vertices, dtype=np.float64)
    f = _faces(faces, p.shape[0])
    out = np.zeros(p.shape[0])
    for k in range(3):
        at, u, w = f[:, k], f[:, (k + 1) % 3], f[:, (k + 2) % 3]
        e1, e2 = p[u] - p[at], p[w] - p[at]
        cos = (e1 * e2).sum(axis=1) / np.maximum(np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1), 1e-300)
        out += np.bincount(at, weights=np.arccos(np.clip(cos, -1.0, 1.0)), minlength=p.shape[0])
    return out


def auto_corners(vertices, faces, rest_vertices=None) -> np.ndarray:
    """The 4 corner indices of a rectangular cloth by the rule of this module's docstring."""
    p = np.asarray(vertices if rest_vertices is None else rest_vertices, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] not in (2, 3):
        raise InvalidInput(f"vertices must have shape (N, 2) or (N, 3); got {list(p.shape)}")
    loops = boundary_loops(faces, p.shape[0])
    if not loops:
        raise InvalidInput('corners "auto": the mesh has no boundary (a closed surface), so no corners; give the 4 corner indices')
    if len(loops) > 1:
        sizes = ", ".join(str(len(x)) for x in sorted(loops, key=len, reverse=True))
        raise InvalidInput(
            f'corners "auto": the mesh has {len(loops)} boundary loops (of {sizes} vertices), not one; a cloth '
            "with holes, several pieces, or vertices duplicated along seams (a file written per face "
            "corner); give the 4 corner indices"
        )
    loop = loops[0]
    sums = angle_sums(p, faces)[loop]
    is_corner = sums < CORNER_ANGLE
    found = int(is_corner.sum())
    if found != 4:
        raise InvalidInput(
            f'corners "auto": the boundary has {found} corners (vertices where it turns by more than '
            "45 degrees), not 4; give the 4 corner indices"
        )
    corners = loop[is_corner]
    start = int(np.argmin(corners))
    return np.roll(corners, -start)
