"""Exact crossing distances from every S_n orbit, and shortest paths read off them.

Relabelling the points by g maps strata to strata and walls to walls, so it keeps crossing
distances: d(u, t) = d(g.u, g.t). One breadth-first search per S_n orbit, from one member s_o
(the lowest-numbered), therefore gives the distance between any two strata: with g the group
element taking t to s_o, d(u, t) = dist_o(g.u). At n = 7 that is 242 searches over 1.2 M strata,
instead of one search per query.

The table keeps each distance modulo 3 in two bits (3: unreachable): 72 MB at n = 7. That is
enough to walk a shortest path. Every crossing flips one sign, so adjacent strata are at
distances differing by exactly one (the graph is bipartite by the parity of the ``-`` count),
and from g.u the walk enters, at each step, the first neighbour whose residue is one less, until
it reaches s_o. Relabelling the walk by g^-1 gives a shortest path from u to t, in as many
steps as there are crossings, whatever the distance.

:func:`distance_table` runs the searches bit-parallel: 64 sources at once, one uint64 per
stratum holding which of them the frontier has reached, one gather and one ``reduceat`` over the
CSR rows per level. :class:`OrbitDistances` answers queries from the table.

>>> from dataclasses import replace
>>> from service.core.graph.atlas import Atlas
>>> from service.core.build.stratify import build_stratification
>>> s = build_stratification(5, compact=True)  # held per orbit: the build adds the table
>>> table = distance_table(s)
>>> table.shape, table.dtype, np.array_equal(table, s.distances)
((3, 66), dtype('uint8'), True)
>>> steps = OrbitDistances(Atlas(s), table).path(0, s.n_strata - 1)
>>> searched = Atlas(replace(s, distances=None)).shortest_path(0, [s.n_strata - 1])
>>> len(steps) - 1 == searched.length, steps[0], steps[-1][0] == s.n_strata - 1
(True, (0, -1), True)
"""

from __future__ import annotations

from bisect import bisect_left
from itertools import permutations

import numpy as np

from ..errors import InvalidInput
from ..geometry.signs import n_triples
from ..strata.model import Stratification, Transported
from ..strata.symmetry import all_permutations, inverse
from .csr import _csr

__all__ = ["OrbitDistances", "distance_table", "orbit_sources", "unpack_row"]

#: the residue stored for a stratum no path joins to the source
UNREACHABLE = 3


def orbit_sources(s: Stratification) -> np.ndarray:
    """(R,) int64: the lowest-numbered stratum of each S_n orbit (``s.witnesses.ref``), the
    source of row o of :func:`distance_table`. Needs witnesses held per orbit."""
    if not isinstance(s.witnesses, Transported):
        raise InvalidInput(f"n={s.n}: orbit distances need witnesses held per orbit")
    ref = np.asarray(s.witnesses.ref, dtype=np.int64)
    orbits, first = np.unique(ref, return_index=True)
    if orbits.size and not np.array_equal(orbits, np.arange(orbits.size)):
        raise InvalidInput(f"n={s.n}: the orbit numbers of the witnesses are not 0..R-1")
    return first.astype(np.int64)


def _csr_rows(s: Stratification) -> tuple[np.ndarray, np.ndarray]:
    indptr, nbr, _ = _csr(s.edge_a, s.edge_b, s.n_strata)
    return indptr, nbr


