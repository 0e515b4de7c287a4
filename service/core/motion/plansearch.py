"""The search of a motion plan: A* over geometric states, one single-point placement at a time.

:class:`~service.core.motion.plan.Planner` validates a request, computes the combinatorial distances
and hands them here. A node is a configuration and its stratum; its successors cross one
allowed wall towards the target (phase 0), reposition a point inside its cell (0 cost), or
cross away from the target (phase 1). A placement (:func:`~service.core.motion.movecells.pick`) is
accepted only when the exact signs of the new configuration are the expected ones.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass, field
from math import log

import numpy as np

from ..geometry.orientation import orientation_signs
from .movecells import incident, pick
from .robust import robust_point, step_success
from .planverify import middle_exact

__all__ = ["DEFAULT_MARGIN"]

#: the relative clearance a waypoint aims for (when the cell allows) beyond the one required
DEFAULT_MARGIN = 0.05
_SLACK = 1e-9  # float safety factor on the required clearance
_MAX_REPOSITIONS = 2  # in a row


@dataclass(eq=False)
class _Node:
    X: np.ndarray
    signs: np.ndarray
    index: int
    g: int
    steps: int
    parent: "_Node | None"
    move: int
    pos: int  # triple position crossed; -1 for a reposition or the start
    reps: int
    gens: list = field(default_factory=list)
    logp: float = 0.0  # log success probability of the steps so far (robust searches only)
    success: tuple | None = None  # (p, bound) of the step into this node (robust searches only)
    reps_done: bool | None = None  # whether its repositions were ranked (robust searches only)


class _Search:
    def __init__(self, planner, X0, signs, src, targets, dist, mov, clearance, box, scale, max_steps, budget):
        self.p = planner
        self.adj = planner.atlas._adj
        self.edge_ok = planner.edge_flags(mov)
        self.dist = dist
        self.targets = set(targets.tolist())
        self.mov = mov
        self.required = clearance * (1 + _SLACK) + _SLACK
        self.goal = max(clearance, DEFAULT_MARGIN) * (1 + _SLACK) + _SLACK
        self.box, self.scale, self.max_steps, self.budget = box, scale, max_steps, budget
        self.attempts = 0
        self.tick = None
        self.best: dict = {}
        self.root = _Node(X0, signs, src, 0, 0, None, -1, -1, 0)
        self.robust = None  # an Uncertainty: place each point where it most likely lands

    def why(self) -> str:
        out = f"no single-point plan found after {self.attempts} placements"
        if self.attempts >= self.budget:
            out += " (the search budget)"
        extra = []
        if self.required > 2 * _SLACK:
            extra.append("clearance")
        if self.max_steps is not None:
            extra.append("max_steps")
        if extra:
            out += f"; a smaller {' or a larger '.join(extra)} may allow one"
        return out

    def run(self) -> _Node | None:
        """A* (minimal crossings first) within a share of the budget, then a weighted search
        (w = 4: towards the target greedily, not minimal) with what is left."""
        root = self.root
        if root.index in self.targets:
            return root
        found = self._search(1, self.attempts + max(1, self.budget // 3))
        if found is None and self.attempts < self.budget:
            self.best = {}
            self.root = root = _Node(root.X, root.signs, root.index, 0, 0, None, -1, -1, 0)
            found = self._search(4, self.budget)
        return found

    def _search(self, w: int, budget: int) -> _Node | None:
        root = self.root
        heap = [(w * self.dist[root.index], 0, 0, 0, 0, root)]
        seq = 1
        while heap and self.attempts < budget:
            key, ng, st, _, phase, node = heapq.heappop(heap)
            if not node.gens:
                node.gens = [self._successors(node, 0), self._successors(node, 1)]
            child = next(node.gens[phase], None)
            if child is None:
                if phase == 0:  # away from the target: one crossing, and a bound w higher if exact
                    heapq.heappush(heap, (key + 1 + (w if self.dist.exact else 0), ng, st, seq, 1, node))
                    seq += 1
                continue
            heapq.heappush(heap, (key, ng, st, seq, phase, node))
            seq += 1
            if child.index in self.targets:
                return child
            ck = child.g + w * self.dist[child.index]
            heapq.heappush(heap, (ck, -child.g, child.steps, seq, 0, child))
            seq += 1
        return None

    def _successors(self, node: _Node, phase: int):
        self.dist.around(node.index)
        d = self.dist[node.index]
        # towards the target (d - 1), then away: d + 1 for exact distances, d or d + 1 for a
        # lower bound (which two adjacent strata may share)
        want, least = (d - 1, d - 1) if phase == 0 else (d + 1, d + 1 if self.dist.exact else d)
        order = sorted(self.mov, key=lambda m: (m != node.move, m))
        for v, e in self.adj[node.index]:
            if not self.edge_ok[e] or not max(least, 0) <= self.dist[v] <= want:
                continue
            if self.max_steps is not None and node.steps + 1 + self.dist[v] > self.max_steps:
                continue
            pos = self.p._edge_pos[e]
            tri = self.p._triples[pos]
            for m in order:
                if m in tri:
                    child = self._place(node, m, pos, v)
                    if child is not None:
                        yield child
        if phase == 1 or len(self.mov) < 2 or node.reps >= _MAX_REPOSITIONS:
            return
        if self.max_steps is not None and node.steps + 1 + d > self.max_steps:
            return
        for m in order:
            if node.pos < 0 and m == node.move:
                continue
            child = self._place(node, m, -1, node.index)
            if child is not None:
                yield child

    def _place(self, node: _Node, m: int, pos: int, v: int, start=None) -> _Node | None:
        self.attempts += 1
        if self.tick is not None and self.attempts % 32 == 0:
            self.tick()
        expect = node.signs.copy()
        if pos >= 0:
            expect[pos] = -expect[pos]
        inc = incident(self.p.n, m)
        want = [int(expect[q]) for q, _, _ in inc]
        X = node.X.copy()

        def exact(y) -> bool:
            X[m] = y
            if not (orientation_signs(X) == expect).all():
                return False
            # n = 3 only (no other triple guards it): the segment must not pass through a point
            return pos < 0 or self.p.n > 3 or _middle(node.X, X, m, self.p._triples[pos]) >= 0

        goal = self.goal if pos >= 0 else None
        y = succ = None
        if self.robust is not None:
            found = robust_point(node.X, m, want, self.box, self.robust, self.required, self.scale, exact, start)
            if found is not None:
                y, succ = found
        if y is None:
            y = pick(node.X, m, want, self.box, self.scale, self.required, goal, exact)
        if y is None:
            return None
        X[m] = y
        if pos < 0 and (X[m] == node.X[m]).all():
            return None
        g = node.g + (pos >= 0)
        # one movable point: its position inside a cell changes nothing that follows
        key = v if len(self.mov) == 1 else X.tobytes()
        if self.best.get(key, 1 << 30) <= g:
            return None
        self.best[key] = g
        child = _Node(X, expect, v, g, node.steps + 1, node, m, pos, 0 if pos >= 0 else node.reps + 1)
        if self.robust is not None:
            child.success = succ if succ is not None else step_success(X, m, self.robust)
            p = child.success[0]
            child.logp = node.logp + (log(p) if p > 0 else -1e300)
        return child


def _middle(before, after, m: int, tri) -> int:
    """The point of ``tri`` between the other two where m's segment crosses their line (-1 if it
    passes through one of them): in floats when clearly decided, else exactly."""
    u, v = [t for t in tri if t != m]
    a, b = np.asarray(before, dtype=np.float64), np.asarray(after, dtype=np.float64)
    pu, pv, x0, x1 = a[u], a[v], a[m], b[m]
    d0 = (pv[0] - pu[0]) * (x0[1] - pu[1]) - (pv[1] - pu[1]) * (x0[0] - pu[0])
    d1 = (pv[0] - pu[0]) * (x1[1] - pu[1]) - (pv[1] - pu[1]) * (x1[0] - pu[0])
    if d0 != d1:
        x = x0 + (d0 / (d0 - d1)) * (x1 - x0)
        lam = float((x - pu) @ (pv - pu) / ((pv - pu) @ (pv - pu)))
        if min(abs(lam), abs(lam - 1)) > 1e-6:
            return m if 0 < lam < 1 else (u if lam < 0 else v)
    return middle_exact(before, after, m, tri)
