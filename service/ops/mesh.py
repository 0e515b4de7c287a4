"""The state distribution of a mesh's vertices and distances between meshes (Section 4)."""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

from ..core.errors import ClothstrataError, CoincidentPoints, InvalidInput
from ..core.mesh.distribution import (
    DEFAULT_TOLERANCE,
    M as MESH_M,
    bin_zones,
    absolute_tolerance,
    check_corners,
    distance_matrix,
    project,
    vertex_signs,
    zone_table,
)
from ..core.geometry.frames import plane_warnings, rows_to_points
from ..core.mesh.subsets import enumerate_subsets, n_subsets, sample_subsets, subset_codes, wilson_interval
from ..core.mesh.topology import auto_corners
from ..core.geometry.orientation import coincident_pairs, orientation_signs
from ..core.strata.relabel import sn_label_by_sublabels, sn_label_search
from ..core.geometry.signs import decode_many
from ..io.meshes import MeshData, read_mesh
from .base import NotStored, PayloadTooLarge, ServiceBase
from .deadline import checkpoint

__all__ = ["MeshOps", "MESH_MS"]

#: the subset sizes of the mesh routes: the 4 corners and 1, 2 or 3 vertices
MESH_MS = (5, 6, 7)


class MeshOps(ServiceBase):
    #: at most this many subsets are evaluated exactly (m = 6: 2000 free vertices; m = 7: 230)
    exact_subsets_budget = 2_000_000
    #: subsets drawn when sampling and none are asked for; the most that may be asked
    default_samples = 100_000
    max_samples = 2_000_000
    #: subsets evaluated per block of the exact enumeration
    subset_chunk = 250_000

    def _mesh_points(self, vertices, normal, up=None, row_format=None) -> tuple[np.ndarray, list[str]]:
        """(table coordinates (N, 2), plane warnings) of the vertices seen from above."""
        v = vertices if isinstance(vertices, np.ndarray) else np.asarray(vertices, dtype=np.float64)
        if v.dtype.kind not in "iuf":
            raise InvalidInput("vertices must be numbers")
        v = rows_to_points(v.astype(np.float64, copy=False), row_format)
        if v.ndim != 2:
            raise InvalidInput(f"vertices must be a list of [x, y] or [x, y, z]; got shape {list(v.shape)}")
        bad = np.flatnonzero(~np.isfinite(v).all(axis=1))
        if bad.size:  # name the vertex, whatever file or body it came from (as a JSON body's errors do)
            raise InvalidInput(
                f"vertex {int(bad[0])} (0-based) is not finite: {v[bad[0]].tolist()}"
                + (f" ({bad.size} vertices are not, the first shown)" if bad.size > 1 else "")
                + "; every coordinate must be a finite number (no NaN or infinity)"
            )
        if v.shape[0] > self.limits.max_vertices:
            raise PayloadTooLarge(f"a mesh has at most {self.limits.max_vertices} vertices; got {v.shape[0]} "
                                  f"(the server's setting CLOTHSTRATA_MAX_VERTICES; /v1/meta lists the limits)")
        if v.shape[0] < 5:
            raise InvalidInput(f"a mesh needs the 4 corners and at least one more vertex; got {v.shape[0]}")
        return project(v, normal, up), plane_warnings(v, up, normal)

    def _mesh_data(self, vertices, faces=None) -> MeshData:
        """Arrays as they are; a path, bytes, a trimesh.Trimesh, a mapping or MeshData read."""
        if isinstance(vertices, np.ndarray) or (isinstance(vertices, (list, tuple)) and not isinstance(vertices, str)):
            return MeshData(vertices if isinstance(vertices, np.ndarray) else np.asarray(vertices, dtype=np.float64),
                            None if faces is None else np.asarray(faces))
        md = read_mesh(vertices, max_vertices=self.limits.max_vertices)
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
        self, vertices, corners, kind: str, m: int, normal, tolerance, faces=None, up=None, row_format=None,
        method: str = "auto", samples: int | None = None, seed: int = 0, allow_coincident: bool = False,
    ) -> dict:
        """The distribution as arrays: ``labels`` (K,) codes of n = m, ``counts`` (K,), and the rest.

        Coincident corners are refused unless ``allow_coincident`` (a predicted pose: then every
        vertex is on a wall, and the caller says why)."""
        if isinstance(m, bool) or m not in MESH_MS:
            raise InvalidInput(
                f"m must be one of {', '.join(map(str, MESH_MS))} (the 4 corners and m - 4 vertices); got m={m!r}"
            )
        if method not in ("auto", "exact", "sampled"):
            raise InvalidInput(f"method is 'auto', 'exact' or 'sampled'; got {method!r}")
        if m == MESH_M:
            self._kind(MESH_M, kind)
        md = self._mesh_data(vertices, faces)
        points, warnings = self._mesh_points(md.vertices, normal, up, row_format)
        c, more = self._corners(md, corners, points.shape[0])
        warnings += more
        pairs = coincident_pairs(points[c])
        if pairs and not allow_coincident:
            named = [(int(c[a]), int(c[b])) for a, b in pairs]
            raise CoincidentPoints(
                "coincident corners: " + ", ".join(f"vertices {a} and {b}" for a, b in named), named
            )
        atol = absolute_tolerance(points, tolerance)
        vs = vertex_signs(points, c, atol)
        if not vs.corner_near:
            warnings += _bowtie(points[c], c)
        if vs.corner_near:
            warnings.append(
                "three of the 4 corners lie on a line (or within the tolerance of one), so every vertex is on a wall"
                + ("; the corner indices look 1-based (indices are 0-based)" if int(c.min()) >= 1 else "")
            )
        out = {"corners": c.tolist(), "tolerance": float(tolerance), "tolerance_absolute": atol, "warnings": warnings,
               "n_vertices": int(points.shape[0]), "on_wall": vs.others[vs.near]}
        if m == MESH_M:
            labels, table = zone_table(self.atlas(MESH_M).strat, kind)
            d = bin_zones(vs, points.shape[0], labels, table)
            out.update(labels=d.labels, counts=d.counts, zones=d.zones, on_wall_count=int(d.on_wall.size),
                       method="exact", subsets=int(vs.others.size), evaluated=int(vs.others.size))
            return out
        out.update(self._subsets(points, vs, kind, m, method, samples, seed))
        return out

    def _subset_classifier(self, kind: str, m: int):
        """codes (S,) -> label codes (S,) of n = m; from the store when it holds n = m."""
        if m in self.atlases:
            atlas = self._kind(m, kind)
            if m == 6:
                labels, table = zone_table(atlas.strat, kind)
                return lambda codes: labels[table[codes]], labels, None
            state = np.asarray(atlas.strat.states[kind], dtype=np.int64)
            codes_all = np.asarray(atlas.strat.codes, dtype=np.int64)
            return lambda codes: state[np.searchsorted(codes_all, codes)], np.unique(state), None
        if kind != "sn":
            raise NotStored(
                f"kind {kind!r} for m={m} needs the n={m} store; the store holds {self._held(m)}. Without it "
                f"only S_{m} labels (kind 'sn') can be computed"
            )
        sub_label = None
        if m - 1 in self.atlases and m - 1 <= 6:
            sub_labels, sub_table = zone_table(self.atlas(m - 1).strat, "sn")
            sub_label = lambda codes: sub_labels[sub_table[codes]]  # noqa: E731
        note = (
            f"no n={m} store: S_{m} labels are computed directly (from the n={m - 1} store's S_{m - 1} labels "
            "of the sub-configurations, or a pruned search over relabellings); "
            f"`labels` lists the S_{m} states met, not every state. Other kinds need the n={m} store"
        )
        return _sn_labels(m, sub_label), None, note

    def _subsets(self, points, vs, kind: str, m: int, method: str, samples, seed) -> dict:
        k = m - 4
        n_free = int(vs.others.size)
        total = n_subsets(n_free, k)
        classify, labels, note = self._subset_classifier(kind, m)
        budget = self.exact_subsets_budget
        if method == "auto":
            method = "exact" if total <= budget else "sampled"
        if method == "exact" and total > budget:
            raise InvalidInput(
                f"m={m} exactly means {total} subsets of {k} of the {n_free} free vertices, over the exact "
                f"budget of {budget}; use method 'sampled' (with samples, seed)"
            )
        if n_free < k:
            raise InvalidInput(f"m={m} needs at least {k} vertices besides the corners; the mesh has {n_free}")
        if method == "sampled":
            samples = self.default_samples if samples is None else samples
            if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or not 1 <= samples <= self.max_samples:
                raise InvalidInput(f"samples must be an integer in 1..{self.max_samples}; got {samples!r}")
            if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
                raise InvalidInput(f"seed must be an integer >= 0; got {seed!r}")
            chunks = [sample_subsets(n_free, k, int(samples), int(seed))]
            evaluated = int(samples)
        else:
            step = self.subset_chunk
            chunks = (enumerate_subsets(n_free, k, lo, lo + step) for lo in range(0, total, step))
            evaluated = total
        found, wall = [], 0
        for sub in chunks:
            codes, near = subset_codes(points, vs, sub)
            wall += int(near.sum())
            found.append(classify(codes[~near]))
        got = np.concatenate(found) if found else np.zeros(0, dtype=np.int64)
        if labels is None:
            labels = np.unique(got)
        counts = np.bincount(np.searchsorted(labels, got), minlength=labels.size).astype(np.int64)
        binned = int(counts.sum())
        return {
            "labels": labels, "counts": counts, "zones": None, "on_wall_count": wall, "method": method,
            "subsets": total, "evaluated": evaluated, "samples": evaluated if method == "sampled" else None,
            "seed": int(seed) if method == "sampled" else None, "note": note,
            "intervals": wilson_interval(counts, binned) if method == "sampled" else None,
        }

    def _answer(self, kind: str, m: int, r: dict) -> dict:
        names = [self._signs(c, m) for c in np.asarray(r["labels"]).tolist()]
        counts = np.asarray(r["counts"])
        total = int(counts.sum())
        hist = counts / total if total else np.zeros(counts.size)
        out = {
            "kind": kind,
            "m": m,
            "n_vertices": r["n_vertices"],
            "corners": r["corners"],
            "method": r["method"],
            "subsets": r["subsets"],
            "evaluated": r["evaluated"],
            "binned": total,
            "labels": names,
            "counts": counts.tolist(),
            "histogram": hist.tolist(),
            "zones": None,
            "on_wall": np.asarray(r["on_wall"]).tolist(),
            "on_wall_count": r["on_wall_count"],
            "tolerance": r["tolerance"],
            "tolerance_absolute": r["tolerance_absolute"],
            "warnings": r["warnings"],
        }
        if r.get("zones") is not None:
            out["zones"] = np.array(names + [None], dtype=object)[r["zones"]].tolist()
        if r.get("intervals") is not None:
            out["intervals"] = np.asarray(r["intervals"]).tolist()
        if r["method"] == "sampled":
            out["samples"], out["seed"] = r["samples"], r["seed"]
        if r.get("note"):
            out["note"] = r["note"]
        return out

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
        method: str = "auto",
        samples: int | None = None,
        seed: int = 0,
    ) -> dict:
        """The distribution of a mesh over the states of ``kind`` for subsets of m points.

        m = 5: each non-corner vertex's zone (corners p1..p4, the vertex p5). m = 6, 7: every
        subset of m - 4 non-corner vertices (p5.. in ascending index), exactly when there are at
        most ``exact_subsets_budget`` of them (``method="auto"``), else ``samples`` sampled
        with ``seed`` and a 95 % Wilson interval per state (``intervals``).

        ``vertices`` is an (N, 2|3) array, or a mesh to read: a path (OBJ, PLY, STL, OFF, GLB,
        NPZ, NPY), a ``trimesh.Trimesh``, a mapping of arrays (see :mod:`service.io.meshes`).
        ``corners`` is 4 indices, ``"auto"`` (from the faces: :mod:`service.core.mesh.topology`)
        or None to take those the file names. ``tolerance`` is relative to the bounding-box
        diagonal of the projected vertices (see :mod:`service.core.mesh.distribution`); a vertex within it
        of a wall is listed in ``on_wall``.
        """
        r = self._mesh(vertices, corners, kind, m, normal, tolerance, faces, up, row_format, method, samples, seed)
        return self._answer(kind, m, r)

    def mesh_distance(
        self,
        meshes: Sequence[Mapping],
        kind: str = "sn",
        m: int = MESH_M,
        normal=None,
        tolerance: float = DEFAULT_TOLERANCE,
        up=None,
        row_format=None,
        method: str = "auto",
        samples: int | None = None,
        seed: int = 0,
        corners=None,
    ) -> dict:
        """Euclidean distances between the normalised histograms of several meshes (Fig 13).

        Each mesh is a mapping (``vertices``, ``corners``, optional ``faces``) or whatever
        :meth:`mesh_distribution` takes: a path, bytes, a ``trimesh.Trimesh``, a :class:`MeshData`;
        those take ``corners`` (default: the corners the file names, else give ``"auto"``).
        """
        if not meshes:
            raise InvalidInput("give at least one mesh")
        if len(meshes) > self.limits.max_meshes:
            raise PayloadTooLarge(f"at most {self.limits.max_meshes} meshes per request; got {len(meshes)}")
        meshes = [mesh if isinstance(mesh, Mapping) else {"vertices": mesh, "corners": corners} for mesh in meshes]
        datas = [self._mesh_data(mesh["vertices"], mesh.get("faces")) for mesh in meshes]
        total = sum(len(md.vertices) for md in datas)
        if total > self.limits.max_vertices:
            raise PayloadTooLarge(f"at most {self.limits.max_vertices} vertices in all; got {total} "
                                  f"(the server's setting CLOTHSTRATA_MAX_VERTICES; /v1/meta lists the limits)")
        results, warnings = [], []
        for i, (mesh, md) in enumerate(zip(meshes, datas)):
            checkpoint()
            try:
                r = self._mesh(md, mesh.get("corners"), kind, m, normal, tolerance, None, up, row_format, method, samples, seed)
            except ClothstrataError as exc:
                exc.args = (f"meshes[{i}]: {exc.args[0]}",) + exc.args[1:]
                raise
            results.append(r)
            warnings += [f"meshes[{i}]: {w}" for w in r["warnings"]]
        labels = np.unique(np.concatenate([np.asarray(r["labels"], dtype=np.int64) for r in results]))
        hist = np.zeros((len(results), labels.size))
        for row, r in zip(hist, results):
            counts = np.asarray(r["counts"], dtype=np.float64)
            if counts.sum():
                row[np.searchsorted(labels, np.asarray(r["labels"], dtype=np.int64))] = counts / counts.sum()
        out = {
            "kind": kind,
            "m": m,
            "labels": [self._signs(c, m) for c in labels.tolist()],
            "histograms": hist.tolist(),
            "binned": [int(np.sum(r["counts"])) for r in results],
            "on_wall": [int(r["on_wall_count"]) for r in results],
            "methods": [r["method"] for r in results],
            "distances": distance_matrix(hist).tolist(),
            "tolerance": float(tolerance),
            "warnings": warnings,
        }
        notes = {r.get("note") for r in results} - {None}
        if notes:
            out["note"] = notes.pop()
        return out


