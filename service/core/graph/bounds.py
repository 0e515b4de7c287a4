"""A lower bound on the crossing distance from the sub-configurations of n - 1 points.

Deleting point d from a configuration of n points leaves one of n - 1 points, whose sign vector
is the n-point one without the triples through d (the remaining triples keep their order). A
wall crossing of the n points moves this restriction across one wall when the crossed triple
avoids d, and leaves it in place otherwise. So a path of L crossings from u to t crosses the
triples avoiding d at least d'(u - d, t - d) times, the shortest distance between the
restrictions in the (n - 1)-point stratification, and every other triple at least as often as it
differs. Writing the excess e_d = d'(u - d, t - d) - Hamming(u - d, t - d) (an even number),

    L >= Hamming(u, t) + max_d e_d(u, t).

Along any edge Hamming(u, t) + e_d(u, t) changes by exactly one for every d, so the bound is a
consistent A* heuristic, and it is never weaker than the Hamming distance. At n = 7 it equals
the distance for 89 % of random pairs (Hamming alone: 43 %).

:class:`SubsetBound` keeps, for the n-point stratification, the index of each stratum's n
restrictions (an (S, n) uint16 array) and the (n - 1)-point excess table (K x K, e / 2 capped at
3, two bits per entry). The table needs one breadth-first search per S_{n-1} orbit of the
(n - 1)-point stratification; every other row is a relabelling of one of those.

>>> from service.core.graph.atlas import Atlas
>>> from service.core.build.stratify import build_stratification
>>> a5, a4 = Atlas(build_stratification(5)), Atlas(build_stratification(4))
>>> bound = SubsetBound(a5, a4)
>>> h = bound.heuristic(a5.index_of(0))
>>> h(a5.index_of(0)), h(a5.index_of(0b1111111111)) >= 10
(0, True)
"""

from __future__ import annotations

from collections import deque
from itertools import combinations

import numpy as np

from ..errors import InvalidInput
from ..geometry.signs import n_triples, triple_index
from ..strata.symmetry import all_permutations

__all__ = ["SubsetBound", "excess_table", "restriction_index", "unpack"]

#: the excess (in pairs of crossings) is stored in two bits: larger values are capped, which
#: keeps the bound consistent (a minimum of two consistent bounds)
_CAP = 3


def _put(packed: np.ndarray, s: np.ndarray, rows: np.ndarray) -> None:
    """Store table rows ``s`` (distinct) in the layout of :func:`excess_table`."""
    for j in range(4):
        at = (s & 3) == j
        packed[s[at] >> 2] |= rows[at] << (2 * j)


def unpack(packed: np.ndarray, k: int) -> np.ndarray:
    """The (K, K) table of :func:`excess_table`, one byte an entry (for tests and checks)."""
    return ((packed[:, None, :] >> (2 * np.arange(4, dtype=np.uint8))[None, :, None]) & 3).reshape(-1, k)[:k]


def _bfs(indptr: np.ndarray, nbr: np.ndarray, source: int, size: int) -> np.ndarray:
    """Distances (int32, -1 unreachable) from ``source`` over CSR rows, one frontier a step."""
    dist = np.full(size, -1, dtype=np.int32)
    dist[source] = 0
    frontier = np.asarray([source], dtype=np.int64)
    step = 0
    while frontier.size:
        step += 1
        lo, hi = indptr[frontier], indptr[frontier + 1]
        counts = hi - lo
        idx = np.repeat(lo - np.concatenate([[0], np.cumsum(counts)[:-1]]), counts) + np.arange(counts.sum())
        nxt = np.unique(nbr[idx])
        nxt = nxt[dist[nxt] < 0]
        dist[nxt] = step
        frontier = nxt
    return dist


def _code_lookup(codes: np.ndarray, bits: int):
    """code -> index in ``codes`` (sorted), -1 where absent: a table for short codes."""
    if bits <= 24:
        table = np.full(1 << bits, -1, dtype=np.int32)
        table[codes] = np.arange(codes.size, dtype=np.int32)
        return lambda c: table[c]

    def find(c):
        i = np.minimum(np.searchsorted(codes, c), codes.size - 1)
        return np.where(codes[i] == c, i, -1)

    return find


