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
- any other target set (a state of another kind) of up to :data:`SET_MAX` members: the same
  residue rule on a vector, one distance per member, d(v, T) its minimum
  (:class:`SetDistances`); larger ones the caller's breadth-first search. (Every state lies
  inside one S_n-state, whose quotient distance is a lower bound, but a weak one: the plan
  search then ran out of its budget at n = 7.)

With only some points movable the same numbers (over every wall) are lower bounds of the
distances over the allowed walls. A lower bound that is *consistent* (adjacent strata differ by
at most one) keeps the search's A* minimal; ``exact`` says whether it is the distance itself.
The plan's ``shortest`` always comes from an exact search (``Atlas.shortest_path``).
"""

from __future__ import annotations

import numpy as np

from ..graph.search import ORBIT_KINDS

__all__ = ["ListDistances", "TableDistances", "QuotientDistances", "SetDistances", "SET_MAX", "bfs_levels",
           "target_distances"]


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
        dist[nb[dist[nb] < 0]] = level
        front = np.flatnonzero(dist == level)  # O(size) a level, cheaper than sorting nb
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
        d = self[u]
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
        indptr, nbr = _quotient_csr(atlas, kind)
        q = bfs_levels(indptr, nbr, indptr.size - 1, states)
        self._of = atlas.state_of(kind)
        self._q = q
        self.exact = exact

    def __getitem__(self, v: int) -> int:
        return int(self._q[self._of[v]])

    def around(self, u: int) -> None:
        """Nothing to prepare: a state's distance is one lookup."""


