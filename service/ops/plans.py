"""Motion plans from the real configuration: which point to move, to where, in what order."""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

from ..core.errors import InvalidInput, NotAStratum
from ..core.geometry.frames import AXES, check_up, plane_basis
from ..core.motion.plan import DEFAULT_BUDGET, Plan, Planner
from ..core.geometry.orientation import orientation_signs
from ..core.geometry.signs import encode, n_triples
from .base import NotStored, ServiceBase
from .deadline import checkpoint
from .plan_draw import FORMATS, draw_plan
from .uncertain import UncertainOps

__all__ = ["PlanOps"]


class PlanOps(UncertainOps, ServiceBase):
    def planner(self, n: int) -> Planner:
        """The planner of n points (one per stored n, built on first use)."""
        cache = self.__dict__.setdefault("_planners", {})
        if n not in cache:
            cache[n] = Planner(self.atlas(n))
        return cache[n]

    def plan(
        self,
        points,
        target: Mapping,
        movable: Sequence[int] | None = None,
        clearance: float = 0.0,
        bounds=None,
        max_steps: int | None = None,
        *,
        normal=None,
        up: str | None = None,
        row_format: str | None = None,
        budget: int = DEFAULT_BUDGET,
        noise: Mapping | None = None,
        actuation: Mapping | None = None,
        objective: str = "shortest",
        min_success: float | None = None,
        _table: bool = False,
    ) -> dict:
        """A motion plan (see the API docs of ``POST /v1/plans/motion`` for the shapes).

        ``target`` is ``{"signs": ...}`` or ``{"state": label, "kind": ...}``; ``movable`` are
        1-based points (default: all); ``bounds`` is ``[[xmin, ymin], [xmax, ymax]]`` in table
        coordinates. Waypoints come back in the input's frame and row format: 3D points keep
        their height (and a 4th column its value).

        Uncertainty (:mod:`service.ops.uncertain`): ``noise`` as classify's (how well the points
        are seen), ``actuation`` ``{"sigma": s}`` or ``{"covariance": [[a, b], [b, d]]}`` (where a
        placed point lands, around ``to``); each step then carries ``p_success`` and the plan
        ``p_success``, ``p_start``, ``method``, ``bound``. ``objective="robust"`` places every
        point where it most likely lands; ``min_success`` refuses a less probable plan.
        """
        if actuation is not None and not target:
            raise InvalidInput('actuation describes where a placed point of a plan lands: it needs a plan '
                               'target ({"signs": ...} or {"state": ..., "kind": ...})')
        q, warnings = self._points(points, normal, up, row_format)
        rows = np.asarray(points, dtype=np.float64)
        n = q.shape[0]
        if n not in self.atlases:
            raise NotStored(f"no stored stratification for n={n}; the store holds {self._held(n)}")
        atlas = self.atlases[n]
        if not (isinstance(clearance, (int, float)) and np.isfinite(clearance) and clearance >= 0):
            raise InvalidInput(f"clearance must be a finite number >= 0; got {clearance}")
        mov = None
        if movable is not None:
            bad = [p for p in movable if not (isinstance(p, int) and 1 <= p <= n)]
            if bad or not movable:
                raise InvalidInput(f"movable points are labels 1..{n}; got {list(movable)}")
            mov = sorted({p - 1 for p in movable})
        box = None
        if bounds is not None:
            b = np.asarray(bounds, dtype=np.float64)
            if b.shape != (2, 2) or not np.isfinite(b).all():
                raise InvalidInput("bounds is [[xmin, ymin], [xmax, ymax]]")
            box = (b[0, 0], b[0, 1], b[1, 0], b[1, 1])
        if max_steps is not None and (not isinstance(max_steps, int) or max_steps < 0):
            raise InvalidInput(f"max_steps must be an integer >= 0; got {max_steps}")
        targets, target_state = self._plan_targets(atlas, target)
        unc, noise_spec = self._uncertainty(noise, actuation, n, objective, min_success)
        plan = self.planner(n).plan(q, targets, mov, float(clearance), box, max_steps, budget, tick=checkpoint,
                                    uncertainty=unc, objective=objective, min_success=min_success)
        lift = _lifter(rows, q, normal, up)
        if rows.shape[1] >= 3 and not isinstance(check_up(up, normal), str) and plan.steps:
            warnings.append("the waypoints are lifted from the table plane of a tilted normal in floats; "
                            "classify them again before relying on their exact signs")
        body = self._plan_body(atlas, plan, q, lift, target_state, warnings + plan.warnings)
        body.update(self._plan_probabilities(atlas, q, plan, unc, noise_spec, objective))
        if _table:
            return body, q, plan, mov
        return body

    def plan_picture(self, points, target: Mapping, *args, fmt: str = "svg", **kwargs) -> tuple[bytes, str]:
        """(image bytes, media type) of a plan: :meth:`plan`'s arguments, ``fmt`` svg or png."""
        if fmt not in FORMATS:
            raise InvalidInput(f"format must be one of {', '.join(FORMATS)}; got {fmt!r}")
        body, q, plan, mov = self.plan(points, target, *args, _table=True, **kwargs)
        movable = range(body["n"]) if mov is None else mov
        title = (f"{body['source']} -> {body['target']}: {body['length']} crossing"
                 f"{'s' if body['length'] != 1 else ''} ({'minimal' if body['minimal'] else 'not proven minimal'})")
        return draw_plan(q, plan.waypoints, plan.steps, movable, title, fmt), FORMATS[fmt]

    def _plan_targets(self, atlas, target: Mapping):
        n = atlas.n
        if target.get("signs") is not None:
            signs = target["signs"]
            if not isinstance(signs, str) or len(signs) != n_triples(n):
                raise InvalidInput(
                    f"the target has {len(signs) if isinstance(signs, str) else 'no'} signs; the configuration "
                    f"has n={n} points ({n_triples(n)} signs)")
            try:
                _, index = self.lookup(signs)
            except NotAStratum as exc:
                raise InvalidInput(f"target: {exc}") from None
            return np.asarray([index]), None
        if target.get("state") is not None:
            kind = target.get("kind") or "sn"
            if kind not in atlas.strat.states:
                raise InvalidInput(f"unknown state kind {kind!r} for n={n}; kinds: {', '.join(atlas.strat.states)}")
            code = self._code_for(target["state"], n, "the target state")
            try:
                members = atlas.members(kind, code)
            except NotAStratum as exc:
                raise InvalidInput(f"target: {exc}") from None
            return members, {"kind": kind, "label": self._signs(code, n)}
        raise InvalidInput("the target needs 'signs' or 'state' (with 'kind')")

    def _plan_body(self, atlas, plan: Plan, q, lift, target_state, warnings) -> dict:
        n = atlas.n
        steps, waypoints = [], []
        for s, w in zip(plan.steps, plan.waypoints):
            crosses = None
            if s.triple is not None:
                crosses = {"triple": [i + 1 for i in s.triple], "alignment": s.alignment}
            before = lift(s.move, np.asarray(s.start))
            after = lift(s.move, np.asarray(s.end))
            steps.append({
                "move": s.move + 1,
                "from": before.tolist(),
                "to": after.tolist(),
                "crosses": crosses,
                "reposition": s.triple is None,
                "signs": self._signs(s.code, n),
                "p_success": plan.success[len(steps)][0] if plan.success else 1.0,
                "bound": plan.success[len(steps)][1] if plan.success else 0.0,
            })
            waypoints.append(lift.configuration(w).tolist())
        last = plan.steps[-1].code if plan.steps else None
        source = self._signs(encode(orientation_signs(q)), n)
        return {
            "n": n,
            "source": source,
            "target": self._signs(last, n) if last is not None else source,
            "target_state": target_state,
            "length": plan.length,
            "minimal": plan.minimal,
            "shortest": plan.shortest,
            "steps": steps,
            "waypoints": waypoints,
            "clearance": plan.clearance,
            "start_clearance": plan.start_clearance,
            "distance": plan.distance,
            "warnings": warnings,
        }


