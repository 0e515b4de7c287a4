"""Navigating a stratification: lookups, neighbours, shortest transitions and state graphs.

An :class:`Atlas` wraps one :class:`~service.core.strata.model.Stratification` and answers the questions
a robot asks of it: which stratum has this code, what is adjacent to it (through which wall, with
which point ending up between the other two, and the wall's witness), and what is the shortest
sequence of wall crossings to a target stratum, to the nearest member of a state, or between
states of a kind on the quotient graph. Everything here is 0-based and works on integer codes;
the edges (``service.ops``, the API) turn codes into ``+``/``-`` strings and add 1 to labels.

The searches live in :mod:`service.core.graph.search` (mixed into :class:`Atlas`): A* over strata with
the Hamming distance to the target set as a consistent heuristic, BFS over a kind's quotient graph.

>>> from service.core.strata.model import Stratification
>>> import numpy as np
>>> strat = Stratification(
...     n=3, mode="exact", codes=np.array([0, 1]), witnesses=np.array([[[0, 0], [1, 0], [0, 1]],
...     [[0, 0], [0, 1], [1, 0]]]), edge_a=np.array([0]), edge_b=np.array([1]),
...     edge_triple=np.array([0]), edge_middle=np.array([1]),
...     edge_witness=np.array([[[0, 0], [1, 1], [2, 2]]]), states={"sn": np.array([0, 0])})
>>> atlas = Atlas(strat)
>>> [(nb.index, nb.alignment) for nb in atlas.neighbors(0)]
[(1, '1-2-3')]
>>> atlas.shortest_path(0, [1]).steps
[(0, -1), (1, 0)]
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache
from itertools import combinations
from math import comb
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InvalidInput, NoPath, NotAStratum
from ..geometry.signs import decode, n_triples, to_string, triple_index, triples
from ..strata.model import Stratification
from ..strata.states import state_graph
from .csr import _csr
from .csr import _Rows as _CsrRows  # CSR rows as Python ints (also the quotient graphs')
from .search import Path, Search

if TYPE_CHECKING:  # networkx (0.3-0.5 s to import) only when a state graph is built
    import networkx as nx

__all__ = [
    "Atlas",
    "Neighbor",
    "Path",
    "NoPath",
    "NotAStratum",
    "alignment",
    "internal_mask",
    "link_sub_atlases",
]


def alignment(triple: tuple[int, int, int], middle: int) -> str:
    """The alignment ``i-j-k`` (1-based, j the middle point, i < k) of a wall.

    >>> alignment((0, 2, 4), 4)
    '1-5-3'
    """
    if middle not in triple:
        raise InvalidInput(f"the middle point {middle} is not in the triple {triple}")
    i, k = sorted(p for p in triple if p != middle)
    return f"{i + 1}-{middle + 1}-{k + 1}"


def internal_mask(codes: np.ndarray, n: int) -> np.ndarray:
    """(S,) bool: strata in which some point lies inside the triangle of three others.

    A 4-point sign pattern with an odd number of ``-`` is internal (section 3); a stratum is
    internal when one of its 4-point subsets is, i.e. when its points are not in convex position.

    >>> internal_mask(np.array([0b0000, 0b0010, 0b1111]), 4).tolist()
    [False, True, False]
    """
    codes = np.asarray(codes, dtype=np.int64)
    out = np.zeros(codes.shape, dtype=bool)
    for m in quad_masks(n):  # the parity of each quad's 4 bits, on the codes directly
        out |= (np.bitwise_count(codes & m) & 1).astype(bool)
    return out


@lru_cache(maxsize=None)
def quad_masks(n: int) -> tuple[int, ...]:
    """For each 4-point subset, the code bits of its 4 triples (a set bit is a ``-``): a
    stratum is internal when some mask selects an odd number of set bits."""
    pos = triple_index(n)
    last = comb(n, 3) - 1  # triple position p is bit (last - p) of a code
    return tuple(sum(1 << (last - pos[t]) for t in combinations(q, 3)) for q in combinations(range(n), 4))


#: up to this many strata the adjacency is also kept as Python lists (fastest searches)
_LIST_MAX = 100_000


def link_sub_atlases(atlases, min_strata: int = _LIST_MAX) -> None:
    """Give every atlas of more than ``min_strata`` strata (n = 7) the subset bound of
    :mod:`service.core.graph.bounds` from the (n - 1)-point atlas, when that one is loaded.

    Below that size the Hamming A* expands a few dozen strata and the bound's tables would
    cost more than they save."""
    for n, atlas in atlases.items():
        sub = atlases.get(n - 1)
        if sub is not None and atlas.n_strata > min_strata and sub.n_strata < 1 << 16:
            atlas.use_subset_bound(sub)


@dataclass(frozen=True)
class Neighbor:
    """One adjacency seen from a stratum: the other stratum and the wall between them."""

    index: int
    edge: int
    triple: tuple[int, int, int]
    middle: int
    witness: np.ndarray

    @property
    def alignment(self) -> str:
        return alignment(self.triple, self.middle)


class Atlas(Search):
    """Lookups and graph searches over one stratification (built once, then read-only)."""

    def __init__(self, strat: Stratification):
        self.strat = strat
        self.n = strat.n
        codes = np.asarray(strat.codes, dtype=np.int64)
        if codes.size > 1 and not (np.diff(codes) > 0).all():
            raise InvalidInput("stratification codes must be strictly ascending")
        self.codes = codes
        self._triples = np.asarray(triples(self.n), dtype=np.int64).reshape(-1, 3)
        self._indptr, self._nbr, self._nbr_edge = _csr(strat.edge_a, strat.edge_b, codes.size)
        if codes.size <= _LIST_MAX:  # plain Python lists for the search loops
            bounds = self._indptr.tolist()
            nbr, nbr_edge = self._nbr.tolist(), self._nbr_edge.tolist()
            self._adj = [
                list(zip(nbr[bounds[s] : bounds[s + 1]], nbr_edge[bounds[s] : bounds[s + 1]]))
                for s in range(codes.size)
            ]
        else:  # n = 7: ~10^7 (neighbour, edge) pairs would take gigabytes as Python objects
            self._adj = _CsrRows(self._indptr, self._nbr, self._nbr_edge)
        self._code_list = codes.tolist()
        self._edge_points = self._triples[np.asarray(strat.edge_triple, dtype=np.int64)].astype(np.int8)
        if strat.distances is not None:  # n = 7: shortest paths read off per-orbit distances
            from .distances import OrbitDistances

            self._distances = OrbitDistances(self, strat.distances)

    # ---- lookups -------------------------------------------------------------------------
    @property
    def n_strata(self) -> int:
        return int(self.codes.size)

    def index_of(self, code: int) -> int:
        """Index of a stratum code; :class:`NotAStratum` when the stratification lacks it."""
        i = self.strat.index_of(int(code))
        if i < 0:
            raise NotAStratum(f"{to_string(decode(int(code), self.n))} is not a stratum of n={self.n}")
        return i

    def indices_of(self, codes: np.ndarray) -> np.ndarray:
        """Vectorised lookup: index of each code, -1 where it is not a stratum."""
        codes = np.asarray(codes, dtype=np.int64)
        i = np.searchsorted(self.codes, codes)
        i = np.minimum(i, max(self.n_strata - 1, 0))
        found = self.codes[i] == codes if self.n_strata else np.zeros(codes.shape, bool)
        return np.where(found, i, -1)

    def consistent(self, signs: np.ndarray, free: np.ndarray) -> np.ndarray:
        """Indices of the strata agreeing with ``signs`` on every triple not marked ``free``.

        ``signs`` is an int8 vector (0 allowed where ``free``), ``free`` a bool mask of the walls
        that may be resolved either way.
        """
        s = np.asarray(signs, dtype=np.int8)
        free = np.asarray(free, dtype=bool)
        t = n_triples(self.n)
        if s.shape != (t,) or free.shape != (t,):
            raise InvalidInput(f"signs and free need shape ({t},)")
        if ((s == 0) & ~free).any():
            raise InvalidInput("a zero sign must be marked free")
        weights = np.int64(1) << np.arange(t - 1, -1, -1, dtype=np.int64)
        mask = int(weights[~free].sum())
        want = int(weights[(~free) & (s < 0)].sum())
        return np.nonzero((self.codes & mask) == want)[0]

    def degree(self, index: int) -> int:
        return int(self._indptr[index + 1] - self._indptr[index])

    def neighbors(self, index: int) -> list[Neighbor]:
        """Every stratum adjacent to ``index``, ascending by code, with the wall crossed."""
        out = []
        for v, e in self._adj[index]:
            t = tuple(int(x) for x in self._edge_points[e])
            out.append(
                Neighbor(
                    index=int(v),
                    edge=int(e),
                    triple=t,
                    middle=int(self.strat.edge_middle[e]),
                    witness=np.asarray(self.strat.edge_witness[e]),
                )
            )
        return out

    def edge_alignment(self, edge: int) -> str:
        return alignment(
            tuple(int(x) for x in self._edge_points[edge]), int(self.strat.edge_middle[edge])
        )

    def edge_triple(self, edge: int) -> tuple[int, int, int]:
        return tuple(int(x) for x in self._edge_points[edge])

    # ---- masks ---------------------------------------------------------------------------
    def movable_edges(self, movable) -> np.ndarray:
        """(E,) bool: edges whose triple contains a point of ``movable`` (0-based points).

        Cached per movable set (at most 2**n of them): the array is read-only.
        """
        return self._movable(movable)[0]

    def _movable(self, movable) -> tuple[np.ndarray, list[bool]]:
        """(mask, mask as a list) of :meth:`movable_edges`, cached per movable set (for n = 7
        the second is the array itself, and the cache holds at most 16 sets)."""
        key = frozenset(int(p) for p in movable)
        cache = self.__dict__.setdefault("_movable_cache", {})
        hit = cache.get(key)
        if hit is None:
            allowed = np.zeros(self.n, dtype=bool)
            idx = np.asarray(sorted(key), dtype=np.int64)
            if idx.size and (idx.min() < 0 or idx.max() >= self.n):
                raise InvalidInput(f"movable points must be in 0..{self.n - 1}")
            allowed[idx] = True
            mask = allowed[self._edge_points].any(axis=1)
            mask.flags.writeable = False
            if mask.size > _LIST_MAX * 10:  # n = 7: no 4.7 M-item lists, at most 16 masks kept
                if len(cache) >= 16:
                    cache.clear()
                hit = cache[key] = (mask, mask)
            else:
                hit = cache[key] = (mask, mask.tolist())
        return hit

    @cached_property
    def internal(self) -> np.ndarray:
        """(S,) bool: strata whose points are not in convex position."""
        return internal_mask(self.codes, self.n)

    def is_internal(self, index: int) -> bool:
        """Whether stratum ``index`` is internal, from :attr:`internal` once it exists, else from
        its own code (the whole mask takes about 0.1 s at n = 7: not for one stratum's answer)."""
        mask = self.__dict__.get("internal")
        if mask is not None:
            return bool(mask[index])
        code = self._code_list[index]
        return any((code & m).bit_count() & 1 for m in quad_masks(self.n))

    # ---- states --------------------------------------------------------------------------
    def kinds(self) -> list[str]:
        return list(self.strat.states)

    def _labels(self, kind: str) -> np.ndarray:
        try:
            return np.asarray(self.strat.states[kind], dtype=np.int64)
        except KeyError:
            raise InvalidInput(
                f"unknown state kind {kind!r} for n={self.n}; kinds: {', '.join(self.strat.states)}"
            ) from None

    def _state_index(self, kind: str) -> tuple[np.ndarray, np.ndarray]:
        cache = self.__dict__.setdefault("_state_cache", {})
        if kind not in cache:
            labels, inverse = np.unique(self._labels(kind), return_inverse=True)
            cache[kind] = (labels, inverse.reshape(-1))
        return cache[kind]

    def state_labels(self, kind: str) -> np.ndarray:
        """The sorted label codes of every state of ``kind`` (ascending: the stable order)."""
        return self._state_index(kind)[0]

    def state_of(self, kind: str) -> np.ndarray:
        """(S,) index into :meth:`state_labels` of each stratum's state."""
        return self._state_index(kind)[1]

    def state_index(self, kind: str, label: int) -> int:
        labels = self.state_labels(kind)
        i = int(np.searchsorted(labels, label))
        if i >= labels.size or int(labels[i]) != int(label):
            raise NotAStratum(
                f"{to_string(decode(int(label), self.n))} is not the label of a {kind} state of n={self.n}"
            )
        return i

    def members(self, kind: str, label: int) -> np.ndarray:
        """Stratum indices of the state of ``kind`` labelled ``label`` (ascending)."""
        s = self.state_index(kind, label)
        order, starts = self._members_index(kind)
        return order[starts[s] : starts[s + 1]].astype(np.int64)

    def member_codes(self, kind: str, label: int) -> np.ndarray:
        """The codes of :meth:`members`, in its order: a slice of a per-kind array of the codes
        grouped by state (cached; a state's ~5000 members at n = 7 are one contiguous read
        instead of a gather over 1.2 M codes)."""
        s = self.state_index(kind, label)
        order, starts = self._members_index(kind)
        cache = self.__dict__.setdefault("_member_codes_cache", {})
        if kind not in cache:
            cache[kind] = self.codes[order]
        return cache[kind][starts[s] : starts[s + 1]]

    def _members_index(self, kind: str) -> tuple[np.ndarray, np.ndarray]:
        """(strata grouped by state, ascending within each; group starts), cached per kind:
        one stable sort instead of a scan of every stratum per query (1.2 M at n = 7)."""
        cache = self.__dict__.setdefault("_members_cache", {})
        if kind not in cache:
            labels, of = self._state_index(kind)
            order = np.argsort(of, kind="stable").astype(np.int32 if of.size < 2**31 else np.int64)
            starts = np.concatenate([[0], np.cumsum(np.bincount(of, minlength=labels.size))])
            cache[kind] = (order, starts)
        return cache[kind]

    def state_sizes(self, kind: str) -> np.ndarray:
        labels, inverse = self._state_index(kind)
        return np.bincount(inverse, minlength=labels.size)

    def state_graph(self, kind: str) -> nx.Graph:
        """The quotient graph of a state kind: label codes as nodes, with ``size``, and edges
        with ``weight`` = number of stratum adjacencies between the two states; self-loops where
        two adjacent strata share a state. Built once per kind: treat it as read-only."""
        cache = self.__dict__.setdefault("_graph_cache", {})
        if kind not in cache:
            cache[kind] = self._build_state_graph(kind)
        return cache[kind]

    def _build_state_graph(self, kind: str) -> nx.Graph:
        import networkx as nx

        nodes, sizes, edges = state_graph(self._labels(kind), self.strat.edge_a, self.strat.edge_b)
        g = nx.Graph(n=self.n, kind=kind)
        for code, size in zip(nodes.tolist(), sizes.tolist()):
            g.add_node(code, size=size)
        for a, b, count in edges:
            g.add_edge(a, b, weight=count)
        return g

    def state_graph_node_link(self, kind: str) -> dict:
        """:meth:`state_graph` as node-link JSON with ``+``/``-`` labels as node ids.

        Built once per kind: treat it as read-only."""
        cache = self.__dict__.setdefault("_node_link_cache", {})
        if kind not in cache:
            cache[kind] = self._build_node_link(kind)
        return cache[kind]

    def _build_node_link(self, kind: str) -> dict:
        g = self.state_graph(kind)
        name = {c: to_string(decode(c, self.n)) for c in g.nodes}
        return {
            "directed": False,
            "multigraph": False,
            "graph": dict(g.graph),
            "nodes": [{**g.nodes[c], "self_loop": g.has_edge(c, c), "id": name[c]} for c in g.nodes],
            "links": [{**d, "source": name[a], "target": name[b]} for a, b, d in g.edges(data=True)],
        }

    def edge_endpoints_in(self, edge: int, from_node: int) -> tuple[int, int]:
        """(from, to) stratum indices of ``edge``, oriented to leave stratum ``from_node``."""
        a, b = int(self.strat.edge_a[edge]), int(self.strat.edge_b[edge])
        return (a, b) if a == from_node else (b, a)
