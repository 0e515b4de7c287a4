"""Motion plans: single-point moves taking a real configuration into a target stratum or state.

A plan moves one point at a time along a straight segment while the others stand still. Moving
p changes only the signs of the triples containing p, each an affine function of p's position
(:mod:`service.core.motion.movecells`), so along a one-point segment every determinant is linear in the
segment's parameter: a determinant with the same strict sign at both ends never vanishes on the
segment, one with opposite signs vanishes exactly once. A step is therefore planned by picking
a point of the cell that differs from p's current cell in the one wall to cross, and it crosses
exactly that wall, once, at a point on no other wall. A *reposition* moves p inside its own cell
(no sign changes): it moves the lines through p, which can open a crossing for another point.

The search is A* over geometric states (a configuration and its stratum), each crossing costing
1 and each reposition 0, with the exact combinatorial distance to the target as the heuristic:
breadth-first over the stored adjacencies restricted to walls containing a movable point
(:func:`crossing_distances`). Crossings towards the target are tried first, then repositions,
then crossings away from it. A plan is ``minimal`` when its number of crossings equals that
combinatorial shortest length (no plan under the same movable points can cross fewer walls).

Every waypoint is an exact float configuration (moved points snapped to short dyadic
coordinates); fixed points are copied bit for bit. :func:`verify_step` and :func:`verify_plan`
re-check a plan with rational arithmetic alone.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np

from ..errors import InvalidInput, NoPath, NoPlan
from ..geometry.orientation import orientation_signs
from ..geometry.signs import decode_many, encode, n_triples, triples
from ..graph.atlas import Atlas, alignment
from .distoracle import ListDistances, target_distances
from .movecells import cell_exists, far_box, incident, infeasible_core
from .plansearch import DEFAULT_MARGIN, _middle, _Node, _Search
from .planverify import verify_plan, verify_step
from .robust import Uncertainty, step_success
from .robustsearch import RobustSearch

__all__ = [
    "Step",
    "Plan",
    "Planner",
    "crossing_distances",
    "relative_clearance",
    "verify_step",
    "verify_plan",
    "DEFAULT_MARGIN",
    "DEFAULT_BUDGET",
    "OBJECTIVES",
]

#: what a plan optimises: the fewest crossings, or that and then the success probability
OBJECTIVES = ("shortest", "robust")

#: placement attempts (crossings and repositions tried) before the search gives up
DEFAULT_BUDGET = 1500
_PRECHECK = 16  # exact cell checks before the search for at most this many targets


@dataclass(frozen=True)
class Step:
    """One straight move of point ``move`` (0-based) from ``start`` to ``end``.

    ``triple`` (sorted, 0-based) is the wall crossed and ``middle`` the point lying between the
    other two at the crossing; both None for a reposition. ``code`` is the stratum after it."""

    move: int
    start: tuple[float, float]
    end: tuple[float, float]
    triple: tuple[int, int, int] | None
    middle: int | None
    code: int

    @property
    def alignment(self) -> str | None:
        return None if self.triple is None else alignment(self.triple, self.middle)


@dataclass(frozen=True)
class Plan:
    """A verified sequence of steps; ``waypoints[i]`` is the configuration after step i."""

    steps: list[Step]
    waypoints: list[np.ndarray]
    shortest: int
    clearance: float
    start_clearance: float
    distance: float
    attempts: int
    warnings: list[str] = field(default_factory=list)
    #: (p, bound) per step: the probability that it lands in its planned cell (1, 0 when exact)
    success: list[tuple[float, float]] = field(default_factory=list)
    method: str = "deterministic"

    @property
    def p_success(self) -> float:
        """The product of the steps' probabilities (each step from its planned start)."""
        return float(np.prod([p for p, _ in self.success])) if self.success else 1.0

    @property
    def bound(self) -> float:
        """|p_success - the product of the exact masses| <= bound (each factor in [0, 1])."""
        return float(sum(b for _, b in self.success))

    @property
    def length(self) -> int:
        return sum(1 for s in self.steps if s.triple is not None)

    @property
    def minimal(self) -> bool:
        return self.length == self.shortest


