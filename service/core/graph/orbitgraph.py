"""The strata of an n held by its S_n orbits (n = 8), served by relabelling: classify, a
stratum's walls, and shortest transitions by A* over the implicit graph.

A stratum s has a relabelling g with ``act(g, s) == rep``, its orbit's representative
(``sn_canonical``); so s is ``act(g^-1, rep)``, a realisation of s is the representative's
relabelled (``X[g^-1]``), and so is every wall: the representative's certified flip at position
p is s's flip at the position t whose triple g^-1 carries onto p's, with the wall witness
``W[g^-1]`` and middle point ``g[m]``. Nothing lists the 2.6e8 strata of n = 8.

Shortest transitions: A* with the bound of ``service.core.graph.bounds``, read from exact
distances of n - 1 points. *Proof that it is admissible and consistent.* Delete point d from
every configuration of a path of L crossings from u to t (n points). A crossing of a triple
through d leaves the (n-1)-point restriction where it is; a crossing of a triple avoiding d
is a wall of the restriction too (the same configuration, without d, has exactly that triple
collinear), so the restrictions walk from u - d to t - d in the (n-1)-point graph, crossing
at least d'(u - d, t - d) times. The other crossings (triples through d) are at least as many
as those triples on which u and t differ. Hence, writing H for Hamming distance,

    L >= H(u, t) + max_d [d'(u - d, t - d) - H(u - d, t - d)] =: h(u),

and h(t) = 0. Along one crossing of u (to u'), H(u, t) changes by one, and for each d either
the restriction stays (d' and H of the restriction unchanged) or it crosses one wall, changing
both d' and H(u - d, t - d) by exactly one each (adjacent strata differ in one sign, and the
graph is bipartite by the parity of the ``-`` count); so each term changes by at most one and
|h(u) - h(u')| <= 1: h is consistent, and A* with it pops every stratum at its true distance.
``tests/core/graph/test_orbitgraph.py`` checks h and the paths against breadth-first search
at n = 6 (and the same bound at n = 7 in ``bounds``).
"""

from __future__ import annotations

import heapq
from collections import OrderedDict
from itertools import combinations
from math import comb, factorial

import numpy as np

from ..errors import InvalidInput, NoPath, NotAStratum
from ..geometry.orientation import orientation_signs
from ..geometry.signs import decode_many, encode_many, triple_index, triples
from ..strata.relabel import sn_canonical
from ..strata.symmetry import action_table

__all__ = ["OrbitGraph", "RestrictionBound", "PairBound", "bfs_distances"]

_FRAMES = 1 << 16


def bfs_distances(codes: np.ndarray, edge_a: np.ndarray, edge_b: np.ndarray, source: int) -> np.ndarray:
    """(S,) int16 exact crossing distances from stratum index ``source`` (-1: unreachable)."""
    S = len(codes)
    a = np.concatenate([edge_a, edge_b]).astype(np.int64)
    b = np.concatenate([edge_b, edge_a]).astype(np.int64)
    order = np.argsort(a, kind="stable")
    nbr = b[order]
    indptr = np.searchsorted(a[order], np.arange(S + 1))
    dist = np.full(S, -1, dtype=np.int16)
    dist[source] = 0
    frontier = np.asarray([source], dtype=np.int64)
    level = 0
    while frontier.size:
        level += 1
        lo, hi = indptr[frontier], indptr[frontier + 1]
        idx = np.repeat(lo - np.cumsum(np.r_[0, (hi - lo)[:-1]]), hi - lo) + np.arange(int((hi - lo).sum()))
        nxt = np.unique(nbr[idx])
        nxt = nxt[dist[nxt] < 0]
        dist[nxt] = level
        frontier = nxt
    return dist


class RestrictionBound:
    """h of the module docstring for n points, from the exact (n-1)-point graph (its sorted
    codes and edges): one breadth-first search per distinct restriction of a target, cached."""

    def __init__(self, n: int, sub_codes: np.ndarray, edge_a: np.ndarray, edge_b: np.ndarray, cache: int = 64):
        self.n = n
        self.codes = np.asarray(sub_codes, dtype=np.int64)
        self.edge_a, self.edge_b = np.asarray(edge_a), np.asarray(edge_b)
        pos = triple_index(n)
        self.keep = [
            np.asarray(sorted(pos[t] for t in combinations([x for x in range(n) if x != d], 3)), dtype=np.intp)
            for d in range(n)
        ]
        self._rows: OrderedDict[int, np.ndarray] = OrderedDict()
        self._cache = cache

    def _index(self, sub: np.ndarray) -> np.ndarray:
        j = np.minimum(np.searchsorted(self.codes, sub), self.codes.size - 1)
        if not (self.codes[j] == sub).all():
            raise InvalidInput(f"a restriction is no stratum of {self.n - 1} points")
        return j

    def _row(self, sub_index: int) -> np.ndarray:
        row = self._rows.get(sub_index)
        if row is None:
            row = bfs_distances(self.codes, self.edge_a, self.edge_b, sub_index)
            self._rows[sub_index] = row
            if len(self._rows) > self._cache:
                self._rows.popitem(last=False)
        else:
            self._rows.move_to_end(sub_index)
        return row

    def for_target(self, target: int):
        """h(codes) -> (K,) int64 lower bounds on the crossings from each code to ``target``."""
        n = self.n
        t_signs = decode_many(np.asarray([target], dtype=np.int64), n)[0]
        subs = [int(encode_many(t_signs[k][None])[0]) for k in self.keep]
        rows = [self._row(int(self._index(np.asarray([c]))[0])) for c in subs]

        def h(codes) -> np.ndarray:
            codes = np.asarray(codes, dtype=np.int64)
            s = decode_many(codes, n)
            ham = np.asarray([int(c ^ target).bit_count() for c in codes.tolist()], dtype=np.int64)
            best = np.zeros(codes.size, dtype=np.int64)
            for k, row, sub in zip(self.keep, rows, subs):
                c = encode_many(s[:, k])
                sub_ham = np.asarray([int(x ^ sub).bit_count() for x in c.tolist()], dtype=np.int64)
                best = np.maximum(best, row[self._index(c)].astype(np.int64) - sub_ham)
            return ham + best

        return h


