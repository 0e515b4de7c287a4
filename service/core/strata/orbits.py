"""The S_n orbits of the strata, found from the orbits of n - 1 without the table of strata.

Every stratum of n points restricts to a stratum of its first n - 1, and relabelling p1..p(n-1)
(fixing pn) carries the one-point extensions of a stratum to those of its relabelling. So every
S_n orbit of n-point strata holds an extension of an S_(n-1) orbit representative, and the
orbits of n are the distinct S_n labels (:func:`~service.core.strata.relabel.sn_canonical`) of
the extensions of the representatives of n - 1 (``extend_codes``: the sign vectors passing
every 4-point and Grassmann-Pluecker relation).

Two counts of the strata of n come out, each computed its own way:

- *by extension*: sum over the orbits O of n - 1 of |O| times the number of extensions of O's
  representative (every stratum of n - 1 has as many extensions as its representative);
- *by orbits*: sum over the orbits of n of n! / |stabiliser|.

They agree exactly when the labels found are true orbit invariants with the right stabilisers;
:func:`orbits` refuses to return otherwise. Together with a witness for every orbit
(``service.core.strata.orbitwitness``) this proves the orbit list complete: every stratum
passes the relations, every sign vector passing them lies in a listed orbit, and every listed
orbit is realised.

>>> o = orbits(6)
>>> o.n_orbits, o.n_strata, o.count_by_extension
(20, 11904, 11904)
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from math import comb, factorial

import numpy as np

from ..errors import InvalidInput, WitnessError
from ..geometry.signs import decode_many
from .enumerate import extend_codes
from .relabel import sn_canonical

__all__ = ["Orbits", "orbits", "extension_frames", "ORBITS_N_MAX"]

#: largest n whose orbits are listed (codes hold C(n,3) <= 63 bits)
ORBITS_N_MAX = 8


@dataclass(frozen=True)
class Orbits:
    """The S_n orbits of the strata of n points, each by its lowest member."""

    n: int
    labels: np.ndarray  # (O,) sorted codes of the lowest members
    stabiliser: np.ndarray  # (O,) order of each label's stabiliser in S_n
    count_by_extension: int  # strata of n counted by extending the orbits of n - 1
    extensions: int  # extensions of the representatives of n - 1 that were labelled

    @property
    def n_orbits(self) -> int:
        return int(self.labels.size)

    @property
    def sizes(self) -> np.ndarray:
        """(O,) members of each orbit: n! / |stabiliser|."""
        return factorial(self.n) // self.stabiliser

    @property
    def n_strata(self) -> int:
        return int(self.sizes.sum())

    def index(self, codes) -> np.ndarray:
        """(K,) orbit number of each label code; InvalidInput if one is no orbit's label."""
        codes = np.asarray(codes, dtype=np.int64)
        j = np.minimum(np.searchsorted(self.labels, codes), self.labels.size - 1)
        if not (self.labels[j] == codes).all():
            raise InvalidInput(f"n={self.n}: a code given is no orbit's lowest member")
        return j


_FRAMES: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}


def extension_frames(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(ext, orbit, perm): the sorted codes of the extensions of the representatives of n - 1,
    each one's orbit number and a relabelling ``perm`` with ``act(perm, ext) == label``."""
    orbits(n)
    return _FRAMES[n]


@lru_cache(maxsize=None)
def orbits(n: int) -> Orbits:
    """The S_n orbits of the strata of n points (3 <= n <= 8), with both counts checked."""
    if not 3 <= n <= ORBITS_N_MAX:
        raise InvalidInput(f"orbits are listed for 3 <= n <= {ORBITS_N_MAX}; got n={n}")
    if n == 3:  # '+' and '-': one orbit, a rotation of the triangle keeps it, a swap does not
        _FRAMES[3] = (np.asarray([0, 1], dtype=np.int64), np.zeros(2, dtype=np.int64), np.asarray([[0, 1, 2], [1, 0, 2]]))
        return Orbits(3, np.asarray([0], dtype=np.int64), np.asarray([3], dtype=np.int64), 2, 1)
    prev = orbits(n - 1)
    ext = extend_codes(prev.labels, n)
    parent = prev.index(ext >> comb(n - 1, 2))
    per_parent = np.bincount(parent, minlength=prev.n_orbits)
    by_extension = int((prev.sizes * per_parent).sum())
    label, perm, stab = sn_canonical(decode_many(ext, n), n)
    labels, first, which = np.unique(label, return_index=True, return_inverse=True)
    out = Orbits(n, labels, stab[first], by_extension, int(ext.size))
    _FRAMES[n] = (ext, which.reshape(-1), perm)
    if out.n_strata != by_extension:
        raise WitnessError(
            f"n={n}: the orbits hold {out.n_strata} strata but extending n - 1 gives {by_extension}"
        )
    return out
