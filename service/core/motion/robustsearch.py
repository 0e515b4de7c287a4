"""The search of a robust plan: the fewest crossings first, then the most probable steps.

A uniform-cost search over the same geometric states as :mod:`.plansearch`, ordered by
(crossings + distance to the target, -log of the success probability so far). A node's
successors (a crossing towards the target, a reposition inside a cell, or a crossing away) are
ranked before any is placed, by the radius of the largest disc their cell holds in the whitened
metric of the placement's covariance (:func:`~.robust.deepest`: the disc's mass
1 - exp(-r^2 / 2) is a lower bound of the probability at its centre); a node comes back to the
queue with the estimated cost of its next successor, so that unlikely successors are placed only
when nothing better is left. Each placement is then :func:`~.robust.robust_point` (the exact
mass maximised), and a plan is returned when a target node is taken from the queue: among the
plans it has placed, the most probable of the fewest crossings. Past its share of the budget
the greedy search of :class:`~.plansearch._Search` finishes (still with robust placements).
"""

from __future__ import annotations

import heapq
from math import exp, log

from .movecells import incident
from .plansearch import _MAX_REPOSITIONS, _Node, _Search
from .robust import cell_halfplanes, deepest, probe_cov, whiten, with_box

__all__ = ["RobustSearch"]

_NEVER = 1e300
#: costs are compared in steps of this size (probability ratios within 0.1 % count as equal, and
#: the deeper node goes first among equals, so that wide cells do not make the search breadth-first)
_QUANTUM = 1e-3
_LIKELY = -log(0.99)  # below this estimated cost a crossing needs no reposition before it
_LATER = (2, _NEVER, -1, -1, -1, None)  # the marker of the successors ranked only when needed


def _q(cost: float) -> int:
    return int(min(cost, 1e12) / _QUANTUM)


def _cost(radius: float) -> float:
    """-log of the disc's mass 1 - exp(-r^2/2): the estimated cost of a placement."""
    q = exp(-0.5 * radius * radius)
    return -log(1.0 - q) if q < 1.0 else _NEVER


class RobustSearch(_Search):
    def __init__(self, *args):
        super().__init__(*args)
        self.L = None

    def run(self) -> _Node | None:
        self.L = whiten(probe_cov(self.robust))
        return super().run()

    def _search(self, w: int, budget: int) -> _Node | None:
        if w != 1:
            return super()._search(w, budget)
        root = self.root
        root.logp = 0.0
        seq = 0
        heap = [(self.dist[root.index], 0, 0, seq, root)]
        best_goal = None
        while heap and self.attempts < budget:
            f, _, _, _, node = heapq.heappop(heap)
            if node.index in self.targets and node is not root:
                return node
            if not node.gens:
                node.gens = self._ranked(node)
            child = None
            while node.gens:
                cand = node.gens.pop(0)
                if cand is _LATER:
                    node.gens = self._ranked(node, later=True)
                    continue
                df, est, m, pos, v, start = cand
                child = self._place(node, m, pos, v, start)
                if child is not None:
                    break
            if node.gens:  # back in the queue at the estimated cost of its next successor
                seq += 1
                nxt = node.gens[0]
                heapq.heappush(heap, (self.dist[node.index] + node.g + nxt[0], _q(-node.logp + nxt[1]), -node.g, seq, node))
            if child is None:
                continue
            seq += 1
            ck = child.g + self.dist[child.index]
            heapq.heappush(heap, (ck, _q(-child.logp), -child.g, seq, child))
            if child.index in self.targets and (best_goal is None or (ck, -child.logp) < best_goal[0]):
                best_goal = ((ck, -child.logp), child)
        return None if best_goal is None else best_goal[1]

    def _ranked(self, node: _Node, later: bool = False) -> list:
        """(df, estimated cost, m, pos, v, start) for the successors of ``node``, best first: df is
        what it adds to crossings + distance (0 towards the target and for a reposition, 2 away).
        First the crossings towards the target; repositions too when none of those is likely
        (p < 0.99); the rest (``later``) only once those are used up."""
        d = self.dist[node.index]
        towards, away = [], []
        for v, e in self.adj[node.index]:
            if not self.edge_ok[e] or self.dist[v] not in (d - 1, d + 1):
                continue
            if self.max_steps is not None and node.steps + 1 + self.dist[v] > self.max_steps:
                continue
            pos = self.p._edge_pos[e]
            for m in self.p._triples[pos]:
                if m in self.mov:
                    (towards if self.dist[v] == d - 1 else away).append((0 if self.dist[v] == d - 1 else 2, m, pos, v))
        reps = []
        if len(self.mov) >= 2 and node.reps < _MAX_REPOSITIONS and not (
                self.max_steps is not None and node.steps + 1 + d > self.max_steps):
            reps = [(0, m, -1, node.index) for m in self.mov if not (node.pos < 0 and m == node.move)]
        if later:
            return self._estimate(node, away + (reps if node.reps_done is False else []))
        first = self._estimate(node, towards)
        node.reps_done = False
        if not first or first[0][1] > _LIKELY:
            first = sorted(first + self._estimate(node, reps), key=lambda c: (c[0], c[1]))
            node.reps_done = True
        return first + [_LATER]

    def _estimate(self, node: _Node, cands) -> list:
        ranked = []
        for df, m, pos, v in cands:
            expect = node.signs.copy()
            if pos >= 0:
                expect[pos] = -expect[pos]
            want = [int(expect[q]) for q, _, _ in incident(self.p.n, m)]
            found = deepest(with_box(cell_halfplanes(node.X, m, want), self.box), self.L, node.X[m])
            if found is None:
                continue
            start, radius = found
            # a reposition costs a step too: rank it behind a crossing of the same estimate
            ranked.append((df, _cost(radius) + (_QUANTUM if pos < 0 else 0.0), m, pos, v, start))
        ranked.sort(key=lambda c: (c[0], c[1]))
        return ranked