class PairBound:
    """The same bound from the (n-2)-point restrictions (delete two points; the argument of the
    module docstring applies unchanged, so it is consistent too), read from the excess table of
    ``service.core.graph.bounds`` (one table lookup per pair: no search per target). Weaker than
    :class:`RestrictionBound` but free after the table (at n = 8: the n = 6 table, 35 MB)."""

    def __init__(self, n: int, sub_codes: np.ndarray, excess: np.ndarray):
        self.n = n
        self.codes = np.asarray(sub_codes, dtype=np.int64)
        self.excess = excess
        pos = triple_index(n)
        self.keep = [
            np.asarray(sorted(pos[t] for t in combinations([x for x in range(n) if x not in pair], 3)), dtype=np.intp)
            for pair in combinations(range(n), 2)
        ]

    def _index(self, sub: np.ndarray) -> np.ndarray:
        j = np.minimum(np.searchsorted(self.codes, sub), self.codes.size - 1)
        if not (self.codes[j] == sub).all():
            raise InvalidInput(f"a restriction is no stratum of {self.n - 2} points")
        return j

    def for_target(self, target: int):
        n = self.n
        t_signs = decode_many(np.asarray([target], dtype=np.int64), n)[0]
        ys = [int(self._index(encode_many(t_signs[k][None]))[0]) for k in self.keep]
        cols = [(self.excess[y >> 2], 2 * (y & 3)) for y in ys]

        def h(codes) -> np.ndarray:
            codes = np.asarray(codes, dtype=np.int64)
            s = decode_many(codes, n)
            ham = np.asarray([int(c ^ target).bit_count() for c in codes.tolist()], dtype=np.int64)
            best = np.zeros(codes.size, dtype=np.int64)
            for k, (col, sh) in zip(self.keep, cols):
                best = np.maximum(best, (col[self._index(encode_many(s[:, k]))] >> sh) & 3)
            return ham + 2 * best

        return h