def excess_table(sub) -> np.ndarray:
    """(ceil(K / 4), K) uint8: for strata x, y of the atlas ``sub``, min(3, (d(x, y) -
    Hamming(x, y)) / 2) in two bits, at byte [y // 4, x], bits 2 (y % 4) and up: one target's
    column is one contiguous row, read with a fixed shift.

    One BFS per S_m orbit (``sub``'s ``sn`` states, m = sub.n); row g.r is row r relabelled:
    d(g.r, g.y) = d(r, y). Needs a stratification closed under relabelling and connected."""
    k, m = sub.n_strata, sub.n
    codes = np.asarray(sub.codes, dtype=np.int64)
    t = n_triples(m)
    find = _code_lookup(codes, t)
    if "sn" in sub.strat.states:
        order, starts = sub._members_index("sn")
        reps = np.asarray(order[starts[:-1]], dtype=np.int64)
    else:
        reps = np.arange(k, dtype=np.int64)
    rep_rows = np.empty((reps.size, k), dtype=np.uint8)
    for i, r in enumerate(reps.tolist()):
        d = _bfs(sub._indptr, sub._nbr, r, k)
        if (d < 0).any():
            raise InvalidInput(f"the {m}-point stratification is not connected")
        ham = np.bitwise_count(codes ^ codes[r]).astype(np.int32)
        rep_rows[i] = np.minimum((d - ham) // 2, _CAP)
    packed = np.zeros(((k + 3) // 4, k), dtype=np.uint8)
    filled = np.zeros(k, dtype=bool)
    filled[reps] = True
    _put(packed, reps, rep_rows)
    if filled.all():
        return packed
    # relabelling by g moves code bits and flips some: g.x = bits of x permuted, xor a mask,
    # applied with one 256-entry table per byte of the code
    src, sgn = all_permutations(m)
    dest = np.empty_like(src)
    dest[np.arange(src.shape[0])[:, None], t - 1 - src] = t - 1 - np.arange(t)  # old bit -> new bit
    flip = ((sgn < 0) * (np.int64(1) << np.arange(t - 1, -1, -1, dtype=np.int64))).sum(axis=1)
    nbytes = (t + 7) // 8
    dest = np.concatenate([dest, np.full((dest.shape[0], 8 * nbytes - t), -1)], axis=1)
    bits = (np.arange(256)[:, None] >> np.arange(8)) & 1  # (256, 8)
    byte_of = [(codes >> (8 * b)) & 255 for b in range(nbytes)]
    for g in range(src.shape[0]):
        img = np.full(k, flip[g], dtype=np.int64)
        for b in range(nbytes):
            d = dest[g, 8 * b : 8 * b + 8]
            table = (bits * np.where(d >= 0, np.int64(1) << np.maximum(d, 0), 0)).sum(axis=1)
            img ^= table[byte_of[b]]
        p = find(img)  # index of g.x for every stratum x
        if (p < 0).any():
            raise InvalidInput(f"the {m}-point stratification is not closed under relabelling")
        s = p[reps]
        new = ~filled[s]
        if not new.any():
            continue
        s, which = np.unique(s[new], return_index=True)
        rows = np.empty((s.size, k), dtype=np.uint8)
        rows[:, p] = rep_rows[np.nonzero(new)[0][which]]
        _put(packed, s, rows)
        filled[s] = True
        if filled.all():
            break
    return packed


def restriction_index(atlas, sub) -> np.ndarray:
    """(S, n) uint16: index in ``sub`` (the (n-1)-point atlas) of each stratum with point d
    deleted, column d. InvalidInput when a restriction is not a stratum of ``sub``."""
    n, t = atlas.n, n_triples(atlas.n)
    if sub.n != n - 1 or sub.n_strata >= 1 << 16:
        raise InvalidInput(f"a restriction index needs the {n - 1}-point atlas with < 65536 strata")
    codes = np.asarray(atlas.codes, dtype=np.int64)
    find = _code_lookup(np.asarray(sub.codes, dtype=np.int64), n_triples(n - 1))
    pos = triple_index(n)
    out = np.empty((codes.size, n), dtype=np.uint16)
    nbytes = (t + 7) // 8
    chunks = [((codes >> (8 * b)) & 255) for b in range(nbytes)]
    for d in range(n):
        keep = sorted(pos[tr] for tr in combinations([x for x in range(n) if x != d], 3))
        sub_bit = {t - 1 - p: len(keep) - 1 - i for i, p in enumerate(keep)}  # code bit -> sub bit
        sub_code = np.zeros(codes.size, dtype=np.int64)
        for b, chunk in enumerate(chunks):
            table = np.zeros(256, dtype=np.int64)
            for v in range(256):
                table[v] = sum(1 << sub_bit[8 * b + j] for j in range(8) if v >> j & 1 and 8 * b + j in sub_bit)
            sub_code |= table[chunk]
        idx = find(sub_code)
        if (idx < 0).any():
            raise InvalidInput(f"a restriction of an {n}-point stratum is not a stratum of the {n - 1}-point atlas")
        out[:, d] = idx
    return out


class SubsetBound:
    """The bound Hamming(v, t) + 2 max_d excess(v - d, t - d) of the module docstring, for
    the strata of ``atlas``, from the (n - 1)-point atlas ``sub``."""

    def __init__(self, atlas, sub):
        self.n = atlas.n
        self.rows = restriction_index(atlas, sub)
        self.excess = excess_table(sub)
        self._rows = memoryview(self.rows.reshape(-1))
        self._k = sub.n_strata
        self._codes = atlas._code_list

    @property
    def nbytes(self) -> int:
        return int(self.rows.nbytes + self.excess.nbytes)

    def heuristic(self, target: int):
        """h(v): the lower bound on the crossings from stratum v to stratum ``target``."""
        return self._functions(target)[0]

    def descent(self, target: int):
        """(h, fits): the bound to ``target`` and ``fits(v, r)``, which says h(v) <= r and
        reads the excess table only when the Hamming distance leaves it a say."""
        return self._functions(target)

    def _functions(self, target: int):
        n, rows, codes = self.n, self._rows, self._codes
        ys = self.rows[target].tolist()
        cols = [self.excess[y >> 2].tobytes() for y in ys]  # 2 us: the packed columns as bytes
        shifts = [2 * (y & 3) for y in ys]
        ct = codes[target]
        if n == 7:  # the served case, unrolled
            c0, c1, c2, c3, c4, c5, c6 = cols
            s0, s1, s2, s3, s4, s5, s6 = shifts

            def excess(v: int) -> int:
                b = 7 * v
                return max(c0[rows[b]] >> s0 & 3, c1[rows[b + 1]] >> s1 & 3, c2[rows[b + 2]] >> s2 & 3,
                           c3[rows[b + 3]] >> s3 & 3, c4[rows[b + 4]] >> s4 & 3, c5[rows[b + 5]] >> s5 & 3,
                           c6[rows[b + 6]] >> s6 & 3)

            def none(v: int) -> bool:
                b = 7 * v
                return not (c0[rows[b]] >> s0 & 3 or c1[rows[b + 1]] >> s1 & 3 or c2[rows[b + 2]] >> s2 & 3
                            or c3[rows[b + 3]] >> s3 & 3 or c4[rows[b + 4]] >> s4 & 3
                            or c5[rows[b + 5]] >> s5 & 3 or c6[rows[b + 6]] >> s6 & 3)
        else:
            pairs = list(enumerate(zip(cols, shifts)))

            def excess(v: int) -> int:
                b = n * v
                return max(c[rows[b + d]] >> sh & 3 for d, (c, sh) in pairs)

            def none(v: int) -> bool:
                return excess(v) == 0

        def h(v: int) -> int:
            return (codes[v] ^ ct).bit_count() + 2 * excess(v)

        def fits(v: int, r: int) -> bool:
            room = r - (codes[v] ^ ct).bit_count()
            if room < 2:
                return room >= 0 and none(v)
            return room >= 2 * _CAP or 2 * excess(v) <= room

        return h, fits