def distance_table(s: Stratification, *, rows=None) -> np.ndarray:
    """(R, ceil(S / 4)) uint8: the crossing distance from orbit o's source (:func:`orbit_sources`)
    to stratum x, modulo 3, in bits 2 (x % 4) and up of byte [o, x // 4]; 3 where no path
    joins them. ``rows``: the (indptr, neighbour) CSR rows when the caller has them."""
    sources = orbit_sources(s)
    size = s.n_strata
    indptr, nbr = _csr_rows(s) if rows is None else rows
    deg = np.diff(indptr)
    starts = indptr[:-1]
    empty = deg == 0
    width = (size + 3) // 4
    table = np.empty((sources.size, width), dtype=np.uint8)
    bit = np.uint64(1) << np.arange(64, dtype=np.uint64)
    for lo in range(0, sources.size, 64):
        batch = sources[lo : lo + 64]
        front = np.zeros(size, dtype=np.uint64)
        np.bitwise_or.at(front, batch, bit[: batch.size])
        seen = front.copy()
        residue = [front.copy(), np.zeros(size, np.uint64), np.zeros(size, np.uint64)]
        level = 0
        while True:
            level += 1
            gathered = np.append(front[nbr], np.uint64(0))  # the 0: rows ending the array
            nxt = np.bitwise_or.reduceat(gathered, np.minimum(starts, nbr.size))
            nxt[empty] = 0
            nxt &= ~seen
            if not nxt.any():
                break
            seen |= nxt
            residue[level % 3] |= nxt
            front = nxt
        for b in range(batch.size):
            one = np.uint64(1) << np.uint64(b)
            val = np.where(seen & one, ((residue[1] & one) != 0) + 2 * ((residue[2] & one) != 0), UNREACHABLE)
            table[lo + b] = _pack(val.astype(np.uint8), width)
    return table


def _pack(values: np.ndarray, width: int) -> np.ndarray:
    v = np.zeros(4 * width, dtype=np.uint8)
    v[: values.size] = values
    v = v.reshape(width, 4)
    return v[:, 0] | v[:, 1] << 2 | v[:, 2] << 4 | v[:, 3] << 6


def unpack_row(table: np.ndarray, o: int, size: int) -> np.ndarray:
    """(S,) uint8: row o of :func:`distance_table` one entry a stratum (for tests and checks)."""
    row = table[o]
    return ((row[:, None] >> (2 * np.arange(4, dtype=np.uint8))[None, :]) & 3).reshape(-1)[:size]