class OrbitGraph:
    """Lookups of an :class:`~service.core.build.orbits.OrbitStratification` by relabelling."""

    def __init__(self, strat):
        self.s = strat
        self.n = strat.n
        self.T = comb(self.n, 3)
        self.triples = triples(self.n)
        self._frames: OrderedDict[int, tuple[int, tuple[int, ...]]] = OrderedDict()

    # ------------------------------------------------------------------ one stratum
    def frame(self, code: int) -> tuple[int, tuple[int, ...]]:
        """(orbit, g): act(g, stratum) is the orbit's representative. NotFound if the code is
        no stratum (NotAStratum: it breaks a 4- or 5-point relation)."""
        code = int(code)
        got = self._frames.get(code)
        if got is not None:
            return got
        if not 0 <= code < 1 << self.T:
            raise InvalidInput(f"a stratum code of n={self.n} lies in 0..2**{self.T}-1; got {code}")
        lab, perm, _ = sn_canonical(decode_many(np.asarray([code], dtype=np.int64), self.n), self.n)
        j = int(np.searchsorted(self.s.labels, lab[0]))
        if j >= self.s.n_orbits or int(self.s.labels[j]) != int(lab[0]):
            raise NotAStratum(f"n={self.n}: {code} is no stratum (its signs break a 4- or 5-point relation)")
        got = (j, tuple(int(x) for x in perm[0]))
        self._frames[code] = got
        if len(self._frames) > _FRAMES:
            self._frames.popitem(last=False)
        return got

    def classify(self, points) -> dict:
        """The stratum of one configuration of n points (signs exact for the numbers given):
        :meth:`stratum`'s answer, or ``on_wall`` with the collinear triples (1-based)."""
        signs = orientation_signs(points)
        if signs.ndim != 1 or signs.shape[0] != self.T:
            raise InvalidInput(f"give {self.n} points as an ({self.n}, 2) array")
        if (signs == 0).any():
            zero = np.flatnonzero(signs == 0).tolist()
            return {"on_wall": True, "zero_triples": [[x + 1 for x in self.triples[p]] for p in zero]}
        return {"on_wall": False, **self.stratum(int(encode_many(signs[None])[0]))}

    def stratum(self, code: int) -> dict:
        """code, orbit, its label, g (act(g, stratum) = label), stabiliser, orbit size, degree
        and a witness (the representative's, relabelled by g^-1; exact)."""
        o, g = self.frame(code)
        ginv = np.argsort(g)
        signs = decode_many(np.asarray([code], dtype=np.int64), self.n)[0]
        return {
            "cyclic": self.cyclic_label(signs),
            "code": int(code),
            "orbit": o,
            "label": int(self.s.labels[o]),
            "perm": list(g),
            "stabiliser": int(self.s.stabiliser[o]),
            "orbit_size": factorial(self.n) // int(self.s.stabiliser[o]),
            "degree": int(self.s.degree[o]),
            "witness": np.asarray(self.s.witness[o])[ginv],
        }

    def cyclic_label(self, signs: np.ndarray) -> int:
        """The stratum's cyclic state (appendix C): the lowest of its n rotations p_i -> p_(i+k),
        an orbit of a subgroup, had from the stratum alone."""
        n = self.n
        best = None
        for k in range(n):
            src, sgn = action_table(tuple((i + k) % n for i in range(n)))
            c = int(encode_many((signs[src] * sgn)[None])[0])
            best = c if best is None or c < best else best
        return best

    def _mapped(self, code: int):
        o, g = self.frame(code)
        ginv = tuple(int(x) for x in np.argsort(g))
        src, _ = action_table(ginv)  # stratum[t] = rep[src[t]] * sgn[t]
        where = np.argsort(src)  # rep position p -> stratum position where[p]
        sl = self.s.flips_of(o)
        return o, g, ginv, sl, where[np.asarray(self.s.flip_pos[sl], dtype=np.intp)]

    def neighbour_codes(self, code: int) -> np.ndarray:
        _, _, _, _, pos = self._mapped(code)
        return int(code) ^ (np.int64(1) << (self.T - 1 - pos.astype(np.int64)))

    def neighbours(self, code: int) -> list[dict]:
        """Every stratum one wall away, with the position and triple (1-based) crossed, the
        middle point (1-based) and an integer wall witness in the stratum's own labelling."""
        o, g, ginv, sl, pos = self._mapped(code)
        walls = np.asarray(self.s.flip_wall[sl])[:, list(ginv)]
        mids = np.asarray(g)[np.asarray(self.s.flip_middle[sl], dtype=np.intp)]
        out = []
        for t, w, m in sorted(zip(pos.tolist(), walls, mids.tolist()), key=lambda x: x[0]):
            out.append({
                "code": int(code) ^ (1 << (self.T - 1 - t)),
                "pos": t,
                "triple": [x + 1 for x in self.triples[t]],
                "middle": int(m) + 1,
                "wall": w,
            })
        return out

    # ------------------------------------------------------------------ transitions
    def shortest_path(self, source: int, target: int, bound: RestrictionBound | None = None,
                      max_expanded: int = 200_000) -> tuple[list[int], int]:
        """(codes of a shortest path source..target, strata expanded), by A* with ``bound``
        (Hamming distance without one). InvalidInput past ``max_expanded`` expansions."""
        source, target = int(source), int(target)
        self.frame(source), self.frame(target)
        if bound is None:
            def h(codes):
                return np.asarray([int(c ^ target).bit_count() for c in np.asarray(codes).tolist()], dtype=np.int64)
        else:
            h = bound.for_target(target)
        g_cost = {source: 0}
        parent = {source: source}
        heap = [(int(h([source])[0]), 0, source)]  # (f, -g: deeper first among equal f, code)
        closed = set()
        expanded = 0
        while heap:
            _f, neg, x = heapq.heappop(heap)
            gc = -neg
            if x in closed or gc != g_cost[x]:
                continue
            if x == target:
                path = [x]
                while path[-1] != source:
                    path.append(parent[path[-1]])
                return path[::-1], expanded
            closed.add(x)
            expanded += 1
            if expanded > max_expanded:
                raise InvalidInput(f"the search expanded {max_expanded} strata without reaching the target")
            nbrs = [int(c) for c in self.neighbour_codes(x).tolist() if int(c) not in closed]
            fresh = [c for c in nbrs if g_cost.get(c, 1 << 30) > gc + 1]
            if not fresh:
                continue
            hs = h(fresh)
            for c, hc in zip(fresh, hs.tolist()):
                g_cost[c] = gc + 1
                parent[c] = x
                heapq.heappush(heap, (gc + 1 + int(hc), -(gc + 1), c))
        raise NoPath(f"n={self.n}: no path joins {source} and {target}")
