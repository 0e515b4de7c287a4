"""Cloth meshes for the simulator: a rectangular grid, edges, the boundary, input checks.

A grid cloth of ``grid = (nx, ny)`` vertices over ``size = (lx, ly)`` metres, centred on the
origin, lies flat at z = 0 with vertex ``i * ny + j`` at x index i and y index j (the layout
of the project's example meshes); its triangles are counter-clockwise seen from above and its
corners p1..p4 are counter-clockwise from (-lx/2, -ly/2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from service.core.errors import InvalidInput

__all__ = ["ClothMesh", "grid_cloth", "mesh_edges", "boundary_vertices", "check_mesh"]


@dataclass(frozen=True)
class ClothMesh:
    """A cloth at rest: ``rest_vertices`` (V,3), ``faces`` (F,3), ``corners`` (4,)."""

    rest_vertices: np.ndarray
    faces: np.ndarray
    corners: np.ndarray
    grid_shape: tuple[int, int] | None = None


def grid_cloth(size: tuple[float, float] = (0.6, 0.4), grid: tuple[int, int] = (37, 17)) -> ClothMesh:
    """A flat rectangular grid cloth (default 0.6 m x 0.4 m, 37 x 17 = 629 vertices)."""
    lx, ly = (float(s) for s in size)
    nx, ny = (int(g) for g in grid)
    if nx < 2 or ny < 2:
        raise InvalidInput(f"a grid needs at least 2 x 2 vertices, got {nx} x {ny}")
    if nx * ny > 20000:
        raise InvalidInput(f"a grid of {nx} x {ny} vertices is too large (at most 20000)")
    if not (np.isfinite(lx) and np.isfinite(ly) and lx > 0 and ly > 0):
        raise InvalidInput(f"a cloth's size must be positive, got {size!r}")
    xs = np.linspace(-lx / 2, lx / 2, nx)
    ys = np.linspace(-ly / 2, ly / 2, ny)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    rest = np.stack([gx.ravel(), gy.ravel(), np.zeros(nx * ny)], axis=1)
    i, j = np.meshgrid(np.arange(nx - 1), np.arange(ny - 1), indexing="ij")
    a = (i * ny + j).ravel()
    b = a + ny
    c = a + 1
    d = b + 1
    faces = np.empty((2 * a.size, 3), dtype=np.int64)
    faces[0::2] = np.stack([a, b, c], axis=1)
    faces[1::2] = np.stack([b, d, c], axis=1)
    corners = np.array([0, (nx - 1) * ny, nx * ny - 1, ny - 1], dtype=np.int64)
    return ClothMesh(rest, faces, corners, (nx, ny))


def mesh_edges(faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The unique edges (E,2), sorted pairs, and how many faces hold each (E,)."""
    f = np.asarray(faces, dtype=np.int64)
    pairs = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    pairs.sort(axis=1)
    edges, counts = np.unique(pairs, axis=0, return_counts=True)
    return edges, counts


def boundary_vertices(faces: np.ndarray) -> np.ndarray:
    """Sorted indices of the vertices on an edge held by one face only."""
    edges, counts = mesh_edges(faces)
    return np.unique(edges[counts == 1])


def check_mesh(vertices, faces, rest_vertices=None, corners=None) -> tuple[np.ndarray, ...]:
    """Validate and convert a cloth mesh; raise :class:`InvalidInput` saying what to change."""
    v = np.asarray(vertices, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != 3 or v.shape[0] < 3:
        raise InvalidInput(f"vertices must be an array of shape (V, 3) with V >= 3, got {v.shape}")
    if not np.isfinite(v).all():
        raise InvalidInput("vertices must be finite numbers")
    if v.shape[0] > 20000:
        raise InvalidInput(f"the simulator takes at most 20000 vertices, got {v.shape[0]}")
    try:
        f = np.asarray(faces, dtype=np.int64)
    except (TypeError, ValueError) as exc:
        raise InvalidInput("faces must be an integer array of shape (F, 3)") from exc
    if f.ndim != 2 or f.shape[1] != 3 or f.shape[0] < 1:
        raise InvalidInput(f"the simulator needs triangle faces of shape (F, 3), got {f.shape}")
    if f.min() < 0 or f.max() >= v.shape[0]:
        raise InvalidInput(f"face indices must lie in 0..{v.shape[0] - 1}")
    if ((f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 0] == f[:, 2])).any():
        raise InvalidInput("a face repeats a vertex; remove degenerate faces")
    if rest_vertices is None:
        r = v.copy()
    else:
        r = np.asarray(rest_vertices, dtype=np.float64)
        if r.shape != v.shape or not np.isfinite(r).all():
            raise InvalidInput(f"rest_vertices must be finite and of the shape of vertices {v.shape}")
    edges, _ = mesh_edges(f)
    lengths = np.linalg.norm(r[edges[:, 0]] - r[edges[:, 1]], axis=1)
    if lengths.min() <= 1e-6:
        raise InvalidInput("an edge has (nearly) zero rest length; the rest shape must not "
                           "put two joined vertices on top of each other")
    if corners is None:
        c = None
    else:
        c = np.asarray(corners, dtype=np.int64).ravel()
        if c.shape != (4,) or c.min() < 0 or c.max() >= v.shape[0]:
            raise InvalidInput(f"corners must be 4 vertex indices in 0..{v.shape[0] - 1}")
    return v, f, r, c