class SetDistances:
    """d(v, T) = min over the members t of d(v, t) for a target set T, exactly: per stratum met,
    the vector D(v)[t] = d(x_t.v, s_t) (x_t taking t to its orbit's source s_t) and the images
    x_t.v. The first stratum's vector comes from walks down the table (all members at once).
    A neighbour v of u across the wall of triple p has the images x_t.u with the image of p's
    sign flipped (relabellings map walls to walls), found in the rows of x_t.u, and each entry
    of D one more or one less than u's, as its residue says."""

    _FAR = 1 << 30  # a member no path reaches (the whole vector moves together: one component)

    def __init__(self, atlas, targets: np.ndarray, exact: bool):
        table = atlas._distances
        self._atlas, self._table, self.exact = atlas, table, exact
        frames = [table.frame(int(t)) for t in targets.tolist()]
        g = np.asarray([table._perm_index[x] for _, _, x in frames], dtype=np.int64)
        self._shift, self._flip = table._shift[g], table._flip[g]  # (k, T), (k,)
        self._off = np.asarray([o * table._width for o, _, _ in frames], dtype=np.int64)
        self._src = np.asarray([s for _, s, _ in frames], dtype=np.int64)
        self._flat = np.asarray(table._table)
        # (k, T): the image under x_t of the sign of triple p, as a code mask
        bits = table._weights  # bit of triple p, most significant first
        self._mask = (((bits[None, :, None] >> self._shift[:, None, :]) & 1) * bits).sum(axis=2)
        self._pos = np.asarray(atlas.strat.edge_triple, dtype=np.int64)
        self._known: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # v -> (D(v), images of v)
        self._done: set[int] = set()

    def _images(self, v: int) -> np.ndarray:
        """(k,) stratum indices of x_t.v (one search of the codes each)."""
        codes = self._atlas.codes
        img = (((int(codes[v]) >> self._shift) & 1) * self._table._weights).sum(axis=1) ^ self._flip
        at = np.searchsorted(codes, img)
        if (at >= codes.size).any() or not np.array_equal(codes[at], img):
            raise ValueError(f"n={self._atlas.n}: the stratification is not closed under relabelling")
        return at

    def _residues(self, at: np.ndarray) -> np.ndarray:
        return (self._flat[self._off + (at >> 2)] >> ((at & 3) << 1).astype(np.uint8)) & 3

    def _walk(self, v: int) -> tuple[np.ndarray, np.ndarray]:
        """(D(v), images) by walking every member's image of v down its table row at once."""
        a = self._atlas
        start = self._images(v)
        cur = start.copy()
        m = self._residues(cur).astype(np.int64)
        out = np.zeros(cur.size, dtype=np.int64)
        out[m == 3] = self._FAR
        live = (m != 3) & (cur != self._src)
        indptr, nbr, degree = a._indptr, a._nbr, self._table._deg
        down = np.asarray([2, 0, 1, -1], dtype=np.int64)
        cols = self._table._columns  # (1, the largest degree)
        steps = 0
        while live.any():
            steps += 1
            if steps > a.n_strata:
                raise ValueError(f"n={a.n}: the distance table has a cycle")
            idx = np.flatnonzero(live)
            lo, deg = indptr[cur[idx]], degree[cur[idx]]
            cand = nbr[np.minimum(lo[:, None] + cols, nbr.size - 1)].astype(np.int64)
            off = self._off[idx][:, None]
            r = (self._flat[off + (cand >> 2)] >> ((cand & 3) << 1).astype(np.uint8)) & 3
            hit = (r == down[m[idx]][:, None]) & (cols < deg[:, None])
            if not hit.any(axis=1).all():
                raise ValueError(f"n={a.n}: the distance table has no step down")
            nxt = cand[np.arange(idx.size), hit.argmax(axis=1)]
            cur[idx], m[idx] = nxt, down[m[idx]]
            out[idx] += 1
            live[idx] = nxt != self._src[idx]
        return out, start

    def _entry(self, v: int) -> tuple[np.ndarray, np.ndarray]:
        hit = self._known.get(v)
        if hit is None:
            hit = self._known[v] = self._walk(v)
        return hit

    def around(self, u: int) -> None:
        """Learn the vectors and images of u's neighbours from u's."""
        if u in self._done:
            return
        self._done.add(u)
        du, wu = self._entry(u)
        a = self._atlas
        lo, hi = int(a._indptr[u]), int(a._indptr[u + 1])
        nb = np.asarray(a._nbr[lo:hi], dtype=np.int64)
        pos = self._pos[np.asarray(a._nbr_edge[lo:hi], dtype=np.int64)]
        # the rows of the images of u: each image of a neighbour is one of them
        cols = self._table._columns
        deg = self._table._deg[wu]
        rows = a._nbr[np.minimum(a._indptr[wu][:, None] + cols, a._nbr.size - 1)].astype(np.int64)
        valid = cols < deg[:, None]
        row_codes = np.where(valid, a.codes[rows], -1)
        want = a.codes[wu][None, :] ^ self._mask[:, pos].T  # (deg of u, k) image codes
        found = row_codes[None, :, :] == want[:, :, None]  # (deg of u, k, max degree)
        if not found.any(axis=2).all():
            raise ValueError(f"n={a.n}: a relabelled neighbour is not adjacent to the relabelled stratum")
        images = rows[np.arange(rows.shape[0])[None, :], found.argmax(axis=2)]  # (deg of u, k)
        r = self._residues(images)
        far = du >= self._FAR
        up = r == ((du + 1) % 3)[None, :]
        if not (up | (r == ((du - 1) % 3)[None, :]) | far[None, :]).all():
            raise ValueError(f"n={a.n}: the distance table does not match the stratification")
        vecs = np.where(far[None, :], du[None, :], du[None, :] + np.where(up, 1, -1))
        for v, vec, img in zip(nb.tolist(), vecs, images):
            self._known.setdefault(v, (vec, img))

    def __getitem__(self, v: int) -> int:
        d = int(self._entry(v)[0].min())
        return -1 if d >= self._FAR else d


#: target sets of up to this many strata are read off the table member by member
#: (:class:`SetDistances`); larger ones run the breadth-first search
SET_MAX = 2048


def _quotient_csr(atlas, kind: str) -> tuple[np.ndarray, np.ndarray]:
    """(indptr, neighbours) as arrays of the kind's quotient graph over every wall, cached."""
    cache = atlas.__dict__.setdefault("_quotient_csr_cache", {})
    if kind not in cache:
        rows = atlas._quotient_adjacency(kind, None)
        indptr = getattr(rows, "indptr", None)
        if indptr is not None:
            indptr, nbr = np.asarray(indptr, dtype=np.int64), np.asarray(rows.nbr, dtype=np.int64)
        else:  # rows kept as Python lists (small quotients)
            indptr = np.concatenate([[0], np.cumsum([len(r) for r in rows])]).astype(np.int64)
            nbr = np.asarray([v for r in rows for v, _ in r], dtype=np.int64)
        cache[kind] = (indptr, nbr)
    return cache[kind]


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
    if targets.size <= SET_MAX:  # a state of another kind: member by member
        return SetDistances(atlas, targets, exact=all_movable)
    return None
