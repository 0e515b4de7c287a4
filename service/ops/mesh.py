"""The state distribution of a mesh's vertices and distances between meshes (Section 4)."""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

from ..core.errors import (
    ClothstrataError,
    CoincidentPoints,
    InvalidInput,
)
from ..core.mesh import M as MESH_M
from ..core.mesh import distance_matrix, distribution, project
from ..core.orientation import coincident_pairs
from .base import PayloadTooLarge, ServiceBase, _corners_ok

__all__ = ["MeshOps"]


class MeshOps(ServiceBase):
    def _mesh(self, vertices, corners, kind: str, m: int, normal):
        if m != MESH_M:
            raise InvalidInput(f"only m = {MESH_M} (the 4 corners and one vertex) is implemented; got m={m}")
        v = np.asarray(vertices, dtype=np.float64)
        if v.ndim != 2 or v.shape[1] not in (2, 3):
            raise InvalidInput(f"vertices must be a list of [x, y] or [x, y, z]; got shape {list(v.shape)}")
        if v.shape[0] > self.limits.max_vertices:
            raise PayloadTooLarge(f"a mesh has at most {self.limits.max_vertices} vertices; got {v.shape[0]}")
        if v.shape[0] < 5:
            raise InvalidInput(f"a mesh needs the 4 corners and at least one more vertex; got {v.shape[0]}")
        atlas = self._kind(MESH_M, kind)
        pairs = coincident_pairs(project(v, normal)[np.asarray(corners, dtype=np.int64)]) if _corners_ok(corners, v.shape[0]) else []
        if pairs:
            named = [(int(corners[a]), int(corners[b])) for a, b in pairs]
            raise CoincidentPoints(
                "coincident corners: " + ", ".join(f"vertices {a} and {b}" for a, b in named), named
            )
        return distribution(v, np.asarray(corners), atlas.strat, kind, normal)

    def mesh_distribution(self, vertices, corners, kind: str = "sn", m: int = MESH_M, normal=None) -> dict:
        """Zones and the state histogram of a mesh's vertices (corners p1..p4, vertex p5)."""
        d = self._mesh(vertices, corners, kind, m, normal)
        names = [self._signs(c, MESH_M) for c in d.labels.tolist()]
        return {
            "kind": kind,
            "m": m,
            "n_vertices": int(d.zones.size),
            "binned": d.binned,
            "labels": names,
            "counts": d.counts.tolist(),
            "histogram": d.histogram.tolist(),
            "zones": [None if z < 0 else names[z] for z in d.zones.tolist()],
            "on_wall": d.on_wall.tolist(),
        }

    def mesh_distance(self, meshes: Sequence[Mapping], kind: str = "sn", m: int = MESH_M, normal=None) -> dict:
        """Euclidean distances between the normalised histograms of several meshes (Fig 13)."""
        if not meshes:
            raise InvalidInput("give at least one mesh")
        if len(meshes) > self.limits.max_meshes:
            raise PayloadTooLarge(f"at most {self.limits.max_meshes} meshes per request; got {len(meshes)}")
        total = sum(len(mesh["vertices"]) for mesh in meshes)
        if total > self.limits.max_vertices:
            raise PayloadTooLarge(f"at most {self.limits.max_vertices} vertices in all; got {total}")
        dists = []
        for i, mesh in enumerate(meshes):
            try:
                dists.append(self._mesh(mesh["vertices"], mesh["corners"], kind, m, normal))
            except ClothstrataError as exc:
                exc.args = (f"meshes[{i}]: {exc.args[0]}",) + exc.args[1:]
                raise
        hist = np.stack([d.histogram for d in dists])
        return {
            "kind": kind,
            "m": m,
            "labels": [self._signs(c, MESH_M) for c in dists[0].labels.tolist()],
            "histograms": hist.tolist(),
            "binned": [d.binned for d in dists],
            "on_wall": [int(d.on_wall.size) for d in dists],
            "distances": distance_matrix(hist).tolist(),
        }