_SN_CACHE: dict[tuple[int, int], int] = {}
_SN_CACHE_MAX = 1 << 20


def _sn_labels(m: int, sub_label=None):
    """codes (S,) of m points -> S_m label codes, through a bounded cache of labels met;
    from the S_(m-1) labels of a store (``sub_label``) when there is one, else by search."""

    def classify(codes: np.ndarray) -> np.ndarray:
        uniq, inverse = np.unique(codes, return_inverse=True)
        known = np.array([_SN_CACHE.get((m, int(c)), -1) for c in uniq.tolist()], dtype=np.int64)
        todo = known < 0
        if todo.any():
            signs = decode_many(uniq[todo], m)
            fresh = sn_label_by_sublabels(signs, m, sub_label) if sub_label is not None else sn_label_search(signs, m)
            known[todo] = fresh
            if len(_SN_CACHE) + fresh.size > _SN_CACHE_MAX:
                _SN_CACHE.clear()
            _SN_CACHE.update(((m, int(c)), int(v)) for c, v in zip(uniq[todo].tolist(), fresh.tolist()))
        return known[inverse.reshape(-1)]

    return classify


def _bowtie(corners: np.ndarray, index: np.ndarray) -> list[str]:
    """A warning when the 4 corners are in convex position but not listed around it (p1 p3 p2 p4):
    the quadrilateral p1 p2 p3 p4 crosses itself, rarely what a caller meant."""
    s = orientation_signs(corners)
    if 0 in s or int((s < 0).sum()) != 2:  # on a line, or one corner inside the others' triangle
        return []
    centre = corners.mean(axis=0)
    angle = np.arctan2(corners[:, 1] - centre[1], corners[:, 0] - centre[0])
    order = np.argsort(angle)
    order = np.roll(order, -int(np.flatnonzero(order == 0)[0]))  # counter-clockwise from p1
    ordered = [int(index[i]) for i in order]
    return [
        f"the corners {index.tolist()} are not in order around the cloth: the quadrilateral p1 p2 p3 p4 crosses "
        f"itself (a bowtie; their signs are {''.join('+' if x > 0 else '-' for x in s)}); in order, counter-clockwise "
        f"from p1, they are {ordered}"
    ]
