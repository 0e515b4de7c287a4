"""Compressed sparse rows of an undirected graph: the adjacency every search reads.

The lowest piece of :mod:`service.core.graph`: the atlas, the searches and the distance tables all
build or read these rows, so they live here and import nothing but numpy.
"""

from __future__ import annotations

import numpy as np

__all__ = ["_csr", "_Rows", "_ListRows", "_LIST_ARCS"]


def _csr(edge_a, edge_b, size: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(indptr, neighbour, edge) of the undirected graph, neighbours ascending; int32 rows.

    Edges come sorted by (a, b) with a < b, so stratum s lists first the edges (a, s), a < s,
    by a (a stable sort of b), then the edges (s, b) in their own order: one sort of E keys,
    not of 2E."""
    ea = np.asarray(edge_a, dtype=np.int64)
    eb = np.asarray(edge_b, dtype=np.int64)
    E = ea.size
    if E and not ((np.diff(ea) >= 0).all() and (ea < eb).all()):
        order = np.lexsort((eb, ea))
        ea, eb, eid = ea[order], eb[order], order
    else:
        eid = np.arange(E)
    if size < 2**31:  # int32 indices: half the memory traffic of the gathers and scatters below
        ea, eb = ea.astype(np.int32), eb.astype(np.int32)
    n_low = np.bincount(eb, minlength=size)  # edges reaching s from below
    n_high = np.bincount(ea, minlength=size)
    indptr = np.zeros(size + 1, dtype=np.int64)
    np.cumsum(n_low + n_high, out=indptr[1:])
    nbr = np.empty(2 * E, dtype=np.int32)
    edge = np.empty(2 * E, dtype=np.int32)
    # edge k of the sorted order lands at indptr[s] + (its rank among the edges of s), and the
    # rank is k minus the first sorted position of s: one gather of a per-stratum offset
    by_b = np.argsort(eb, kind="stable")
    first_b = np.zeros(size, dtype=np.int64)
    np.cumsum(n_low[:-1], out=first_b[1:])
    slot = (indptr[:-1] - first_b)[eb[by_b]] + np.arange(E)
    nbr[slot], edge[slot] = ea[by_b], eid[by_b]
    first_a = np.zeros(size, dtype=np.int64)
    np.cumsum(n_high[:-1], out=first_a[1:])
    slot = (indptr[:-1] + n_low - first_a)[ea] + np.arange(E)
    nbr[slot], edge[slot] = eb, eid
    return indptr, nbr, edge


#: quotient graphs of up to this many arcs are kept as Python lists (about 72 bytes an arc)
_LIST_ARCS = 400_000


class _ListRows(list):
    """The rows of a :class:`_Rows` as a list of lists, with its ``nbytes`` estimate."""

    def __init__(self, rows: "_Rows"):
        super().__init__(rows[u] for u in range(len(rows)))
        self.nbytes = 72 * len(rows.nbr) + 64 * len(rows)


class _Rows:
    """``rows[u]``: the (neighbour, edge) pairs of node u from CSR arrays, as Python ints."""

    __slots__ = ("indptr", "nbr", "edge", "nbytes")

    def __init__(self, indptr: np.ndarray, nbr: np.ndarray, edge: np.ndarray):
        self.nbytes = int(indptr.nbytes + nbr.nbytes + edge.nbytes)
        self.indptr, self.nbr, self.edge = (memoryview(np.ascontiguousarray(x)) for x in (indptr, nbr, edge))

    def __len__(self) -> int:
        return len(self.indptr) - 1

    def __getitem__(self, u: int) -> list[tuple[int, int]]:
        lo, hi = self.indptr[u], self.indptr[u + 1]
        return list(zip(self.nbr[lo:hi], self.edge[lo:hi]))
