"""Features of a depth image for the baseline state models: what a camera above the table shows,
summarised so that turning or shifting the cloth on the table changes little.

From the heights above the table (``camera_height - depth``; cloth where it exceeds
``floor``), per image (:data:`NAMES`):

- the cloth's area (m^2) and the square roots of the eigenvalues of its pixels' covariance
  (its extent along its principal axes, m), and their ratio;
- height statistics: mean, standard deviation, the 50/75/90/100 percentiles, and the shares of
  the cloth above 0.5, 1, 1.5, 2, 3 and 5 cm (how many layers lie on each other);
- a radial profile: mean height and cloth share in 6 rings about the cloth's centroid, out to
  the largest extent;
- an 8 x 8 height grid in the cloth's principal frame (centred on the centroid, axes along the
  covariance eigenvectors, signs fixed by the third moments so that a turn does not flip it).

Nothing is learned here; :mod:`service.learn.model` trains on these vectors.
"""

from __future__ import annotations

import numpy as np

__all__ = ["features", "feature_matrix", "NAMES", "FLOOR"]

#: heights above the table (metres) below which a pixel counts as bare table
FLOOR = 5e-4
_LAYERS = (0.005, 0.01, 0.015, 0.02, 0.03, 0.05)
_RINGS = 6
_GRID = 8
NAMES = (
    ["area", "extent_major", "extent_minor", "aspect", "h_mean", "h_std", "h_p50", "h_p75", "h_p90", "h_max"]
    + [f"above_{int(x * 1000)}mm" for x in _LAYERS]
    + [f"ring{i}_height" for i in range(_RINGS)] + [f"ring{i}_share" for i in range(_RINGS)]
    + [f"grid_{i}_{j}" for i in range(_GRID) for j in range(_GRID)]
)


def features(depth: np.ndarray, pixel: float, camera_height: float) -> np.ndarray:
    """(len(NAMES),) float64 features of one (H, W) depth image with ``pixel`` metres per pixel."""
    d = np.asarray(depth, dtype=np.float64)
    h = camera_height - d
    cloth = h > FLOOR
    out = np.zeros(len(NAMES))
    n = int(cloth.sum())
    if n == 0:
        return out
    rows, cols = np.nonzero(cloth)
    xy = np.stack([cols, -rows], axis=1).astype(np.float64) * pixel  # x right, y up (metres)
    hv = h[cloth]
    centre = xy.mean(axis=0)
    rel = xy - centre
    cov = rel.T @ rel / n
    evals, evecs = np.linalg.eigh(cov)  # ascending
    evals = np.maximum(evals, 0)
    major, minor = evecs[:, 1], evecs[:, 0]
    a, b = rel @ major, rel @ minor
    # fix each axis's sign by the third moment (weighted by height, so a fold's side counts)
    w = hv / hv.sum()
    if (w * a**3).sum() < 0:
        a = -a
    if (w * b**3).sum() < 0:
        b = -b
    ext_major, ext_minor = np.sqrt(evals[1]), np.sqrt(evals[0])
    area = n * pixel * pixel
    pct = np.percentile(hv, [50, 75, 90, 100])
    head = [area, ext_major, ext_minor, ext_minor / ext_major if ext_major > 0 else 0.0, hv.mean(), hv.std(), *pct]
    layers = [(hv > x).mean() for x in _LAYERS]
    radius = np.hypot(a, b)
    rmax = max(float(radius.max()), pixel)
    ring = np.minimum((radius / rmax * _RINGS).astype(int), _RINGS - 1)
    ring_n = np.bincount(ring, minlength=_RINGS)
    ring_h = np.bincount(ring, weights=hv, minlength=_RINGS) / np.maximum(ring_n, 1)
    # the ring's share of cloth: its pixels over its area in pixels
    edges = np.arange(_RINGS + 1) * rmax / _RINGS
    ring_area = np.pi * (edges[1:] ** 2 - edges[:-1] ** 2) / (pixel * pixel)
    ring_share = np.minimum(ring_n / np.maximum(ring_area, 1), 1.0)
    span = max(float(np.abs(a).max()), float(np.abs(b).max()), pixel)
    gi = np.clip(((a / span + 1) / 2 * _GRID).astype(int), 0, _GRID - 1)
    gj = np.clip(((b / span + 1) / 2 * _GRID).astype(int), 0, _GRID - 1)
    cell = gi * _GRID + gj
    g_n = np.bincount(cell, minlength=_GRID * _GRID)
    g_h = np.bincount(cell, weights=hv, minlength=_GRID * _GRID) / np.maximum(g_n, 1)
    out[:] = np.concatenate([head, layers, ring_h, ring_share, g_h])
    return out


def feature_matrix(depths, pixels, camera_heights) -> np.ndarray:
    """(N, len(NAMES)) features of N depth images (each with its own pixel size and camera height)."""
    return np.stack([features(d, float(p), float(c)) for d, p, c in zip(depths, pixels, camera_heights)]) \
        if len(depths) else np.zeros((0, len(NAMES)))
