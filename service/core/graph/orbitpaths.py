"""Shortest paths over a state kind whose states are orbits of a group, read off the per-orbit
distance table (:mod:`service.core.graph.distances`) instead of searched on the quotient graph.

Let G be the group of relabellings whose orbits are the states (``sn``: S_n, ``cyclic``: the
n-cycle's C_n, no reflections). G acts on the stratum graph (relabelling maps walls to walls),
and for states A != B and any member a of A,

    d_q(A, B) = min over the members m of B of d(a, m).

(<=) a stratum path a = x_0, ..., x_L = m projects onto a walk of states in which consecutive
states are equal (two adjacent strata of one state: a self-loop) or adjacent; dropping the
repeats leaves a quotient path of at most L steps. (>=) a quotient path A = S_0, ..., S_L = B
lifts from a: S_0 S_1 adjacent means some edge (y_0, y_1) with y_0 = h.a for an h in G, and
h^-1 moves it to an edge from a into S_1; so on, L crossings from a into B. The projection of a
shortest path from a to the nearest member therefore has no repeated state (dropping one would
give a shorter quotient path, then a shorter lift), whether or not the kind has self-loops: it
is a shortest quotient path.

In the frame of a (relabelled by y, which takes a to its orbit's source s), d(a, m) = d(y.m, s),
so every candidate reads one table row: the residue of y.m mod 3, and the walk down the residues
has exactly d(y.m, s) steps. The candidates are ordered by the Hamming distance H(y.m, s) raised
to the least value of its parity with the table's residue mod 3 (a lower bound, exact unless H
misses by 6 or more); walks run from the lowest, each given up once it reaches the best length
found, until the next bound is no lower (branch and bound: exact).

>>> from dataclasses import replace
>>> from service.core.graph.atlas import Atlas
>>> from service.core.build.stratify import build_stratification
>>> s = build_stratification(5, compact=True)
>>> a, searched = Atlas(s), Atlas(replace(s, distances=None))
>>> rows = a._quotient_adjacency("cyclic", None)
>>> steps = orbit_state_path(a, "cyclic", 0, 40, rows)
>>> len(steps) - 1 == searched.shortest_state_path("cyclic", 0, 40).length, steps[0], steps[-1][0]
(True, (0, -1), 40)
"""

from __future__ import annotations

from bisect import bisect_left

import numpy as np

from ..errors import InvalidInput
from .distances import UNREACHABLE

__all__ = ["MAX_MEMBERS", "orbit_state_path"]

#: targets of more members (sn states at n = 7: 720 to 5040) are searched on the quotient:
#: a bound and a residue per member cost more than a search over 242 states
MAX_MEMBERS = 64


def orbit_state_path(atlas, kind: str, source: int, target: int, rows) -> list[tuple[int, int]] | None:
    """A shortest path from state ``source`` to state ``target`` (source != target) of the
    orbit kind ``kind`` as (state, edge) steps, edge -1 for the start and otherwise the
    lowest-numbered stratum adjacency realising the step (read from ``rows``, the kind's
    :meth:`~service.core.graph.search.Search._quotient_adjacency` with every point movable); None
    when no member of the target is reachable, or when it has more than :data:`MAX_MEMBERS`
    (the search is then faster). Needs ``atlas._distances``."""
    dist = atlas._distances
    order, starts = atlas._members_index(kind)
    a = int(order[starts[source]])
    members = order[starts[target] : starts[target + 1]]
    if members.size > MAX_MEMBERS:
        return None
    o, s_o, y = dist.frame(a)  # y takes a to s_o: d(a, m) = d(y.m, s_o)
    img = dist._act(y, atlas.codes[members])
    starts_at = np.searchsorted(atlas.codes, img)
    if (starts_at >= atlas.n_strata).any() or not np.array_equal(atlas.codes[starts_at], img):
        raise InvalidInput(f"n={atlas.n}: the stratification is not closed under relabelling")
    best = _nearest(atlas, dist, o, s_o, img, starts_at.tolist())
    if best is None:
        return None
    # back to the original labelling: a path from the member to a, reversed
    nodes = dist.unmap(best, y)
    if nodes[-1] != a:
        raise InvalidInput(f"n={atlas.n}: the distance table does not match the stratification")
    states = atlas._state_index(kind)[1][nodes[::-1]].tolist()
    if states[0] != source or states[-1] != target:
        raise InvalidInput(f"n={atlas.n}: a walk read off the distance table leaves the {kind} states")
    steps = [(source, -1)]
    csr = getattr(rows, "indptr", None) is not None  # CSR rows: a bisection, not a row's list
    for p, q in zip(states, states[1:]):
        if csr:
            lo, hi = rows.indptr[p], rows.indptr[p + 1]
            i = bisect_left(rows.nbr, q, lo, hi)
            e = rows.edge[i] if i < hi and rows.nbr[i] == q else None
        else:
            e = next((e for v, e in rows[p] if v == q), None)
        if e is None:  # two strata of one state adjacent on a shortest path: d_q would be shorter
            raise InvalidInput(f"n={atlas.n}: a shortest walk repeats a {kind} state")
        steps.append((q, int(e)))
    return steps


def _nearest(atlas, dist, o: int, s_o: int, img: np.ndarray, starts: list[int]) -> list[int] | None:
    """The walk down row o of the table from the start nearest to s_o among ``starts``
    (strata of codes ``img``), the first in ``starts`` order among the nearest; None when none
    is reachable. Branch and bound on the Hamming distance raised to the table's residue (at
    n = 7 over cyclic: 1.06 walks a query; the subset bound, consulted first, cost more than
    the walks it saved)."""
    ham = np.bitwise_count(img ^ atlas._code_list[s_o]).tolist()
    candidates = []
    for k, w in enumerate(starts):
        r = dist.residue(o, w)
        if r != UNREACHABLE:
            low = ham[k]
            candidates.append((low + 2 * (2 * (r - low) % 3), k, w))  # parity of low, residue r
    candidates.sort()
    best = None
    for low, _, w in candidates:
        if best is not None and low >= len(best) - 1:
            break
        walk = dist._descend(w, s_o, o, None if best is None else len(best) - 2)
        if walk is not None:
            best = walk
    return best
