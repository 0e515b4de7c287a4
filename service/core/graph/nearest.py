"""A shortest path to the nearest of many target strata (a state's members), by branch and bound
over exact distances read off the per-orbit distance table.

d(u, M) = min over t in M of d(u, t). Each d(u, t) is exact from one walk of
:class:`~service.core.graph.distances.OrbitDistances` (its length), and every t has a cheap lower
bound lb(t) <= d(u, t): the Hamming distance, or with a
:class:`~service.core.graph.bounds.SubsetBound` the Hamming distance plus twice the largest n - 1
point excess, evaluated for all candidates at once. Walking the candidates in ascending lb and
stopping as soon as the best length found is <= the next lb gives the exact minimum; the bound
is exact for most pairs at n = 7, so one walk usually settles it.

Only members that can still win are bounded: lb(t) <= Hamming(t) + 2 * cap, so once the
member of least Hamming distance has been walked, every member at Hamming distance at least
the best length found is out.

>>> from service.core.graph.atlas import Atlas
>>> from service.core.build.stratify import build_stratification
>>> a = Atlas(build_stratification(5, compact=True))
>>> members = a.members("sigma", a.state_labels("sigma")[3])
>>> steps = nearest_path(a, 0, members, a.codes[members])
>>> steps[-1][0] in set(members.tolist()), len(steps) - 1 == min(
...     len(a._distances.path(0, int(t))) - 1 for t in members)
(True, True)
"""

from __future__ import annotations

import numpy as np

__all__ = ["lower_bounds", "nearest_path"]


def lower_bounds(atlas, source: int, targets: np.ndarray, tcodes: np.ndarray) -> np.ndarray:
    """(k,) int64 lower bounds on d(source, t) for the targets: the subset bound of
    ``atlas._bound`` when it has one, else the Hamming distance."""
    ham = np.bitwise_count(tcodes ^ atlas._code_list[source]).astype(np.int64)
    bound = atlas._bound
    if bound is None or targets.size == 0:
        return ham
    ys = bound.rows[targets].astype(np.int64)  # (k, n) restrictions of the targets
    xs = bound.rows[source].astype(np.int64)  # (n,) restrictions of the source
    entry = bound.excess[ys >> 2, xs[None, :]] >> (2 * (ys & 3)).astype(np.uint8) & 3
    return ham + 2 * entry.max(axis=1).astype(np.int64)


def nearest_path(atlas, source: int, targets: np.ndarray, tcodes: np.ndarray) -> list[tuple[int, int]] | None:
    """A shortest path from ``source`` to the nearest of ``targets`` (stratum indices, their
    codes ``tcodes``), as (stratum, edge) steps, from ``atlas._distances``; None when no target
    is reachable. Among equally near targets, the first in ascending bound, then index."""
    table = atlas._distances
    ham = np.bitwise_count(tcodes ^ atlas._code_list[source]).astype(np.int64)
    first = int(np.argmin(ham))
    found = table.walk(source, int(targets[first]))
    best, best_t, best_walk = (len(found[0]) - 1, int(targets[first]), found) if found is not None else (None, -1, None)
    if best == ham[first]:  # no target is nearer than the least Hamming distance
        return table.path(source, best_t, found)
    keep = ham < best if best is not None else np.ones(ham.size, dtype=bool)
    keep[first] = False
    cand, cand_codes = targets[keep], tcodes[keep]
    lb = lower_bounds(atlas, source, cand, cand_codes)
    for i in np.lexsort((cand, lb)).tolist():
        if best is not None and lb[i] >= best:
            break
        found = table.walk(source, int(cand[i]))
        if found is not None and (best is None or len(found[0]) - 1 < best):
            best, best_t, best_walk = len(found[0]) - 1, int(cand[i]), found
    return None if best is None else table.path(source, best_t, best_walk)
