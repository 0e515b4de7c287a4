"""Shortest transitions over one stratification: A* over strata, BFS over a kind's quotient graph.

:class:`Search` is the search half of :class:`service.core.graph.atlas.Atlas` (which inherits it): it
reads the atlas's compact adjacency (``_adj``, CSR rows), its movable-edge masks and its state
indices, and never changes them. The heuristic over strata is the Hamming distance to the target
set: every wall crossing flips exactly one sign, so it is consistent and the first path popped at
a target is a shortest one. With a :class:`~service.core.graph.bounds.SubsetBound` attached
(:meth:`Search.use_subset_bound`, the served n = 7 atlas) a single target uses that stronger
consistent bound instead. With a per-orbit distance table (a stratification held per orbit,
:mod:`service.core.graph.distances`) a single target with nothing avoided and every point movable is
not searched at all: the path is read off the table; so is a shortest path over an orbit kind
(:mod:`service.core.graph.orbitpaths`) under the same conditions.

Each search first deepens: a depth-first search within a budget, entering only nodes whose bound
fits the budget left (neighbours in ascending order). The first budget is h(source): a path
found then is a shortest one. To one stratum the budget grows by 2 (paths have the parity of the
Hamming distance) twice more; then A* runs. To a set of targets (a state's members) one budget
is tried, aimed at the members nearest in Hamming distance, whose bound is cheap; A* then uses
the minimum over all members.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np

from ..errors import NoPath
from ..geometry.signs import n_triples
from .csr import _LIST_ARCS, _ListRows, _Rows
from .orbitpaths import orbit_state_path

__all__ = ["ORBIT_KINDS", "Path", "Search"]

#: state kinds whose states are orbits of a group of relabellings (see service.core.strata.states)
ORBIT_KINDS = frozenset({"sn", "cyclic"})


@dataclass(frozen=True)
class Path:
    """A shortest transition: ``steps`` are (node, edge) pairs, edge -1 for the start.

    Over strata a node is a stratum index and an edge an index into the stratification's edges.
    Over a state kind a node is a state index (into :meth:`Atlas.state_labels`) and the edge is
    the lowest-numbered allowed stratum adjacency that realises the step.
    """

    steps: list[tuple[int, int]]
    expanded: int

    @property
    def length(self) -> int:
        return len(self.steps) - 1


class Search:
    """Shortest paths; mixed into :class:`~service.core.graph.atlas.Atlas`."""

    #: the subset bound used for single targets (None: the Hamming distance)
    _bound = None
    #: the per-orbit distance table (:class:`~service.core.graph.distances.OrbitDistances`), which
    #: answers a single target when nothing is avoided and every point may move
    _distances = None
    #: bounds tried by iterative deepening before A* (to one target: h, h + 2, h + 4)
    _deepenings = 3

    def use_subset_bound(self, sub) -> None:
        """Search single targets with :class:`~service.core.graph.bounds.SubsetBound` built from the
        (n - 1)-point atlas ``sub`` (memory: 2 bytes per stratum and point, K^2 / 4 bytes)."""
        from .bounds import SubsetBound

        self._bound = SubsetBound(self, sub)

    def shortest_path(
        self,
        source: int,
        targets,
        *,
        movable=None,
        avoid=None,
        codes=None,
    ) -> Path:
        """A shortest sequence of wall crossings from stratum ``source`` to any of ``targets``.

        ``movable``: 0-based points allowed to move; every crossing's triple must contain one
        (None: all). ``avoid``: stratum indices the path may not visit. ``codes``: the codes of
        ``targets`` (ascending indices) when the caller has them, e.g. from
        :meth:`member_codes`. Raises :class:`NoPath`.

        (Avoiding every internal stratum is never useful: a wall crossing out of a stratum in
        convex position always puts the middle point of the wall inside the hull of the others.)
        """
        targets = np.asarray(targets if isinstance(targets, np.ndarray) else list(targets), dtype=np.int64)
        if targets.ndim != 1 or not (np.diff(targets) > 0).all():  # members() come sorted
            targets, codes = np.unique(targets), None
        # the avoided strata as a set and a mask of the targets: no array of every stratum per
        # query (1.2 M at n = 7), and no mask at all when nothing is avoided
        blocked = set() if avoid is None else set(int(x) for x in avoid)
        if blocked:
            hit = np.isin(targets, np.fromiter(blocked, dtype=np.int64, count=len(blocked)))
        else:
            hit = np.zeros(min(targets.size, 1), dtype=bool)
        self._check_ends(int(source) in blocked, targets, hit, "stratum", "strata")
        if blocked:
            targets = targets[~hit]
            codes = None if codes is None else codes[~hit]
        edge_ok = None
        if movable is not None:
            edge_ok = self._movable(movable)[1]
            self._check_fixed(source, targets, movable)
        source = int(source)
        if targets.size == 1:
            t = int(targets[0])
            if self._distances is not None and edge_ok is None and not blocked:
                steps = self._distances.path(source, t)
                if steps is not None:
                    return Path(steps, len(steps))
            if self._bound is None:
                h = self._heuristic(targets)
                ct, codes = self._code_list[t], self._code_list
                fits = lambda v, r: (codes[v] ^ ct).bit_count() <= r  # noqa: E731
            else:
                h, fits = self._bound.descent(t)
            # iterative deepening: bounds h, h + 2, h + 4 (a path to one stratum has the parity
            # of their Hamming distance), then A*
            failed: dict[int, int] = {}
            h0, expanded = h(source), 0
            for bound in range(h0, h0 + 2 * self._deepenings, 2):
                steps, expanded = self._deepen(self._adj, source, {t}, bound, fits, edge_ok, blocked, failed, expanded)
                if steps is not None:
                    return Path(steps, expanded)
            return self._astar(source, targets, edge_ok, blocked, movable, h, expanded)
        tcodes = self.codes[targets] if codes is None else np.asarray(codes, dtype=np.int64)
        if self._distances is not None and edge_ok is None and not blocked and targets.size <= _NEAREST_MAX:
            from .nearest import nearest_path  # the nearest member by exact distances

            steps = nearest_path(self, source, targets, tcodes)
            if steps is not None:
                return Path(steps, len(steps))
        # a state's members: first a path of the least Hamming distance to the nearest ones
        d = np.bitwise_count(tcodes ^ self._code_list[source])
        near = d == d.min()
        nearest = targets[near]
        h_near = self._heuristic(nearest, tcodes[near])
        steps, expanded = self._deepen(self._adj, source, set(nearest.tolist()), int(d.min()),
                                       lambda v, r: h_near(v) <= r, edge_ok, blocked, {}, 0)
        if steps is not None:
            return Path(steps, expanded)
        return self._astar(source, targets, edge_ok, blocked, movable, self._heuristic(targets, tcodes), expanded)

    @staticmethod
    def _deepen(adj, source: int, near: set, bound: int, fits, edge_ok, blocked, failed: dict, expanded: int):
        """(steps, expanded): a path of at most ``bound`` steps from ``source`` to ``near`` by
        depth-first search, neighbours in adjacency order, or (None, expanded).

        ``fits(v, r)`` says h(v) <= r for a consistent lower bound h: only nodes that can still
        reach ``near`` in the remaining budget are entered. ``failed[v]`` is the largest budget
        known to fall short from v (a true fact whatever the route to v, so it carries over
        to the next, larger bound). When the bounds tried so far rise in steps of the parity
        of the distance, the first path found is a shortest one."""
        if source in near:
            return [(source, -1)], expanded + 1
        path = [(source, -1)]
        rest = [bound]
        todo = [iter(adj[source])]
        expanded += 1
        while todo:
            r = rest[-1] - 1
            for v, e in todo[-1]:
                if v in blocked or (edge_ok is not None and not edge_ok[e]):
                    continue
                if v in near:
                    path.append((v, e))
                    return path, expanded
                if r <= failed.get(v, 0) or not fits(v, r):  # a non-target needs r >= 1
                    continue
                path.append((v, e))
                rest.append(r)
                todo.append(iter(adj[v]))
                expanded += 1
                break
            else:
                u = path.pop()[0]
                r = rest.pop()
                todo.pop()
                if failed.get(u, -1) < r:
                    failed[u] = r
        return None, expanded

    @staticmethod
    def _check_ends(source_blocked: bool, targets, targets_blocked, what, whats):
        if targets.size == 0:
            raise NoPath("the target is empty", "empty-target", 0)
        if source_blocked:
            raise NoPath(f"the source {what} is itself avoided", "source-avoided", 0)
        if targets_blocked.all():
            raise NoPath(
                f"every target {what} is avoided" if targets.size > 1 else f"the target {what} is avoided",
                "target-avoided",
                0,
            )

    def _check_fixed(self, source: int, targets: np.ndarray, movable) -> None:
        """NoPath at once when every target differs from the source on a wall of fixed points."""
        moving = set(int(p) for p in movable)
        t = n_triples(self.n)
        fixed = [
            p for p, tri in enumerate(self._triples.tolist()) if not moving.intersection(tri)
        ]
        if not fixed:
            return
        mask = sum(1 << (t - 1 - p) for p in fixed)
        src = self._code_list[source]
        differ = [(self._code_list[v] ^ src) & mask for v in targets.tolist()]
        if all(differ):
            p = next(q for q in fixed if differ[0] >> (t - 1 - q) & 1)
            tri = "".join(str(x + 1) for x in self._triples[p])
            raise NoPath(
                f"the sign of d{tri} differs between the source and "
                + ("the target" if len(differ) == 1 else "every target")
                + f", but none of points {', '.join(tri)} may move",
                "fixed-wall",
                0,
            )

    def _heuristic(self, targets: np.ndarray, tcodes: np.ndarray | None = None):
        codes = self._code_list
        tcodes = self.codes[targets] if tcodes is None else tcodes
        if tcodes.size == 1:
            t = int(tcodes[0])
            return lambda v: (codes[v] ^ t).bit_count()
        if tcodes.size <= 16:
            tl = tcodes.tolist()
            return lambda v: min((codes[v] ^ t).bit_count() for t in tl)
        cache: dict[int, int] = {}

        def h(v: int) -> int:
            r = cache.get(v)
            if r is None:
                r = cache[v] = int(np.bitwise_count(tcodes ^ codes[v]).min())
            return r

        return h

    def _astar(self, source, targets, edge_ok, blocked, movable, h=None, expanded=0, adj=None, whats="strata") -> Path:
        is_target = set(targets.tolist())
        h = self._heuristic(targets) if h is None else h
        adj = self._adj if adj is None else adj
        g = {source: 0}
        parent = {source: (-1, -1)}
        heap = [(h(source), 0, source)]
        closed = set()
        while heap:
            _, neg_g, u = heapq.heappop(heap)
            if u in closed:
                continue
            if u in is_target:
                return Path(self._unwind(parent, u), expanded + len(closed) + 1)
            closed.add(u)
            nv = 1 - neg_g
            for v, e in adj[u]:
                if v in blocked or (edge_ok is not None and not edge_ok[e]):
                    continue
                if nv < g.get(v, 1 << 30):
                    g[v] = nv
                    parent[v] = (u, e)
                    heapq.heappush(heap, (nv + h(v), -nv, v))
        raise NoPath(
            self._why(len(closed), movable, whats), "unreachable", len(closed)
        )

    @staticmethod
    def _why(reachable: int, movable, whats: str) -> str:
        moving = ""
        if movable is not None:
            pts = [str(p + 1) for p in sorted(movable)]
            moving = f" when only point{'s' if len(pts) > 1 else ''} {', '.join(pts)} may move"
        what = whats if reachable != 1 else {"strata": "stratum", "states": "state"}[whats]
        return (
            f"no sequence of allowed wall crossings reaches the target{moving}: "
            f"the {reachable} {what} reachable from the source {'contain' if reachable != 1 else 'is not'} "
            + ("none of it" if reachable != 1 else "in it")
        )

    @staticmethod
    def _unwind(parent, u) -> list[tuple[int, int]]:
        steps = []
        while u != -1:
            p, e = parent[u]
            steps.append((u, e))
            u = p
        return steps[::-1]

    def shortest_state_path(
        self,
        kind: str,
        source: int,
        target: int,
        *,
        movable=None,
        avoid=None,
    ) -> Path:
        """A shortest path between states of ``kind`` (indices into :meth:`state_labels`) on
        the quotient graph; each step's edge is the lowest allowed stratum adjacency realising
        it. ``avoid``: state indices. Self-loops are never steps.

        For kinds whose states are orbits of a group of relabellings (:data:`ORBIT_KINDS`,
        targets of at most 64 strata): with a per-orbit distance table, every point movable and
        nothing avoided, read off the table (:func:`~service.core.graph.orbitpaths.orbit_state_path`);
        otherwise one deepening budget, then A*, with the bound of
        :meth:`_orbit_bound` (at n = 7 the cyclic quotient has 171 228 states; a BFS visited
        most of them per query). Otherwise a bidirectional BFS: whole levels, the smaller
        frontier first; the first state reached from both sides closes a shortest path (every
        state met in that level lies at the same total distance)."""
        labels, of = self._state_index(kind)
        blocked = set() if avoid is None else set(int(x) for x in avoid)
        targets = np.asarray([target])
        self._check_ends(source in blocked, targets, np.asarray([target in blocked]), "state", "states")
        rows = self._quotient_adjacency(kind, None if movable is None else frozenset(int(p) for p in movable))
        if source == target:
            return Path([(source, -1)], 1)
        if kind in ORBIT_KINDS and self._distances is not None and movable is None and not blocked:
            steps = orbit_state_path(self, kind, source, target, rows)  # None: the search says why
            if steps is not None:
                return Path(steps, len(steps))
        if kind in ORBIT_KINDS:
            members = self.codes[self.members(kind, int(labels[target]))].tolist()
            if len(members) <= 64:
                h = self._orbit_bound(kind, members)
                # one budget, then A* (more budgets, in steps of one, measured slower at n = 7)
                steps, expanded = self._deepen(rows, source, {target}, h(source), lambda v, r: h(v) <= r,
                                               None, blocked, {}, 0)
                if steps is not None:
                    return Path(steps, expanded)
                return self._astar(source, targets, None, blocked, movable, h, expanded, rows, "states")
        fwd, bwd = {source: (-1, -1)}, {target: (-1, -1)}
        ahead, behind = [source], [target]
        while ahead:
            forward = len(ahead) <= len(behind) or not behind
            front, mine, other = (ahead, fwd, bwd) if forward else (behind, bwd, fwd)
            nxt = []
            for u in front:
                for v, e in rows[u]:
                    if v in mine or v in blocked:
                        continue
                    mine[v] = (u, e)
                    if v in other and behind:
                        steps = self._unwind(fwd, v)
                        while bwd[v][0] != -1:
                            v, e = bwd[v]
                            steps.append((v, e))
                        return Path(steps, len(fwd) + len(bwd))
                    nxt.append(v)
            if forward:
                ahead = nxt
            else:
                behind = nxt
                if not behind:  # the target's component is closed: count what the source reaches
                    bwd = {}
        raise NoPath(self._why(len(fwd), movable, "states"), "unreachable", len(fwd))

    def _orbit_bound(self, kind: str, members: list[int]):
        """h(state) = the least Hamming distance from its label to a member of the target.

        States of an orbit kind are orbits of a group G acting by signed permutations of the
        signs, which keep Hamming distances; so the least distance from a member of a state to
        the target orbit is the same for every member. One quotient step joins two adjacent
        strata, one sign apart: h changes by at most one, h is consistent, and h(target) = 0."""
        labels = self._state_index(kind)[0]
        cache = self.__dict__.setdefault("_label_lists", {})
        codes = cache.get(kind)
        if codes is None:
            codes = cache[kind] = memoryview(np.ascontiguousarray(labels, dtype=np.int64))
        if len(members) == 1:
            t = members[0]
            return lambda v: (codes[v] ^ t).bit_count()
        return lambda v: min((codes[v] ^ t).bit_count() for t in members)

    def _quotient_adjacency(self, kind: str, movable: frozenset | None) -> "_Rows":
        """``rows[state]``: [(neighbour state, lowest allowed stratum edge realising it)] in
        ascending order, the quotient graph of ``kind`` restricted to the edges ``movable`` may
        cross, as CSR arrays (n = 7, cyclic: 171 228 states); cached per (kind, movable set),
        the most recent 256 of them and at most 256 MB."""
        cache = self.__dict__.setdefault("_quotient_cache", {})
        key = (kind, movable)
        rows = cache.pop(key, None)
        if rows is None:
            labels, of = self._state_index(kind)
            k = labels.size
            ea = np.asarray(self.strat.edge_a, dtype=np.int64)
            eb = np.asarray(self.strat.edge_b, dtype=np.int64)
            ok = of[ea] != of[eb]
            if movable is not None:
                ok &= self._movable(movable)[0]
            edges = np.nonzero(ok)[0]
            sa, sb = of[ea[edges]], of[eb[edges]]
            lo, hi = np.minimum(sa, sb), np.maximum(sa, sb)
            keys, first = np.unique(lo * k + hi, return_index=True)
            rep = edges[first]
            a, b = np.divmod(keys, k)
            src, dst = np.concatenate([a, b]), np.concatenate([b, a])
            order = np.lexsort((dst, src))
            indptr = np.concatenate([[0], np.cumsum(np.bincount(src, minlength=k))])
            rows = _Rows(indptr, dst[order].astype(np.int32), np.concatenate([rep, rep])[order].astype(np.int32))
            if src.size <= _LIST_ARCS:  # small quotients as Python lists: faster rows
                rows = _ListRows(rows)
            while cache and (len(cache) >= 256 or sum(r.nbytes for r in cache.values()) + rows.nbytes > 256 << 20):
                cache.pop(next(iter(cache)))
        cache[key] = rows  # most recently used last
        return rows


#: target sets of up to this many strata go to :func:`~service.core.graph.nearest.nearest_path` when
#: the atlas has a distance table; larger ones (an S_7 orbit: 720 to 5040, most n = 7
#: gamma_mn_4 states: median 1008) have many members at the least Hamming distance, which the
#: search reaches faster (bench_n7, to a gamma_mn_4 state: 0.175-0.183 ms with 512 here,
#: 0.195-0.202 ms with 2048)
_NEAREST_MAX = 512
