"""Integer witnesses of every S_n orbit, grown point by point from one triangle.

The realisations of the orbit representatives of n - 1 each take an n-th point in every cell of
their line arrangement (``service.core.geometry.cells.extend_in_cells``). Such a configuration
starts with a representative of n - 1, so its sign vector is one of the extensions that
``service.core.strata.orbits`` labelled: a look-up gives its orbit and the relabelling that
carries it to the orbit's representative, and the relabelled configuration realises that
representative (re-checked exactly). Growing this way reaches most orbits but not provably all:
which cells exist depends on the realisation, not only on its signs. The orbits it misses are
reached across walls (``service.core.strata.orbitflips``).

>>> pools, missing = grow_pools(6, pool_size=4)
>>> len(pools), missing.tolist()
(20, [])
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..errors import InvalidInput, WitnessError
from ..geometry.cells import extend_in_cells
from ..geometry.orientation import integer_signs
from ..geometry.signs import encode_many
from .orbits import extension_frames, orbits

__all__ = ["grow_pools", "transport", "TRIANGLE"]

#: the realisation of the one orbit of 3 points ('+': counter-clockwise)
TRIANGLE = np.asarray([[[0, 0], [1, 0], [0, 1]]], dtype=np.int64)
_CHUNK = 128


def transport(X: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(orbit (M,), realisations (M, n, 2)): each integer configuration X[i] (whose first n - 1
    points realise a representative of n - 1) relabelled to realise its orbit's representative.
    WitnessError if a sign vector is no extension (it would be no stratum)."""
    ext, which, perm = extension_frames(n)
    code = encode_many(integer_signs(X))
    j = np.minimum(np.searchsorted(ext, code), ext.size - 1)
    if not (ext[j] == code).all():
        raise WitnessError(f"n={n}: a grown configuration's signs are no extension of a representative")
    P = np.take_along_axis(X, perm[j][:, :, None], axis=1)
    labels = orbits(n).labels
    if not (encode_many(integer_signs(P)) == labels[which[j]]).all():
        raise WitnessError(f"n={n}: a relabelled realisation does not realise its representative")
    return which[j], P


@lru_cache(maxsize=None)
def grow_pools(n: int, pool_size: int = 16, limit: int = 1 << 10) -> tuple[dict[int, np.ndarray], np.ndarray]:
    """({orbit: (K, n, 2) int64 realisations of its representative}, orbits not reached).

    Up to ``pool_size`` realisations per orbit, smallest coordinates first; every realisation
    of n - 1 (those reached) takes a new point in every cell."""
    if not 3 <= n <= 8:
        raise InvalidInput(f"witnesses are grown for 3 <= n <= 8; got n={n}")
    if n == 3:
        return {0: TRIANGLE.copy()}, np.zeros(0, dtype=np.int64)
    prev, _ = grow_pools(n - 1, pool_size, limit)
    base = np.concatenate([prev[o] for o in sorted(prev)])
    best: dict[int, np.ndarray] = {}
    for lo in range(0, len(base), _CHUNK):
        X = extend_in_cells(base[lo : lo + _CHUNK], limit)
        if not len(X):
            continue
        orbit, P = transport(X, n)
        size = np.abs(P).reshape(len(P), -1).max(axis=1)
        order = np.lexsort((size, orbit))
        o_sorted = orbit[order]
        uniq, first = np.unique(o_sorted, return_index=True)
        ends = np.append(first[1:], len(order))
        for o, a, b in zip(uniq.tolist(), first.tolist(), ends.tolist()):
            got = P[order[a : min(b, a + pool_size)]]
            if o in best:
                got = np.concatenate([best[o], got])
                got = got[np.argsort(np.abs(got).reshape(len(got), -1).max(axis=1), kind="stable")]
                got = np.unique(got, axis=0) if len(got) > pool_size else got
            best[o] = got[:pool_size]
    missing = np.setdiff1d(np.arange(orbits(n).n_orbits), np.asarray(sorted(best), dtype=np.int64))
    return best, missing
