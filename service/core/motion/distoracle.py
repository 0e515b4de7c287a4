"""Crossing distances to a plan's target, read lazily where the atlas has a per-orbit table.

The plan search (:mod:`service.core.motion.plansearch`) asks, for each node it expands, the
distance of every neighbour to the target. A breadth-first search from the target answers for
every stratum at once, but at n = 7 that is 1.2 M strata and 9.45 M arcs for each new target
(about a second). With a per-orbit distance table (:mod:`service.core.graph.distances`) the
search only needs the strata it meets:

- one target stratum t: d(v, t) = dist_o(x.v) with x the relabelling taking t to its orbit's
  source; the table holds it mod 3, and adjacent strata differ by exactly one crossing (the
  graph is bipartite), so a neighbour of a stratum at known distance d is at d + 1 when its
  residue is (d + 1) mod 3 and at d - 1 otherwise. One walk gives the source's distance;
  everything else is a gather of residues (:class:`TableDistances`);
- a target that is a union of orbit-kind states (``sn``, ``cyclic``): d(v, T) is the quotient
  distance of v's state (:mod:`service.core.graph.orbitpaths`), one BFS over the quotient graph
  (242 states for ``sn`` at n = 7) (:class:`QuotientDistances`);
- any other target (a state of another kind): the caller's breadth-first search. (Every state
  lies inside one S_n-state, whose quotient distance is a lower bound, but a weak one: the plan
  search then ran out of its budget at n = 7.)

With only some points movable the same numbers (over every wall) are lower bounds of the
distances over the allowed walls. A lower bound that is *consistent* (adjacent strata differ by
at most one) keeps the search's A* minimal; ``exact`` says whether it is the distance itself.
The plan's ``shortest`` always comes from an exact search (``Atlas.shortest_path``).
"""

from __future__ import annotations

import numpy as np

from ..graph.search import ORBIT_KINDS

__all__ = ["ListDistances", "TableDistances", "QuotientDistances", "bfs_levels", "target_distances"]


def bfs_levels(indptr: np.ndarray, nbr: np.ndarray, size: int, sources) -> np.ndarray:
    """(size,) int64 fewest steps from each node to any of ``sources`` over CSR rows; -1 where
    none reaches. Breadth-first, one vectorised gather per level."""
    dist = np.full(size, -1, dtype=np.int64)
    front = np.unique(np.asarray(list(sources), dtype=np.int64))
    dist[front] = 0
    level = 0
    while front.size:
        level += 1
        starts = indptr[front]
        counts = indptr[front + 1] - starts
        offsets = np.repeat(starts - np.cumsum(counts) + counts, counts)
        nb = nbr[offsets + np.arange(int(counts.sum()))]
        nb = np.unique(nb[dist[nb] < 0])
        dist[nb] = level
        front = nb
    return dist


class ListDistances:
    """Every stratum's distance at once (a list from a breadth-first search): exact when the
    search ran over the allowed walls."""

    def __init__(self, dist: list[int], exact: bool = True):
        self._dist = dist
        self.exact = exact

    def __getitem__(self, v: int) -> int:
        return self._dist[v]

    def around(self, u: int) -> None:
        """Nothing to prepare: every distance is known."""


class TableDistances:
    """d(v, t) to one target stratum t from the per-orbit table, for the strata the search
    meets: the neighbours of a stratum of known distance from their residues (see the module)."""

    def __init__(self, atlas, target: int, exact: bool):
        table = atlas._distances
        self._table = table
        self._atlas = atlas
        self.exact = exact
        self._t = int(target)
        self._o, self._s_o, self._x = table.frame(self._t)
        self._row = np.asarray(table._table)[self._o * table._width : (self._o + 1) * table._width]
        self._known: dict[int, int] = {self._t: 0}
        self._done: set[int] = set()

    def _residues(self, strata: np.ndarray) -> np.ndarray:
        codes = self._atlas.codes
        img = self._table._act(self._x, codes[strata])
        at = np.searchsorted(codes, img)
        if (at >= codes.size).any() or not np.array_equal(codes[at], img):
            raise ValueError(f"n={self._atlas.n}: the stratification is not closed under relabelling")
        return (self._row[at >> 2] >> ((at & 3) << 1).astype(np.uint8)) & 3

    def around(self, u: int) -> None:
        """Learn the distances of u's neighbours (u's own must be known)."""
        if u in self._done:
            return
        self._done.add(u)
        d = self._known[u]
        a = self._atlas
        nb = np.asarray(a._nbr[a._indptr[u] : a._indptr[u + 1]], dtype=np.int64)
        if d < 0:  # one component: every neighbour is unreachable too
            self._known.update(dict.fromkeys(nb.tolist(), -1))
            return
        r = self._residues(nb)
        up = r == (d + 1) % 3
        if not (up | (r == (d - 1) % 3)).all():
            raise ValueError(f"n={a.n}: the distance table does not match the stratification")
        self._known.update(zip(nb.tolist(), np.where(up, d + 1, d - 1).tolist()))

    def __getitem__(self, v: int) -> int:
        hit = self._known.get(v)
        if hit is None:  # not met through a neighbour: one walk
            found = self._table.walk(int(v), self._t)
            hit = self._known[v] = -1 if found is None else len(found[0]) - 1
        return hit


class QuotientDistances:
    """d(v, T) = the quotient distance of v's state to the target's states (a kind whose states
    are orbits: exact for a union of its states, a lower bound for any subset of them)."""

    def __init__(self, atlas, kind: str, states, exact: bool):
        rows = atlas._quotient_adjacency(kind, None)
        indptr = getattr(rows, "indptr", None)
        if indptr is not None:
            indptr, nbr = np.asarray(indptr, dtype=np.int64), np.asarray(rows.nbr, dtype=np.int64)
        else:  # rows kept as Python lists (small quotients)
            indptr = np.concatenate([[0], np.cumsum([len(r) for r in rows])]).astype(np.int64)
            nbr = np.asarray([v for r in rows for v, _ in r], dtype=np.int64)
        q = bfs_levels(indptr, nbr, indptr.size - 1, states)
        self._of = atlas.state_of(kind)
        self._q = q
        self.exact = exact

    def __getitem__(self, v: int) -> int:
        return int(self._q[self._of[v]])

    def around(self, u: int) -> None:
        """Nothing to prepare: a state's distance is one lookup."""


def _sizes(atlas, kind: str) -> np.ndarray:
    cache = atlas.__dict__.setdefault("_state_size_cache", {})
    if kind not in cache:
        cache[kind] = atlas.state_sizes(kind)
    return cache[kind]


def target_distances(atlas, targets: np.ndarray, all_movable: bool):
    """The distance oracle of a plan to ``targets`` (sorted stratum indices), or None when the atlas has no distance table (then the caller
    runs a breadth-first search over the allowed walls)."""
    if getattr(atlas, "_distances", None) is None:
        return None
    if targets.size == 1:
        return TableDistances(atlas, int(targets[0]), exact=all_movable)
    kinds = [k for k in ("sn", "cyclic") if k in atlas.strat.states and k in ORBIT_KINDS]
    if "sn" not in kinds:
        return None
    for kind in kinds:  # the target is a union of this kind's states: exact
        states = np.unique(atlas.state_of(kind)[targets])
        if int(_sizes(atlas, kind)[states].sum()) == targets.size:
            return QuotientDistances(atlas, kind, states, exact=all_movable)
    return None  # a state of another kind: its S_n-state's distance is too weak a bound