def _csr(atlas: Atlas, movable) -> tuple[np.ndarray, np.ndarray]:
    """(indptr, neighbours) of the adjacency restricted to walls with a movable point."""
    indptr, nbr = atlas._indptr, atlas._nbr
    if movable is None or len(set(movable)) == atlas.n:
        return indptr, nbr
    keep = atlas.movable_edges(movable)[atlas._nbr_edge]
    src = np.repeat(np.arange(atlas.n_strata), np.diff(indptr))
    counts = np.bincount(src[keep], minlength=atlas.n_strata)
    return np.concatenate([[0], np.cumsum(counts)]), nbr[keep]


def crossing_distances(atlas: Atlas, targets, movable=None, csr=None) -> np.ndarray:
    """(S,) fewest wall crossings from each stratum to any of ``targets`` (stratum indices), each
    crossing a wall whose triple contains a ``movable`` point (0-based; None: all); -1 where no
    sequence reaches a target. Breadth-first, one vectorised gather per level."""
    indptr, nbr = csr if csr is not None else _csr(atlas, movable)
    dist = np.full(atlas.n_strata, -1, dtype=np.int64)
    front = np.unique(np.asarray(list(targets), dtype=np.int64))
    dist[front] = 0
    level = 0
    while front.size:
        level += 1
        starts = indptr[front]
        counts = indptr[front + 1] - starts
        offsets = np.repeat(starts - np.cumsum(counts) + counts, counts)
        nb = nbr[offsets + np.arange(int(counts.sum()))]
        nb = nb[dist[nb] < 0]
        dist[nb] = level
        front = np.flatnonzero(dist == level)  # O(S) per level, cheaper than sorting nb
    return dist


def relative_clearance(X, scale: float) -> np.ndarray:
    """(..., C(n,3)) smallest height of each triple's triangle over ``scale`` (floats)."""
    X = np.asarray(X, dtype=np.float64)
    t = np.asarray(triples(X.shape[-2]), dtype=np.intp)
    a, b, c = X[..., t[:, 0], :], X[..., t[:, 1], :], X[..., t[:, 2], :]
    det = np.abs((b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0]))
    side = np.maximum.reduce([np.hypot(*np.moveaxis(b - a, -1, 0)), np.hypot(*np.moveaxis(c - a, -1, 0)),
                              np.hypot(*np.moveaxis(c - b, -1, 0))])
    return det / side / scale


