"""The state distribution of a mesh's vertices and distances between meshes (Section 4)."""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

from ..core.errors import ClothstrataError, CoincidentPoints, InvalidInput
from ..core.mesh import (
    DEFAULT_TOLERANCE,
    M as MESH_M,
    MeshDistribution,
    bin_zones,
    absolute_tolerance,
    check_corners,
    distance_matrix,
    project,
    vertex_signs,
    zone_table,
)
from ..core.frames import plane_warnings, rows_to_points
from ..core.mesh_topology import auto_corners
from ..core.orientation import coincident_pairs
from ..io.meshes import MeshData, read_mesh
from .base import PayloadTooLarge, ServiceBase

__all__ = ["MeshOps", "MESH_MS"]

#: the subset sizes of the mesh routes: the 4 corners and 1, 2 or 3 vertices
MESH_MS = (5,)


class MeshOps(ServiceBase):
    def _mesh_points(self, vertices, normal, up=None, row_format=None) -> tuple[np.ndarray, list[str]]:
        """(table coordinates (N, 2), plane warnings) of the vertices seen from above."""
        v = vertices if isinstance(vertices, np.ndarray) else np.asarray(vertices, dtype=np.float64)
        if v.dtype.kind not in "iuf":
            raise InvalidInput("vertices must be numbers")
        v = rows_to_points(v.astype(np.float64, copy=False), row_format)
        if v.ndim != 2:
            raise InvalidInput(f"vertices must be a list of [x, y] or [x, y, z]; got shape {list(v.shape)}")
        if v.shape[0] > self.limits.max_vertices:
            raise PayloadTooLarge(f"a mesh has at most {self.limits.max_vertices} vertices; got {v.shape[0]}")
        if v.shape[0] < 5:
            raise InvalidInput(f"a mesh needs the 4 corners and at least one more vertex; got {v.shape[0]}")
        return project(v, normal, up), plane_warnings(v, up, normal)

    @staticmethod
    def _mesh_data(vertices, faces=None) -> MeshData:
        """Arrays as they are; a path, bytes, a trimesh.Trimesh, a mapping or MeshData read."""
        if isinstance(vertices, np.ndarray) or (isinstance(vertices, (list, tuple)) and not isinstance(vertices, str)):
            return MeshData(vertices if isinstance(vertices, np.ndarray) else np.asarray(vertices, dtype=np.float64),
                            None if faces is None else np.asarray(faces))
        md = read_mesh(vertices)
        if faces is not None:
            md.faces = np.asarray(faces)
        return md

    def _corners(self, md: MeshData, corners, n_vertices: int) -> tuple[np.ndarray, list[str]]:
        if corners is None:
            if md.corners is None:
                raise InvalidInput('give the 4 corner indices or corners="auto" (this mesh names no corners)')
            corners = md.corners
        if isinstance(corners, str):
            if corners != "auto":
                raise InvalidInput(f'corners is 4 vertex indices or "auto"; got {corners!r}')
            rest = md.rest_vertices if md.rest_vertices is not None and len(md.rest_vertices) == n_vertices else None
            return auto_corners(md.vertices, md.faces, rest), []
        c = check_corners(corners, n_vertices)
        if md.faces is not None and int(c.min()) >= 1:
            try:
                found = auto_corners(md.vertices, md.faces)
            except InvalidInput:
                found = None
            if found is not None and set((c - 1).tolist()) == set(found.tolist()) and set(c.tolist()) != set(found.tolist()):
                raise InvalidInput(
                    f"the corner indices {c.tolist()} look 1-based: the mesh's corners are {found.tolist()} "
                    "(indices are 0-based)"
                )
        return c, []

    def _mesh(
        self, vertices, corners, kind: str, m: int, normal, tolerance, faces=None, up=None, row_format=None
    ) -> tuple[MeshDistribution, dict]:
        if isinstance(m, bool) or m not in MESH_MS:
            raise InvalidInput(
                f"m must be one of {', '.join(map(str, MESH_MS))} (the 4 corners and m - 4 vertices); got m={m!r}"
            )
        atlas = self._kind(MESH_M, kind)
        md = self._mesh_data(vertices, faces)
        points, warnings = self._mesh_points(md.vertices, normal, up, row_format)
        c, more = self._corners(md, corners, points.shape[0])
        warnings += more
        pairs = coincident_pairs(points[c])
        if pairs:
            named = [(int(c[a]), int(c[b])) for a, b in pairs]
            raise CoincidentPoints(
                "coincident corners: " + ", ".join(f"vertices {a} and {b}" for a, b in named), named
            )
        atol = absolute_tolerance(points, tolerance)
        vs = vertex_signs(points, c, atol)
        labels, table = zone_table(atlas.strat, kind)
        d = bin_zones(vs, points.shape[0], labels, table)
        if vs.corner_near:
            warnings.append(
                "three of the 4 corners lie on a line (or within the tolerance of one), so every vertex is on a wall"
                + ("; the corner indices look 1-based (indices are 0-based)" if int(c.min()) >= 1 else "")
            )
        extra = {"corners": c.tolist(), "tolerance": float(tolerance), "tolerance_absolute": atol, "warnings": warnings}
        return d, extra

    def mesh_distribution(
        self,
        vertices,
        corners,
        kind: str = "sn",
        m: int = MESH_M,
        normal=None,
        tolerance: float = DEFAULT_TOLERANCE,
        faces=None,
        up=None,
        row_format=None,
    ) -> dict:
        """Zones and the state histogram of a mesh's vertices (corners p1..p4, vertex p5).

        ``vertices`` is an (N, 2|3) array, or a mesh to read: a path (OBJ, PLY, STL, OFF, GLB,
        NPZ, NPY), a ``trimesh.Trimesh``, a mapping of arrays (see :mod:`service.io.meshes`).
        ``corners`` is 4 indices, ``"auto"`` (from the faces: :mod:`service.core.mesh_topology`)
        or None to take those the file names. ``tolerance`` is relative to the bounding-box
        diagonal of the projected vertices (see :mod:`service.core.mesh`); a vertex within it
        of a wall is listed in ``on_wall``.
        """
        d, extra = self._mesh(vertices, corners, kind, m, normal, tolerance, faces, up, row_format)
        names = [self._signs(c, MESH_M) for c in d.labels.tolist()]
        lookup = np.array(names + [None], dtype=object)
        return {
            "kind": kind,
            "m": m,
            "n_vertices": int(d.zones.size),
            "binned": d.binned,
            "labels": names,
            "counts": d.counts.tolist(),
            "histogram": d.histogram.tolist(),
            "zones": lookup[d.zones].tolist(),
            "on_wall": d.on_wall.tolist(),
            "on_wall_count": int(d.on_wall.size),
            **extra,
        }

    def mesh_distance(
        self,
        meshes: Sequence[Mapping],
        kind: str = "sn",
        m: int = MESH_M,
        normal=None,
        tolerance: float = DEFAULT_TOLERANCE,
        up=None,
        row_format=None,
    ) -> dict:
        """Euclidean distances between the normalised histograms of several meshes (Fig 13)."""
        if not meshes:
            raise InvalidInput("give at least one mesh")
        if len(meshes) > self.limits.max_meshes:
            raise PayloadTooLarge(f"at most {self.limits.max_meshes} meshes per request; got {len(meshes)}")
        datas = [self._mesh_data(mesh["vertices"], mesh.get("faces")) for mesh in meshes]
        total = sum(len(md.vertices) for md in datas)
        if total > self.limits.max_vertices:
            raise PayloadTooLarge(f"at most {self.limits.max_vertices} vertices in all; got {total}")
        dists, warnings = [], []
        for i, (mesh, md) in enumerate(zip(meshes, datas)):
            try:
                d, extra = self._mesh(md, mesh.get("corners"), kind, m, normal, tolerance, None, up, row_format)
            except ClothstrataError as exc:
                exc.args = (f"meshes[{i}]: {exc.args[0]}",) + exc.args[1:]
                raise
            dists.append(d)
            warnings += [f"meshes[{i}]: {w}" for w in extra["warnings"]]
        hist = np.stack([d.histogram for d in dists])
        return {
            "kind": kind,
            "m": m,
            "labels": [self._signs(c, MESH_M) for c in dists[0].labels.tolist()],
            "histograms": hist.tolist(),
            "binned": [d.binned for d in dists],
            "on_wall": [int(d.on_wall.size) for d in dists],
            "distances": distance_matrix(hist).tolist(),
            "tolerance": float(tolerance),
            "warnings": warnings,
        }
