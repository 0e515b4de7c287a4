"""Plans between distributions (``/v1/mesh/plans``): primitives from a mesh to a target distribution.

The search is :mod:`service.core.mesh.planning` (a beam search over a documented candidate set of
ideal primitives, scored by the m = 5 distribution of every candidate pose at once); this module
turns the target (counts, a mesh, or a named goal) into count vectors, runs the search under the
request's deadline, and replays the plan found with the full ideal model (heights and layers) to
answer each step's pose and distribution.
"""

from __future__ import annotations

from math import isfinite
from typing import Mapping

import numpy as np

from ..core.errors import InvalidInput, PayloadTooLarge
from ..core.geometry.signs import encode, from_string, n_triples
from ..core.mesh.batch import batch_counts
from ..core.mesh.distribution import DEFAULT_TOLERANCE, M as MESH_M, zone_table
from ..core.mesh.planning import GOALS, distances_to, goal_poses, search
from ..core.mesh.primitives import DEFAULT_THICKNESS, PRIMITIVE_TYPES, apply_ideal
from .deadline import checkpoint
from .meshplan_draw import draw_mesh_plan
from .primitives import PrimitiveOps

__all__ = ["MeshPlanOps", "DEFAULT_PRIMITIVES"]

#: the primitive types a plan uses when none are given (pick-place of a corner is a corner fold)
DEFAULT_PRIMITIVES = ("fold", "corner-fold", "flip")


