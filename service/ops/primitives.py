"""Primitives applied to a mesh (``/v1/mesh/apply``): the new pose and how its distribution changed.

The ideal model is :mod:`service.core.mesh.primitives` (exact geometry, no physics); the
``mujoco`` model hands the same primitive to the cloth simulator of :mod:`service.sim` (an
optional extra, approximate, and it says so). Poses travel in *table coordinates* (u, v) seen
from above plus the height h along the up axis, and come back in the input's own frame.
"""

from __future__ import annotations

from math import isfinite

import numpy as np

from ..core.errors import ClothstrataError, InvalidInput, PayloadTooLarge
from ..core.geometry.frames import check_up, plane_basis
from ..core.mesh.batch import BatchCounts, batch_counts
from ..core.mesh.distribution import DEFAULT_TOLERANCE, M as MESH_M, zone_table
from ..core.mesh.primitives import (
    DEFAULT_THICKNESS,
    Primitive,
    apply_ideal,
    check_on_table,
    crease_edges,
    degeneracies,
    fold_points,
    parse_primitive,
    perturbed_lines,
    reflect,
)
from ..core.mesh.subsets import wilson_interval
from .deadline import WorkCancelled, checkpoint, current_token
from .mesh import MeshOps

__all__ = ["PrimitiveOps", "SimulatorUnavailable", "MODELS", "SIM_INSTALL"]

#: the models of a primitive's effect
MODELS = ("ideal", "mujoco")
SIM_INSTALL = "pip install 'clothstrata[sim]'"
#: a corner this close (relative to the cloth's diagonal) to a corner or wall makes the prediction unstable
UNSTABLE = 1e-9


class SimulatorUnavailable(ClothstrataError):
    """``model: mujoco`` without the simulator installed (the ``[sim]`` extra)."""


