"""A check shared by the render and dataset tests: a depth image agrees with its mesh."""

from __future__ import annotations

import numpy as np

from service.sim.render import CAMERA_HEIGHT


def vertex_pixels_hold_their_depth(v, f, depth, origin, pixel) -> int:
    """Where a vertex's pixel centre lies on one of its own triangles, assert that the pixel holds
    that triangle's depth there, or less (something above it). Returns how many were checked."""
    size = depth.shape[0]
    side = pixel * size
    x0, y0 = origin
    ci = np.floor((v[:, 0] - x0) / pixel).astype(int)
    ri = np.floor((y0 + side - v[:, 1]) / pixel).astype(int)
    qx, qy = x0 + (ci + 0.5) * pixel, y0 + side - (ri + 0.5) * pixel
    checked = 0
    for vi in range(v.shape[0]):
        if not (0 <= ci[vi] < size and 0 <= ri[vi] < size) or v[vi, 2] < 0:
            continue
        for t in np.flatnonzero((f == vi).any(axis=1)):
            a, b, cc = v[f[t]]
            den = (b[1] - cc[1]) * (a[0] - cc[0]) + (cc[0] - b[0]) * (a[1] - cc[1])
            if den == 0:
                continue
            l0 = ((b[1] - cc[1]) * (qx[vi] - cc[0]) + (cc[0] - b[0]) * (qy[vi] - cc[1])) / den
            l1 = ((cc[1] - a[1]) * (qx[vi] - cc[0]) + (a[0] - cc[0]) * (qy[vi] - cc[1])) / den
            if min(l0, l1, 1 - l0 - l1) < 0:
                continue
            z = l0 * a[2] + l1 * b[2] + (1 - l0 - l1) * cc[2]
            assert depth[ri[vi], ci[vi]] <= CAMERA_HEIGHT - z + 1e-6, vi
            checked += 1
    return checked
