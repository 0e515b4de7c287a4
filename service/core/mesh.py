"""The distribution of a cloth mesh's vertices over states (section 4, Figs 11-13).

With m = 5, every vertex that is not a corner forms a 5-point configuration with the cloth's
4 corners: the corners are p1..p4 in the order given and the vertex is p5. Its exact sign vector
names a stratum of Conf_5(R^2), whose state (of a chosen kind) is the vertex's *zone*. Vertices
with a zero sign (on a wall: collinear with two corners, or three corners collinear) get no zone
and are listed apart. The counts per state, over every state of the kind in ascending label
order, and their normalisation give the mesh's distribution; Euclidean distances between
distributions compare poses (Fig 13).

3D vertices are projected onto the table plane z = 0 seen from above (drop z), or onto the plane
with a given normal seen from the side it points to. Signs are exact for the projected floats:
dropping z is exact, another normal goes through a float rotation first.

>>> project(np.array([[1.0, 2.0, 3.0]])).tolist()
[[1.0, 2.0]]
>>> project(np.array([[1.0, 2.0, 3.0]]), normal=(0, 0, -1)).tolist()  # seen from below: mirrored
[[1.0, -2.0]]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import InvalidInput
from .model import Stratification
from .orientation import orientation_signs
from .signs import encode_many

__all__ = ["MeshDistribution", "project", "mesh_signs", "distribution", "distance_matrix", "M"]

#: the subset size this module implements: the 4 corners and one vertex
M = 5


def project(vertices, normal=None) -> np.ndarray:
    """(N, 2) table coordinates of (N, 2) or (N, 3) vertices.

    Without ``normal`` (or with (0, 0, 1)) 3D vertices drop z: the plane z = 0 seen from above.
    With another normal the vertices are projected onto the plane through the origin orthogonal
    to it, in a right-handed frame (u, v, normal): seen from the side the normal points to.
    """
    v = np.asarray(vertices, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] not in (2, 3):
        raise InvalidInput(f"vertices must have shape (N, 2) or (N, 3); got {v.shape}")
    if not np.isfinite(v).all():
        raise InvalidInput("vertex coordinates must be finite numbers")
    if v.shape[1] == 2:
        if normal is not None:
            raise InvalidInput("a projection normal applies to 3D vertices only")
        return v
    if normal is None:
        return v[:, :2].copy()
    nrm = np.asarray(normal, dtype=np.float64)
    if nrm.shape != (3,) or not np.isfinite(nrm).all() or not np.any(nrm):
        raise InvalidInput("normal must be a nonzero finite 3-vector")
    if nrm[0] == 0 and nrm[1] == 0 and nrm[2] > 0:
        return v[:, :2].copy()
    w = nrm / np.linalg.norm(nrm)
    # u: the x axis made orthogonal to w (the y axis when w is along x), v = w x u
    seed = np.array([1.0, 0.0, 0.0]) if abs(w[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = seed - w * (seed @ w)
    u /= np.linalg.norm(u)
    vv = np.cross(w, u)
    return np.stack([v @ u, v @ vv], axis=1)


def mesh_signs(points: np.ndarray, corners) -> tuple[np.ndarray, np.ndarray]:
    """(others, signs): the non-corner vertex indices and their (N-4, 10) exact sign vectors."""
    p = np.asarray(points, dtype=np.float64)
    c = _check_corners(corners, p.shape[0])
    mask = np.ones(p.shape[0], dtype=bool)
    mask[c] = False
    others = np.nonzero(mask)[0]
    configs = np.empty((others.size, M, 2), dtype=np.float64)
    configs[:, :4] = p[c]
    configs[:, 4] = p[others]
    if others.size == 0:
        return others, np.zeros((0, 10), dtype=np.int8)
    return others, orientation_signs(configs)


def _check_corners(corners, n_vertices: int) -> np.ndarray:
    c = np.asarray(corners)
    if c.shape != (4,) or c.dtype.kind not in "iu":
        raise InvalidInput("corners must be 4 vertex indices")
    bad = [int(x) for x in c if not 0 <= int(x) < n_vertices]
    if bad:
        raise InvalidInput(
            f"corner indices must be in 0..{n_vertices - 1} (0-based); got {', '.join(map(str, bad))}"
        )
    if len(set(c.tolist())) != 4:
        raise InvalidInput(f"the 4 corner indices must be distinct; got {c.tolist()}")
    return c.astype(np.int64)


@dataclass(frozen=True)
class MeshDistribution:
    """Zones and the state histogram of one mesh.

    - ``labels`` (K,) int64: every state label code of the kind for n = 5, ascending;
    - ``counts`` (K,) int64 and ``histogram`` (K,) float: vertices per state, and counts / binned
      (all zeros when no vertex could be binned);
    - ``zones`` (N,) int64: index into ``labels`` per vertex; -1 for corners and wall vertices;
    - ``on_wall`` (W,) int64: vertices with a zero sign, ascending.
    """

    labels: np.ndarray
    counts: np.ndarray
    histogram: np.ndarray
    zones: np.ndarray
    on_wall: np.ndarray

    @property
    def binned(self) -> int:
        return int(self.counts.sum())


def distribution(vertices, corners, strat5: Stratification, kind: str = "sn", normal=None) -> MeshDistribution:
    """The distribution of a mesh's vertices over the states of ``kind`` (n = 5, m = 5)."""
    if strat5.n != M:
        raise InvalidInput(f"the mesh distribution uses the n={M} stratification; got n={strat5.n}")
    try:
        state = np.asarray(strat5.states[kind], dtype=np.int64)
    except KeyError:
        raise InvalidInput(
            f"unknown state kind {kind!r} for n={M}; kinds: {', '.join(strat5.states)}"
        ) from None
    points = project(vertices, normal)
    others, signs = mesh_signs(points, corners)
    labels = np.unique(state)
    zones = np.full(points.shape[0], -1, dtype=np.int64)
    wall = (signs == 0).any(axis=1)
    clean = others[~wall]
    codes = encode_many(signs[~wall])
    idx = np.searchsorted(strat5.codes, codes)
    idx = np.minimum(idx, strat5.n_strata - 1)
    if not (np.asarray(strat5.codes)[idx] == codes).all():
        # a realised sign vector that is no stratum means the stratification is incomplete
        raise InvalidInput("a vertex's sign vector is missing from the n=5 stratification")
    zone = np.searchsorted(labels, state[idx])
    zones[clean] = zone
    counts = np.bincount(zone, minlength=labels.size).astype(np.int64)
    total = counts.sum()
    hist = counts / total if total else np.zeros(labels.size)
    return MeshDistribution(labels, counts, hist, zones, others[wall].astype(np.int64))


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