class PrimitiveOps(MeshOps):
    #: the placement noise that says what a degenerate prediction is just off its point
    nearby_sigma = 1e-3  # relative to the cloth's bounding-box diagonal
    nearby_samples = 200
    max_nearby_samples = 2_000
    #: the most samples x vertices the noise evaluates (the default samples shrink to fit, >= 16)
    nearby_points = 4_000_000

    # -- frames ------------------------------------------------------------------------------
    def _lift(self, raw: np.ndarray, normal, up, row_format) -> tuple[np.ndarray, np.ndarray | None]:
        """(local (N, 3) = (u, v, h), the frame basis (3, 3) or None for 2D rows)."""
        uv, _ = self._mesh_points(raw, normal, up, row_format)
        v = raw[:, :3] if raw.shape[1] == 4 else raw
        if v.shape[1] == 2:
            return np.c_[uv, np.zeros(uv.shape[0])], None
        basis = plane_basis(check_up(up, normal))
        w = basis[2]
        h = v[:, 0] * w[0] + v[:, 1] * w[1] + v[:, 2] * w[2]
        return np.c_[uv, h], basis

    @staticmethod
    def _lower(local: np.ndarray, basis: np.ndarray | None, raw: np.ndarray) -> np.ndarray:
        """Local (u, v, h) back to the input's frame and row format (a 4th column kept)."""
        if basis is None:
            return local[:, :2].copy()
        out = np.zeros((local.shape[0], 3))
        for k in range(3):  # elementwise: exact for an axis frame (one nonzero of +-1 per column)
            out[:, k] = local[:, 0] * basis[0, k] + local[:, 1] * basis[1, k] + local[:, 2] * basis[2, k]
        if raw.shape[1] == 4:
            out = np.c_[out, raw[:, 3]]
        return out

    # -- the operation -------------------------------------------------------------------------
    def apply_primitive(
        self,
        vertices,
        corners,
        primitive,
        model: str = "ideal",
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
        thickness: float | None = None,
        rest_vertices=None,
        noise: dict | None = None,
        params: dict | None = None,
    ) -> dict:
        """One primitive on a mesh: the new pose, its distribution, and the change of counts.

        ``primitive`` is ``{"type": "fold", "line": [[x1, y1], [x2, y2]]}``, ``{"type": "corner-fold",
        "corner": 1..4, "to": [x, y]}``, ``{"type": "flip", "axis": [[x1, y1], [x2, y2]]}`` or
        ``{"type": "pick-place", "vertex": v, "to": [x, y]}``, in table coordinates (seen from
        above, as ``up``/``normal`` define). ``model`` is ``"ideal"`` (the geometric model of
        :mod:`service.core.mesh.primitives`; ``thickness`` of a layer defaults to 0.5 % of the
        cloth's diagonal) or ``"mujoco"`` (the simulator, ``params`` its parameters; needs faces).
        The rest are the arguments of :meth:`mesh_distribution`. When the predicted corners are
        degenerate (a corner on a corner or a wall), ``nearby`` gives the distribution under a
        placement noise (``noise``: ``sigma`` in the input's units, ``samples``, ``seed``).
        """
        if model not in MODELS:
            raise InvalidInput(f"model is 'ideal' or 'mujoco'; got {model!r}")
        md = self._mesh_data(vertices, faces)
        raw = np.asarray(md.vertices, dtype=np.float64)
        prim = parse_primitive(primitive)
        before = self._mesh(md, corners, kind, m, normal, tolerance, None, up, row_format, method, samples, seed)
        c = np.asarray(before["corners"], dtype=np.int64)
        local, basis = self._lift(raw, normal, up, row_format)
        diag = float(np.hypot(*np.ptp(local[:, :2], axis=0)))
        warnings = list(before["warnings"])
        info: dict = {"model": model}
        if model == "ideal":
            t = DEFAULT_THICKNESS * diag if thickness is None else thickness
            if not (isinstance(t, (int, float)) and isfinite(t) and t >= 0):
                raise InvalidInput(f"thickness must be a finite number >= 0; got {thickness!r}")
            out = apply_ideal(local, prim, c, float(t))
            new_local, moved = out.local, out.moved
            warnings += out.warnings
            info.update(thickness=float(t), line=out.line.tolist())
        else:
            new_local, info_sim = self._simulate(md, local, raw, basis, c, prim, rest_vertices, normal, up, row_format, params)
            moved = None
            info.update(info_sim)
            warnings += [f"simulator: {w}" for w in info_sim["simulator"].get("warnings", [])]
        new_raw = self._lower(new_local, basis, raw)
        after = self._mesh(new_raw, c.tolist(), kind, m, normal, tolerance, md.faces, up, row_format, method, samples,
                           seed, allow_coincident=True)
        answer = self._answer(kind, m, after)
        before_counts, after_counts, names = self._aligned(before, after, m)
        answer.update(labels=names, counts=after_counts.tolist())
        total = int(after_counts.sum())
        answer["histogram"] = (after_counts / total if total else np.zeros(after_counts.size)).tolist()
        reasons = degeneracies(new_local[c, :2], max(after["tolerance_absolute"], UNSTABLE * diag))
        nearby = None
        if reasons:
            text = (f"the prediction is unstable: {', '.join(reasons)}, so the 4-corner configuration is degenerate "
                    "(every vertex is on a wall, or within rounding of one) and a real fold never lands exactly there")
            if model == "ideal" and m == MESH_M:
                nearby = self._nearby(prim, local[:, :2], c, kind, tolerance, diag, noise, before_counts)
                text += (f"; `nearby` gives the distribution just off this point, under a placement noise of "
                         f"sigma = {nearby['sigma']:.3g}: the most likely outcome ({nearby['outcomes'][0]['p']:.0%}) "
                         f"has the corner signs {nearby['outcomes'][0]['corner_signs']}")
            elif model == "ideal":
                text += "; ask with m = 5 for the distribution just off this point (`nearby`)"
            warnings.append(text)
        changes = [
            {"label": lab, "before": int(b), "after": int(a), "change": int(a) - int(b)}
            for lab, b, a in zip(names, before_counts.tolist(), after_counts.tolist())
        ]
        result = {
            "model": model,
            "primitive": prim.as_dict(),
            "vertices": new_raw.tolist(),
            "distribution": answer,
            "before": before_counts.tolist(),
            "changes": changes,
            "distance": float(np.linalg.norm(after_counts.astype(np.float64) - before_counts)),
            "degenerate": reasons,
            "warnings": warnings,
            "nearby": nearby,
            "details": info,
        }
        if moved is not None:
            result["moved"] = int(moved.sum())
            if md.faces is not None:
                result["crease_edges"] = int(crease_edges(md.faces, moved).shape[0])
        return result

    def _aligned(self, before: dict, after: dict, m: int) -> tuple[np.ndarray, np.ndarray, list[str]]:
        """Both count vectors over the union of their labels (they differ only for m > 5 without
        the n = m store, which lists the states met)."""
        lb, la = np.asarray(before["labels"], dtype=np.int64), np.asarray(after["labels"], dtype=np.int64)
        labels = np.union1d(lb, la)
        b = np.zeros(labels.size, dtype=np.int64)
        a = np.zeros(labels.size, dtype=np.int64)
        b[np.searchsorted(labels, lb)] = np.asarray(before["counts"])
        a[np.searchsorted(labels, la)] = np.asarray(after["counts"])
        return b, a, [self._signs(x, m) for x in labels.tolist()]

    def _nearby(self, prim: Primitive, uv: np.ndarray, c: np.ndarray, kind: str, tolerance: float, diag: float,
                noise: dict | None, before_counts: np.ndarray) -> dict:
        """The distributions of the same primitive placed with a small Gaussian noise, grouped by
        the corners' sign vector (the stratum of Conf_4 the corners end in), as probabilities."""
        noise = dict(noise or {})
        unknown = set(noise) - {"sigma", "samples", "seed"}
        if unknown:
            raise InvalidInput(f"noise takes sigma, samples and seed; not {', '.join(sorted(unknown))}")
        sigma = noise.get("sigma", self.nearby_sigma * diag)
        n = noise.get("samples", min(self.nearby_samples, max(16, self.nearby_points // uv.shape[0])))
        seed = noise.get("seed", 0)
        if isinstance(sigma, bool) or not isinstance(sigma, (int, float)) or not (isfinite(sigma) and sigma > 0):
            raise InvalidInput(f"noise.sigma must be a number > 0 (in the vertices' units); got {sigma!r}")
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= self.max_nearby_samples:
            raise InvalidInput(f"noise.samples must be an integer in 1..{self.max_nearby_samples}; got {n!r}")
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise InvalidInput(f"noise.seed must be an integer >= 0; got {seed!r}")
        if n * uv.shape[0] > self.nearby_points:
            raise PayloadTooLarge(
                f"noise.samples x vertices may be at most {self.nearby_points:,}; {n} x {uv.shape[0]:,} is more"
            )
        lines = perturbed_lines(prim, uv, c, float(sigma), n, seed)
        labels, table = zone_table(self.atlas(MESH_M).strat, kind)
        step = max(1, 2_000_000 // uv.shape[0])
        parts = []
        for lo in range(0, n, step):
            checkpoint()
            chunk = lines[lo:lo + step]
            poses = reflect(uv, chunk) if prim.type == "flip" else fold_points(uv, chunk)[0]
            parts.append(batch_counts(poses, c, tolerance, labels, table))
        bc = BatchCounts(*(np.concatenate([getattr(b, f) for b in parts]) for f in ("counts", "on_wall", "corner_signs", "corner_near")))
        binned = bc.counts.sum(axis=1, keepdims=True)
        hist = np.divide(bc.counts, binned, out=np.zeros(bc.counts.shape), where=binned > 0)
        keys = ["".join("+-0"[{1: 0, -1: 1, 0: 2}[int(s)]] for s in row) for row in bc.corner_signs.tolist()]
        outcomes = []
        for key in sorted(set(keys)):
            sel = np.array([k == key for k in keys])
            count = int(sel.sum())
            mean = bc.counts[sel].mean(axis=0)
            outcomes.append({
                "corner_signs": key,
                "p": count / n,
                "interval": wilson_interval(np.array([count]), n)[0].tolist(),
                "degenerate": bool(bc.corner_near[sel].all()),
                "counts": mean.tolist(),
                "histogram": hist[sel].mean(axis=0).tolist(),
                "distance": float(np.linalg.norm(mean - before_counts)),
            })
        outcomes.sort(key=lambda o: (-o["p"], o["corner_signs"]))
        mean = bc.counts.mean(axis=0)
        return {
            "method": "sampled",
            "sigma": float(sigma),
            "samples": n,
            "seed": seed,
            "labels": [self._signs(x, MESH_M) for x in labels.tolist()],
            "outcomes": outcomes,
            "counts": mean.tolist(),
            "histogram": hist.mean(axis=0).tolist(),
            "degenerate": float(bc.corner_near.mean()),
        }

    # -- the simulator -----------------------------------------------------------------------
    def _simulate(self, md, local, raw, basis, c, prim, rest_vertices, normal, up, row_format, params):
        """(new local pose, what the answer says of the simulation) from :func:`service.sim.apply_mujoco`."""
        if md.faces is None or np.size(md.faces) == 0:
            raise InvalidInput(
                "model mujoco simulates the cloth's triangles, and this mesh has none: send `faces` "
                "(F, 3 vertex indices) or a mesh file with faces"
            )
        if prim.to is not None:
            check_on_table(prim.to, local[:, :2])
        if prim.type == "pick-place" and not 0 <= prim.vertex < local.shape[0]:
            raise InvalidInput(f"vertex must be a vertex index in 0..{local.shape[0] - 1} (0-based); got {prim.vertex}")
        try:
            from .. import sim
        except ImportError as exc:
            raise SimulatorUnavailable(
                f"model mujoco needs the cloth simulator, which is not installed: {SIM_INSTALL} ({exc})"
            ) from None
        apply_mujoco = getattr(sim, "apply_mujoco", None)
        if apply_mujoco is None:
            raise SimulatorUnavailable(f"model mujoco needs the cloth simulator (service.sim.apply_mujoco): {SIM_INSTALL}")
        rest = rest_vertices if rest_vertices is not None else md.rest_vertices
        rest_local = None
        if rest is not None:
            rest = np.asarray(rest, dtype=np.float64)
            if rest.shape[0] != raw.shape[0]:
                raise InvalidInput(f"rest_vertices has {rest.shape[0]} rows; the mesh has {raw.shape[0]} vertices")
            rest_local, _ = self._lift(rest if rest.shape[1] == raw.shape[1] else rest[:, :raw.shape[1]], normal, up,
                                       row_format)
        token = current_token()
        deadline = token.deadline if token is not None and isfinite(token.deadline) else None
        unavailable = getattr(sim, "SimUnavailable", ())
        timeout = getattr(sim, "SimTimeout", ())
        try:
            res = apply_mujoco(local, np.asarray(md.faces, dtype=np.int64), rest_local, c.tolist(), prim.as_dict(),
                                   params=params, deadline=deadline)
        except unavailable as exc:
            raise SimulatorUnavailable(f"model mujoco: {exc}; install the simulator with {SIM_INSTALL}") from None
        except timeout:
            raise WorkCancelled("deadline") from None
        new = np.asarray(res.vertices, dtype=np.float64)
        if new.shape != local.shape or not np.isfinite(new).all():
            raise ClothstrataError(f"the simulator returned vertices of shape {list(new.shape)}; expected {list(local.shape)}")
        info = dict(getattr(res, "info", {}) or {})
        return new, {
            "approximate": True,
            "settled": bool(res.settled),
            "note": "a physical simulation (MuJoCo): approximate, with the parameters and version below",
            "simulator": info,
        }