class MeshPlanOps(PrimitiveOps):
    #: the most steps a plan may have, and the default
    max_plan_steps = 6
    default_plan_steps = 3
    #: poses kept per depth of the beam search
    plan_beam = 2
    max_plan_beam = 8
    #: near-degenerate realisations of a degenerate named goal (placement noise, relative sigma)
    goal_samples = 64
    #: the most vertices of a mesh to plan for (each step scores about 900 poses of it per beam node)
    max_plan_vertices = 10_000

    def _target_counts(self, target, kind: str, labels: np.ndarray, table: np.ndarray, md, c, uv, tolerance, normal,
                       up, row_format) -> tuple[np.ndarray, dict, list[str]]:
        """(targets (T, K), what the answer says of the target, warnings)."""
        if not isinstance(target, Mapping) or len(target) == 0:
            raise InvalidInput('target is {"counts": {label: count}}, {"vertices": [...]} or {"goal": name}')
        keys = {"counts", "vertices", "goal"} & set(target)
        if len(keys) != 1:
            raise InvalidInput('target is one of {"counts": {label: count}}, {"vertices": [...]} (a mesh) or {"goal": name}')
        key = keys.pop()
        k = labels.size
        warnings: list[str] = []
        if key == "counts":
            counts = target["counts"]
            if not isinstance(counts, Mapping) or not counts:
                raise InvalidInput("target counts is an object {label: count} of the kind's state labels")
            if len(counts) > k:
                raise InvalidInput(f"target counts has {len(counts)} labels; the {kind} states of m = 5 are {k}")
            row = np.zeros(k, dtype=np.int64)
            width = n_triples(MESH_M)
            for label, count in counts.items():
                if not isinstance(label, str) or not label or set(label) - {"+", "-"}:
                    raise InvalidInput(f"target label {label!r} is not a state label (a string of + and -)")
                s = from_string(label) if len(label) == width else None
                if s is None:
                    raise InvalidInput(
                        f"target label {label!r} has {len(label)} signs; a state label of m = 5 has {width} "
                        "(was the target computed with another m?)"
                    )
                code = encode(s)
                at = int(np.searchsorted(labels, code))
                if at >= k or labels[at] != code:
                    raise InvalidInput(
                        f"target label {label!r} is no {kind} state of m = 5 (was the target computed with another "
                        f"kind?); the {kind} states are {', '.join(self._signs(x, MESH_M) for x in labels.tolist()[:30])}"
                        + (" ..." if k > 30 else "")
                    )
                if isinstance(count, bool) or not isinstance(count, int) or count < 0:
                    raise InvalidInput(f"target count of {label!r} must be an integer >= 0; got {count!r}")
                row[at] = count
            free = uv.shape[0] - 4
            if int(row.sum()) > free:
                warnings.append(f"the target counts sum to {int(row.sum())}, more than the mesh's {free} non-corner "
                                "vertices: it cannot be reached exactly")
            return row[None], {"kind": "counts", "counts": row.tolist()}, warnings
        if key == "vertices":
            tmesh = target
            extra = set(tmesh) - {"vertices", "corners", "faces", "dim"}
            if extra:
                raise InvalidInput(f"a target mesh takes vertices, corners, faces and dim; not {', '.join(sorted(extra))}")
            tmd = self._mesh_data(tmesh["vertices"], tmesh.get("faces"))
            corners = tmesh.get("corners")
            if corners is None:
                if tmd.corners is None and len(tmd.vertices) != uv.shape[0]:
                    raise InvalidInput(
                        f"the target mesh has {len(tmd.vertices)} vertices, the start {uv.shape[0]}: give the target's corners"
                    )
                corners = tmd.corners if tmd.corners is not None else c.tolist()
            r = self._mesh(tmd, corners, kind, MESH_M, normal, tolerance, None, up, row_format)
            row = np.asarray(r["counts"], dtype=np.int64)
            if len(tmd.vertices) != uv.shape[0]:
                warnings.append(f"the target mesh has {len(tmd.vertices)} vertices and the start {uv.shape[0]}: "
                                "count vectors of meshes of different sizes are never equal")
            return row[None], {"kind": "mesh", "counts": row.tolist()}, warnings + [f"target: {w}" for w in r["warnings"]]
        goal = target["goal"]
        if goal not in GOALS:
            raise InvalidInput(f"goal must be one of {', '.join(GOALS)}; got {goal!r}")
        diag = float(np.hypot(*np.ptp(uv, axis=0)))
        sigma = self.nearby_sigma * diag
        prims, pose, noisy = goal_poses(uv, c, goal, sigma, self.goal_samples, 0)
        exact = batch_counts(pose[None], c, tolerance, labels, table)
        about = {"kind": "goal", "goal": goal, "primitives": [p.as_dict() for p in prims]}
        if not exact.corner_near[0]:
            about["counts"] = exact.counts[0].tolist()
            return exact.counts, about, warnings
        bc = batch_counts(noisy, c, tolerance, labels, table)
        rows = np.unique(bc.counts[~bc.corner_near], axis=0)
        if rows.shape[0] == 0:
            raise InvalidInput(f"the goal {goal} stays degenerate under placement noise on this mesh: give target counts")
        about.update(degenerate=True, sigma=sigma, samples=self.goal_samples, alternatives=int(rows.shape[0]))
        warnings.append(
            f"the goal {goal} lays a corner exactly on a corner or a wall, where every vertex is on a wall: the target "
            f"is the set of {rows.shape[0]} distributions met when its folds are placed with a noise of sigma = {sigma:.3g} "
            f"({self.goal_samples} samples), and the distance is to the nearest of them"
        )
        return rows, about, warnings

    def plan_mesh(
        self,
        vertices,
        corners,
        target,
        kind: str = "sn",
        m: int = MESH_M,
        normal=None,
        tolerance: float = DEFAULT_TOLERANCE,
        faces=None,
        up=None,
        row_format=None,
        max_steps: int | None = None,
        primitives=None,
        distance_tolerance: float = 0.0,
        beam: int | None = None,
        model: str = "ideal",
        thickness: float | None = None,
        **_ignored,
    ) -> dict:
        """A sequence of ideal primitives from a mesh towards a target distribution (Fig 14).

        ``target`` is ``{"counts": {label: count}}`` (state labels of ``kind``, m = 5), a mesh
        ``{"vertices": ..., "corners": ..., "faces": ...}`` (its distribution; the start's corner
        indices by default) or ``{"goal": "half-fold" | "quarter-fold" | "diagonal-fold" |
        "corner-fold"}`` (see :func:`service.core.mesh.planning.goal_primitives`). ``primitives``
        limits the types; ``max_steps`` (default 3, at most 6), ``beam`` (default 2) shape the
        search; the plan has ``reached`` the target when its distance (Euclidean, between count
        vectors) is at most ``distance_tolerance``.
        """
        if m != MESH_M or isinstance(m, bool):
            raise InvalidInput(f"plans score the m = 5 distribution (one zone per vertex); got m={m!r}")
        if model != "ideal":
            raise InvalidInput(
                "plans search the ideal model (model: ideal); to simulate a step, send it to /v1/mesh/apply with model mujoco"
            )
        steps = self.default_plan_steps if max_steps is None else max_steps
        if isinstance(steps, bool) or not isinstance(steps, int) or not 1 <= steps <= self.max_plan_steps:
            raise InvalidInput(f"max_steps must be an integer in 1..{self.max_plan_steps}; got {max_steps!r}")
        width = self.plan_beam if beam is None else beam
        if isinstance(width, bool) or not isinstance(width, int) or not 1 <= width <= self.max_plan_beam:
            raise InvalidInput(f"beam must be an integer in 1..{self.max_plan_beam}; got {beam!r}")
        types = DEFAULT_PRIMITIVES if primitives is None else tuple(primitives)
        bad = [t for t in types if t not in PRIMITIVE_TYPES]
        if bad or not types:
            raise InvalidInput(f"primitives lists types among {', '.join(PRIMITIVE_TYPES)}; got {list(types)!r}")
        if not (isinstance(distance_tolerance, (int, float)) and isfinite(distance_tolerance) and distance_tolerance >= 0):
            raise InvalidInput(f"distance_tolerance must be a finite number >= 0; got {distance_tolerance!r}")
        md = self._mesh_data(vertices, faces)
        raw = np.asarray(md.vertices, dtype=np.float64)
        if raw.shape[0] > self.max_plan_vertices:
            raise PayloadTooLarge(
                f"a plan scores thousands of poses of the mesh: at most {self.max_plan_vertices:,} vertices; "
                f"got {raw.shape[0]:,} (send a coarser mesh: the distribution of a subsample is close)"
            )
        start = self._mesh(md, corners, kind, MESH_M, normal, tolerance, None, up, row_format)
        c = np.asarray(start["corners"], dtype=np.int64)
        local, basis = self._lift(raw, normal, up, row_format)
        uv = local[:, :2]
        labels, table = zone_table(self.atlas(MESH_M).strat, kind)
        targets, about, warnings = self._target_counts(target, kind, labels, table, md, c, uv, tolerance, normal, up,
                                                       row_format)
        warnings = list(start["warnings"]) + warnings
        start_counts = np.asarray(start["counts"], dtype=np.int64)
        d0 = float(distances_to(start_counts[None], targets)[0])

        def score(poses):
            checkpoint()
            bc = batch_counts(poses, c, tolerance, labels, table)
            return bc.counts, distances_to(bc.counts, targets)

        plan = search(uv, c, score, d0, types, steps, width, float(distance_tolerance), checkpoint)
        diag = float(np.hypot(*np.ptp(uv, axis=0)))
        t = DEFAULT_THICKNESS * diag if thickness is None else thickness
        if not (isinstance(t, (int, float)) and isfinite(t) and t >= 0):
            raise InvalidInput(f"thickness must be a finite number >= 0; got {thickness!r}")
        out_steps, pose = [], local
        for prim, expect, dist in zip(plan.prims, plan.poses, plan.distances):
            done = apply_ideal(pose, prim, c, float(t))
            pose = done.local
            if not np.array_equal(pose[:, :2], expect):  # the replay is the search's arithmetic
                raise AssertionError("a plan step does not replay to the pose the search scored")
            new_raw = self._lower(pose, basis, raw)
            r = self._mesh(new_raw, c.tolist(), kind, MESH_M, normal, tolerance, md.faces, up, row_format,
                           allow_coincident=True)
            out_steps.append({"primitive": prim.as_dict(), "vertices": new_raw.tolist(), "distribution": self._answer(kind, MESH_M, r),
                              "distance": dist})
        return {
            "kind": kind,
            "m": MESH_M,
            "start": self._answer(kind, MESH_M, start),
            "start_distance": d0,
            "target": about,
            "steps": out_steps,
            "distance": plan.distances[-1] if plan.distances else d0,
            "reached": bool(plan.reached),
            "distance_tolerance": float(distance_tolerance),
            "search": {"method": "beam", "beam": width, "max_steps": steps, "primitives": list(types),
                       "candidates_per_step": plan.per_step, "evaluated": plan.evaluated},
            "warnings": warnings,
        }

    def mesh_plan_picture(self, vertices, corners, *, fmt: str = "svg", title: str | None = None, **plan_args) -> bytes:
        """The plan of :meth:`plan_mesh` drawn as a strip of poses with their histograms (Fig 14)."""
        from .pictures import MAX_PICTURE_VERTICES, MAX_TITLE, _text

        if title is not None:
            title = _text(title, "title", MAX_TITLE)
        md = self._mesh_data(vertices, plan_args.get("faces"))
        panels_most = 1 + (self.default_plan_steps if plan_args.get("max_steps") is None else int(plan_args["max_steps"]))
        if len(md.vertices) * panels_most > 2 * MAX_PICTURE_VERTICES:
            raise PayloadTooLarge(
                f"a plan's picture draws at most {2 * MAX_PICTURE_VERTICES:,} vertex markers (vertices x panels); "
                f"{len(md.vertices):,} vertices in up to {panels_most} panels are more: lower max_steps or send a coarser mesh"
            )
        plan = self.plan_mesh(md, corners, **plan_args)
        normal, up, row_format = plan_args.get("normal"), plan_args.get("up"), plan_args.get("row_format")
        frames = [(np.asarray(md.vertices, dtype=np.float64), plan["start"], "start", plan["start_distance"])]
        for i, step in enumerate(plan["steps"]):
            frames.append((np.asarray(step["vertices"]), step["distribution"], _caption(i + 1, step["primitive"]), step["distance"]))
        panels = []
        for raw, dist, caption, d in frames:
            uv, _ = self._mesh_points(raw, normal, up, row_format)
            panels.append({"uv": uv, "zones": dist["zones"], "histogram": dist["histogram"], "corners": dist["corners"],
                           "caption": caption, "footer": f"distance to target {d:.3g}"})
        text = title or (f"plan to {plan['target'].get('goal', plan['target']['kind'])} ({plan['kind']}, m = 5): "
                         f"{len(plan['steps'])} steps, distance {plan['start_distance']:.3g} -> {plan['distance']:.3g}"
                         + (", reached" if plan["reached"] else ""))
        return draw_mesh_plan(panels, plan["start"]["labels"], text, fmt)


def _caption(k: int, prim: dict) -> str:
    def pt(p):
        return "(" + ", ".join(f"{x:.3g}" for x in p) + ")"

    if prim["type"] == "fold":
        return f"{k}. fold {pt(prim['line'][0])}-{pt(prim['line'][1])}"
    if prim["type"] == "flip":
        return f"{k}. flip {pt(prim['axis'][0])}-{pt(prim['axis'][1])}"
    if prim["type"] == "corner-fold":
        return f"{k}. corner p{prim['corner']} to {pt(prim['to'])}"
    return f"{k}. vertex {prim['vertex']} to {pt(prim['to'])}"
