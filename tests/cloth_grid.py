"""A flat rectangular cloth mesh like the simulator's (tests must not need ../shared/meshes)."""

from __future__ import annotations

import numpy as np

__all__ = ["grid_cloth"]


def grid_cloth(nx: int = 37, ny: int = 17, w: float = 0.6, h: float = 0.4, z: float = 0.003):
    """(vertices (nx ny, 3), faces, corners): vertex i * ny + j at (x_i, y_j, z), triangles
    counter-clockwise from above, corners p1..p4 counter-clockwise from (-w/2, -h/2).
    The defaults are the rest layout of the simulator's 0.6 m x 0.4 m cloth (629 vertices)."""
    xs, ys = np.linspace(-w / 2, w / 2, nx), np.linspace(-h / 2, h / 2, ny)
    v = np.array([[x, y, z] for x in xs for y in ys])
    faces = []
    for i in range(nx - 1):
        for j in range(ny - 1):
            a, b = i * ny + j, (i + 1) * ny + j
            faces += [[a, b, a + 1], [b, b + 1, a + 1]]
    corners = [0, (nx - 1) * ny, nx * ny - 1, ny - 1]
    return v, np.array(faces), corners