class _Lifter:
    """Table coordinates of moved points back to the input's rows: the same frame and row
    format; a moved 3D point keeps its height (and a 4th column its value)."""

    def __init__(self, rows: np.ndarray, q: np.ndarray, normal, up):
        self.rows, self.q = rows, q
        self.dim = rows.shape[1]
        self.frame = check_up(up, normal) if self.dim >= 3 else "z"
        self.basis = plane_basis(self.frame) if self.dim >= 3 else None

    def __call__(self, i: int, y: np.ndarray) -> np.ndarray:
        if self.dim == 2:
            return np.asarray(y, dtype=np.float64)
        out = self.rows[i].copy()
        if np.array_equal(y, self.q[i]):
            return out
        if isinstance(self.frame, str):
            (cu, su), (cv, sv) = AXES[self.frame]
            out[cu], out[cv] = su * y[0], sv * y[1]  # a coordinate selection: exact
        else:
            out[:3] += (y[0] - self.q[i][0]) * self.basis[0] + (y[1] - self.q[i][1]) * self.basis[1]
        return out

    def configuration(self, W: np.ndarray) -> np.ndarray:
        if self.dim == 2:
            return np.asarray(W, dtype=np.float64)
        return np.stack([self(i, W[i]) for i in range(len(W))])


def _lifter(rows, q, normal, up) -> _Lifter:
    return _Lifter(rows, q, normal, up)