class OrbitDistances:
    """Shortest paths between strata of ``atlas`` from its :func:`distance_table` ``table``."""

    def __init__(self, atlas, table: np.ndarray):
        s = atlas.strat
        self.sources = orbit_sources(s)
        if table.dtype != np.uint8 or table.shape != (self.sources.size, (s.n_strata + 3) // 4):
            raise InvalidInput(f"n={s.n}: the distance table has shape {table.shape}, not "
                               f"({self.sources.size}, {(s.n_strata + 3) // 4})")
        self.n, self._t, self._width = atlas.n, n_triples(atlas.n), table.shape[1]
        self._table = memoryview(np.ascontiguousarray(table).reshape(-1))
        self._orbit = memoryview(np.ascontiguousarray(s.witnesses.ref, dtype=np.int64))
        self._perm = np.asarray(s.witnesses.perm)
        self._source_list = self.sources.tolist()
        self._atlas = atlas
        self._indptr, self._nbr, self._edge = (
            memoryview(np.ascontiguousarray(x)) for x in (atlas._indptr, atlas._nbr, atlas._nbr_edge)
        )
        self._deg = np.diff(atlas._indptr)
        self._columns = np.arange(int(self._deg.max(initial=0)))[None, :]
        self._last = max(atlas._nbr.size - 1, 0)
        # every relabelling's action on codes, by the permutation's index: bit t of the image
        # is bit shift[t] of the code (from the most significant), xor flip
        src, sgn = all_permutations(atlas.n)
        self._weights = np.int64(1) << np.arange(self._t - 1, -1, -1, dtype=np.int64)
        self._shift = (self._t - 1 - src).astype(np.int64)
        self._flip = ((sgn < 0) * self._weights).sum(axis=1)
        self._perm_index = {p: i for i, p in enumerate(permutations(range(atlas.n)))}

    @property
    def nbytes(self) -> int:
        return len(self._table)

    def _act(self, perm: tuple[int, ...], codes: np.ndarray) -> np.ndarray:
        """The codes of ``act(perm, s)`` for the strata s of ``codes`` (``service.core.strata.symmetry``)."""
        g = self._perm_index[perm]
        return (((codes[:, None] >> self._shift[g]) & 1) * self._weights).sum(axis=1) ^ self._flip[g]

    def residue(self, orbit: int, x: int) -> int:
        """dist(source of ``orbit``, stratum x) mod 3, or 3 when unreachable."""
        return self._table[orbit * self._width + (x >> 2)] >> ((x & 3) << 1) & 3

    def path(self, source: int, target: int, found=None) -> list[tuple[int, int]] | None:
        """A shortest path from ``source`` to ``target`` as (stratum, edge) steps (edge -1 for
        the start), or None when none joins them. ``found``: their :meth:`walk`, if known."""
        if source == target:
            return [(source, -1)]
        if found is None:
            found = self.walk(source, target)
        if found is None:
            return None
        nodes = self.unmap(*found)
        if nodes[0] != source or nodes[-1] != target:
            raise InvalidInput(f"n={self.n}: the distance table does not match the stratification")
        return list(zip(nodes.tolist(), [-1] + self._edges_between(nodes).tolist()))

    def unmap(self, walk: list[int], x: tuple[int, ...]) -> np.ndarray:
        """The strata of ``walk`` relabelled by x^-1, back to the labelling it was walked from
        (int64 indices, in walk order)."""
        codes = self._atlas.codes
        mapped = self._act(inverse(x), codes[np.asarray(walk)])
        nodes = np.searchsorted(codes, mapped)
        if not np.array_equal(codes[np.minimum(nodes, codes.size - 1)], mapped):
            raise InvalidInput(f"n={self.n}: the distance table does not match the stratification")
        return nodes

    def frame(self, stratum: int) -> tuple[int, int, tuple[int, ...]]:
        """(o, s_o, x): the stratum's orbit, that orbit's source and the relabelling x taking
        the stratum to it (in whose frame row o of the table reads distances to the stratum)."""
        o = self._orbit[stratum]
        s_o = self._source_list[o]
        # act(x, t) = act(perm_t[x], rep) = act(perm_s, rep) = s_o
        back = inverse(self._perm[stratum].tolist())
        return o, s_o, tuple(back[k] for k in self._perm[s_o].tolist())

    def walk(self, source: int, target: int) -> tuple[list[int], tuple[int, ...]] | None:
        """(walk, x): the strata of a shortest walk from x.source to the source of target's
        orbit (``len(walk) - 1`` is the distance), x the relabelling taking target there; None
        when no path joins source and target."""
        codes = self._atlas._code_list
        o, s_o, x = self.frame(target)
        c = int(self._act(x, np.asarray([codes[source]]))[0])
        w = bisect_left(codes, c)
        if w == len(codes) or codes[w] != c:
            raise InvalidInput(f"n={self.n}: the stratification is not closed under relabelling")
        walk = self._descend(w, s_o, o)
        return None if walk is None else (walk, x)

    def _descend(self, w: int, s_o: int, o: int, budget: int | None = None) -> list[int] | None:
        """The strata of a shortest walk from w to s_o, first neighbour in CSR order one
        residue lower each step; None when w is unreachable, or farther than ``budget`` steps."""
        table, off = self._table, o * self._width
        m = table[off + (w >> 2)] >> ((w & 3) << 1) & 3
        if m == UNREACHABLE:
            return None
        indptr, nbr = self._indptr, self._nbr
        walk = [w]
        down = (2, 0, 1)  # (m - 1) mod 3
        limit = self._atlas.n_strata
        while w != s_o:
            if budget is not None and len(walk) > budget:
                return None
            want = down[m]
            for i in range(indptr[w], indptr[w + 1]):
                v = nbr[i]
                if table[off + (v >> 2)] >> ((v & 3) << 1) & 3 == want:
                    break
            else:
                raise InvalidInput(f"n={self.n}: the distance table has no step down from stratum {w}")
            walk.append(v)
            w, m = v, want
            if len(walk) > limit:
                raise InvalidInput(f"n={self.n}: the distance table has a cycle")
        return walk

    def _edges_between(self, nodes: np.ndarray) -> np.ndarray:
        """The edge joining each two consecutive strata of ``nodes``, read from their CSR rows
        at once (rows of at most ``_max_degree`` entries)."""
        u, v = nodes[:-1], nodes[1:]
        lo, deg = self._atlas._indptr[u], self._deg[u]
        at = lo[:, None] + self._columns
        hit = (self._atlas._nbr[np.minimum(at, self._last)] == v[:, None]) & (self._columns < deg[:, None])
        if not hit.any(axis=1).all():
            raise InvalidInput(f"n={self.n}: two consecutive strata of a walk are not adjacent")
        return self._atlas._nbr_edge[lo + hit.argmax(axis=1)]