class Planner:
    """Motion plans over one stratification; caches the distance arrays of recent targets."""

    def __init__(self, atlas: Atlas, cache: int = 64):
        self.atlas = atlas
        self.n = atlas.n
        self._cache: OrderedDict = OrderedDict()
        self._size = cache
        self._edge_pos = np.asarray(atlas.strat.edge_triple, dtype=np.int64).tolist()
        self._triples = triples(self.n)

    def _lru(self, key, make):
        hit = self._cache.get(key)
        if hit is None:
            hit = self._cache[key] = make()
            if len(self._cache) > self._size:
                self._cache.popitem(last=False)
        else:
            self._cache.move_to_end(key)
        return hit

    def edges_for(self, movable: tuple[int, ...]):
        """(CSR of the allowed adjacency, allowed-edge list) for these movable points."""
        return self._lru(("edges", movable), lambda: (_csr(self.atlas, movable), self.edge_flags(movable)))

    def edge_flags(self, movable: tuple[int, ...]):
        """Per edge, whether these movable points may cross it (the atlas's cached mask: a list,
        or at n = 7 the array itself)."""
        return self.atlas._movable(movable)[1]

    def distances(self, targets: np.ndarray, movable: tuple[int, ...]) -> np.ndarray:
        """:func:`crossing_distances` as a list, cached for recent (targets, movable)."""
        key = ("dist", np.asarray(targets, dtype=np.int64).tobytes(), movable)
        csr = self.edges_for(movable)[0]
        return self._lru(key, lambda: crossing_distances(self.atlas, targets, movable, csr).tolist())

    def oracle(self, targets: np.ndarray, movable: tuple[int, ...]):
        """The distances the search reads (:mod:`service.core.motion.distoracle`), cached for
        recent targets: read off the atlas's distance table when it has one (exact with every
        point movable, else a lower bound), else a breadth-first search over the allowed walls."""
        every = len(movable) == self.n
        key = ("oracle", np.asarray(targets, dtype=np.int64).tobytes(), every)
        found = self._lru(key, lambda: target_distances(self.atlas, targets, every))
        return ListDistances(self.distances(targets, movable)) if found is None else found

    def plan(self, points, targets, movable=None, clearance: float = 0.0, box=None,
             max_steps: int | None = None, budget: int = DEFAULT_BUDGET, tick=None,
             uncertainty: Uncertainty | None = None, objective: str = "shortest",
             min_success: float | None = None) -> Plan:
        """A plan from ``points`` (n, 2) floats into any of ``targets`` (stratum indices).

        ``movable``: 0-based points that may move (None: all); ``clearance``: every point placed
        keeps at least this relative distance (smallest triangle height over the bounding-box
        diagonal of ``points``) from every wall through it; ``box`` (x0, y0, x1, y1): where points
        may go (default: the bounding box grown by its diagonal); ``max_steps``: at most this many
        steps; ``tick``: called every few placements (a request's deadline check may raise
        there). ``uncertainty`` (:class:`~service.core.motion.robust.Uncertainty`): each step's success
        probability is reported; ``objective="robust"`` places every point where it most likely
        lands in its cell and prefers, among the plans of the shortest length found, the most
        probable; ``min_success`` refuses a plan below it (NoPlan reason ``success``). Raises
        :class:`NoPlan` (or :class:`InvalidInput` for bad arguments)."""
        atlas, n = self.atlas, self.n
        X0 = np.array(points, dtype=np.float64)
        if X0.shape != (n, 2) or not np.isfinite(X0).all():
            raise InvalidInput(f"points must be {n} finite [x, y] rows")
        signs = orientation_signs(X0)
        if (signs == 0).any():
            walls = ", ".join("".join(str(i + 1) for i in self._triples[t]) for t in np.nonzero(signs == 0)[0])
            raise InvalidInput(f"the configuration lies on a wall (collinear: {walls}); move it off first")
        src = atlas.index_of(encode(signs))
        mov = tuple(range(n)) if movable is None else tuple(sorted(set(int(m) for m in movable)))
        if not mov or mov[0] < 0 or mov[-1] >= n:
            raise InvalidInput(f"movable points must be a non-empty subset of 1..{n}")
        if not (np.isfinite(clearance) and clearance >= 0):
            raise InvalidInput("clearance must be a finite number >= 0")
        if objective not in OBJECTIVES:
            raise InvalidInput(f"objective must be one of {', '.join(OBJECTIVES)}; got {objective!r}")
        unc = uncertainty if uncertainty is not None else Uncertainty()
        if objective == "robust" and not unc.any:
            raise InvalidInput('objective "robust" needs something to be robust against: give actuation '
                               '({"sigma": s} or {"covariance": [[a, b], [b, d]]}) or noise')
        if min_success is not None and not (np.isfinite(min_success) and 0 < min_success <= 1):
            raise InvalidInput(f"min_success is a probability in (0, 1]; got {min_success}")
        lo, hi = X0.min(axis=0), X0.max(axis=0)
        scale = float(np.hypot(*(hi - lo)))
        default_box = box is None
        if box is None:
            box = (lo[0] - scale, lo[1] - scale, hi[0] + scale, hi[1] + scale)
        box = tuple(float(v) for v in box)
        if len(box) != 4 or not np.isfinite(box).all() or not (box[0] < box[2] and box[1] < box[3]):
            raise InvalidInput("the box is [[xmin, ymin], [xmax, ymax]] with xmin < xmax and ymin < ymax")
        out = [i for i in range(n) if not (box[0] <= X0[i, 0] <= box[2] and box[1] <= X0[i, 1] <= box[3])]
        if out:
            raise InvalidInput("the box does not contain the points: " + ", ".join(
                f"p{i + 1} = ({X0[i, 0]:g}, {X0[i, 1]:g})" for i in out))
        targets = np.unique(np.asarray(list(targets), dtype=np.int64))
        dist = self.oracle(targets, mov)
        shortest = dist[src] if dist.exact else self._shortest(src, targets, mov)
        if shortest < 0:
            try:
                atlas.shortest_path(src, targets, movable=mov)
            except NoPath as exc:
                raise NoPlan(str(exc), exc.reason) from None
            raise NoPlan("no sequence of allowed wall crossings reaches the target", "unreachable")
        if max_steps is not None and shortest > max_steps:
            raise NoPlan(
                f"the target needs at least {shortest} wall crossing{'s' if shortest != 1 else ''} with these "
                f"movable points; max_steps is {max_steps}", "max-steps")
        start_clear = relative_clearance(X0, scale)
        fixed_ok = self._fixed_part(signs, mov)
        cands = targets[np.asarray([fixed_ok(int(self.atlas.codes[t])) for t in targets.tolist()], dtype=bool)]
        if cands.size <= _PRECHECK:
            self._check_cells(X0, cands, mov)
            if default_box and not self._cells_meet(X0, cands, mov, box):
                box = self._widen(X0, box)
                default_box = False
        args = (self, X0, signs, src, targets, dist, mov, clearance, box, scale, max_steps, budget)
        robust = unc if objective == "robust" else None
        kind = _Search if robust is None else RobustSearch
        search = kind(*args)
        search.tick, search.robust = tick, robust
        goal = search.run()
        if goal is None and default_box:
            # a needed cell may lie beyond the default box: retry where every cell reaches
            box = self._widen(X0, box)
            search = kind(*args[:8], box, *args[9:11], max(budget - search.attempts, budget // 3))
            search.tick, search.robust = tick, robust
            goal = search.run()
        if goal is None:
            if cands.size > _PRECHECK:
                self._check_cells(X0, cands, mov)
            if len(mov) == 1:
                self._explain_single(X0, cands, mov[0], box, clearance)
            raise NoPlan(search.why(), "not-found")
        plan = self._assemble(goal, X0, scale, shortest, start_clear, clearance, search.attempts)
        if unc.any:
            known = []
            node = goal
            while node.parent is not None:
                known.append(node.success)
                node = node.parent
            known.reverse()
            plan.success.extend(k if k is not None else step_success(w, s.move, unc)
                                for k, s, w in zip(known, plan.steps, plan.waypoints))
            object.__setattr__(plan, "method", unc.method)
        if min_success is not None and plan.p_success < min_success:
            worst = int(np.argmin([p for p, _ in plan.success])) if plan.success else None
            raise NoPlan(
                f"the most probable plan found reaches the target with probability {plan.p_success:.4g} "
                f"< min_success {min_success:g}"
                + ("" if worst is None else f"; step {worst + 1} (p{plan.steps[worst].move + 1}) limits it at "
                   f"{plan.success[worst][0]:.4g}")
                + ("" if objective == "robust" else '; objective "robust" may find a more probable one'),
                "success", best=plan.p_success, step=None if worst is None else worst + 1,
                p_step=None if worst is None else plan.success[worst][0])
        return plan

    def _shortest(self, src: int, targets: np.ndarray, mov) -> int:
        """The exact fewest crossings over the walls ``mov`` may cross (a search), -1 if none."""
        try:
            return self.atlas.shortest_path(src, targets, movable=mov).length
        except NoPath:
            return -1

    def _fixed_part(self, signs, mov):
        """code -> whether it agrees with ``signs`` on every triple without a movable point."""
        t = n_triples(self.n)
        mask = sum(1 << (t - 1 - q) for q, tri in enumerate(self._triples) if not set(tri) & set(mov))
        want = encode(signs) & mask
        return lambda code: (code & mask) == want

    @staticmethod
    def _widen(X0, box):
        wide = far_box(X0)
        return (min(box[0], wide[0]), min(box[1], wide[1]), max(box[2], wide[2]), max(box[3], wide[3]))

    def _cells_meet(self, X0, cands, mov, box) -> bool:
        """Whether some target's cells (lines through fixed pairs) all meet the box."""
        for w in decode_many(self.atlas.codes[cands], self.n):
            ok = True
            for p in mov:
                inc = incident(self.n, p)
                among = [i for i, (_, u, v) in enumerate(inc) if u not in mov and v not in mov]
                if among and not cell_exists(X0, p, [int(w[q]) for q, _, _ in inc], box, among=among):
                    ok = False
                    break
            if ok:
                return True
        return False

    def _check_cells(self, X0, cands, mov) -> None:
        """NoPlan unless some target puts every movable point in a cell that the lines through
        pairs of fixed points really have (exact; a necessary condition)."""
        want = decode_many(self.atlas.codes[cands], self.n)
        first = None
        for w in want:
            bad = None
            for p in mov:
                inc = incident(self.n, p)
                among = [i for i, (_, u, v) in enumerate(inc) if u not in mov and v not in mov]
                wp = [int(w[q]) for q, _, _ in inc]
                if len(among) >= 2 and not cell_exists(X0, p, wp, None, among=among):
                    bad = (p, wp, among)
                    break
            if bad is None:
                return
            first = first or bad
        p, wp, among = first
        fixed = [i for i in range(self.n) if i not in mov]
        core = infeasible_core(X0, p, wp, among)
        inc = incident(self.n, p)
        names = ", ".join(f"d{''.join(str(i + 1) for i in self._triples[inc[c][0]])} {'>' if wp[c] > 0 else '<'} 0"
                          for c in core)
        what = "the target" if len(want) == 1 else "every member of the target state that keeps the fixed signs"
        raise NoPlan(
            f"with {', '.join(f'p{i + 1}' for i in fixed)} fixed where they are, {what} needs p{p + 1} in a cell "
            f"that the lines through pairs of the fixed points do not bound: {names} cannot hold together",
            "no-cell")

    def _assemble(self, goal: _Node, X0, scale, shortest, start_clear, clearance, attempts) -> Plan:
        chain = []
        node = goal
        while node.parent is not None:
            chain.append(node)
            node = node.parent
        chain.reverse()
        steps, waypoints, prev = [], [], X0
        touched: set[int] = set()
        for c in chain:
            a, b = prev[c.move], c.X[c.move]
            tri = mid = None
            if c.pos >= 0:
                tri = self._triples[c.pos]
                mid = _middle(prev, c.X, c.move, tri)
            steps.append(Step(c.move, (float(a[0]), float(a[1])), (float(b[0]), float(b[1])), tri, mid,
                              int(self.atlas.codes[c.index])))
            waypoints.append(c.X)
            touched.add(c.move)
            prev = c.X
        clear = float(relative_clearance(np.stack(waypoints), scale).min()) if waypoints else float(start_clear.min())
        dist = float(sum(np.hypot(s.end[0] - s.start[0], s.end[1] - s.start[1]) for s in steps))
        warnings = []
        low = [t for t in np.nonzero(start_clear < clearance)[0].tolist() if not touched.intersection(self._triples[t])]
        if low:
            names = ", ".join("d" + "".join(str(i + 1) for i in self._triples[t]) for t in low)
            warnings.append(f"the plan moves no point of {names}, whose clearance in the start is already below "
                            f"{clearance:g} (smallest {float(start_clear[low].min()):.3g}); every waypoint keeps it")
        return Plan(steps, waypoints, shortest, clear, float(start_clear.min()), dist, attempts, warnings)

    def _explain_single(self, X0, cands, p, box, clearance) -> None:
        """NoPlan saying why point p alone cannot reach any target whose cell exists."""
        inc = incident(self.n, p)
        want = decode_many(self.atlas.codes[cands], self.n)
        others = ", ".join(f"p{i + 1}" for i in range(self.n) if i != p)
        what = "the target's signs" if len(cands) == 1 else "the signs of a member of the target state"
        if not any(cell_exists(X0, p, [int(w[q]) for q, _, _ in inc], box) for w in want):
            raise NoPlan(f"with {others} fixed where they are, every position of p{p + 1} with {what} lies "
                         "outside the box", "bounds")
        raise NoPlan(f"with {others} fixed where they are, no position of p{p + 1} with {what} (or on the way "
                     f"there) keeps clearance {clearance:g} from every wall through it", "clearance")
