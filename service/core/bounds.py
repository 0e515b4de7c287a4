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

>>> from service.core.graph import Atlas
>>> from service.core.stratify import build_stratification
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

from .errors import InvalidInput
from .signs import n_triples, triple_index
from .symmetry import all_permutations

__all__ = ["SubsetBound", "excess_table", "restriction_index"]

#: the excess (in pairs of crossings) is stored in two bits: larger values are capped, which
#: keeps the bound consistent (a minimum of two consistent bounds)
_CAP = 3
_UNPACK = ((np.arange(256, dtype=np.uint8)[:, None] >> np.array([0, 2, 4, 6], dtype=np.uint8)) & 3).astype(np.uint8)


def _pack(rows: np.ndarray) -> np.ndarray:
    """(m, K) values 0..3 -> (m, ceil(K / 4)) uint8, four entries a byte, lowest bits first."""
    m, k = rows.shape
    pad = np.zeros((m, -k % 4), dtype=np.uint8)
    q = np.concatenate([rows.astype(np.uint8), pad], axis=1).reshape(m, -1, 4)
    return q[..., 0] | (q[..., 1] << 2) | (q[..., 2] << 4) | (q[..., 3] << 6)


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
    """(K, ceil(K / 4)) uint8: for strata x, y of the atlas ``sub``, min(3, (d(x, y) -
    Hamming(x, y)) / 2) in two bits (entry y of row x at byte y // 4, bits 2 (y % 4)).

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
    packed = np.zeros((k, (k + 3) // 4), dtype=np.uint8)
    filled = np.zeros(k, dtype=bool)
    filled[reps] = True
    packed[reps] = _pack(rep_rows)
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
        packed[s] = _pack(rows)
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
        n, k, rows, codes = self.n, self._k, self._rows, self._codes
        cols = [_UNPACK[self.excess[int(y)]].reshape(-1)[:k].tobytes() for y in self.rows[target].tolist()]
        ct = codes[target]
        if n == 7:  # the served case, unrolled
            c0, c1, c2, c3, c4, c5, c6 = cols

            def h(v: int) -> int:
                b = 7 * v
                m = max(c0[rows[b]], c1[rows[b + 1]], c2[rows[b + 2]], c3[rows[b + 3]],
                        c4[rows[b + 4]], c5[rows[b + 5]], c6[rows[b + 6]])
                return (codes[v] ^ ct).bit_count() + 2 * m

            return h
        pairs = list(enumerate(cols))

        def h(v: int) -> int:
            b = n * v
            return (codes[v] ^ ct).bit_count() + 2 * max(c[rows[b + d]] for d, c in pairs)

        return h
