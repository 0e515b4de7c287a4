"""Every stratum of Conf_n(R^2): the valid sign vectors, found by adding one point at a time.

The strata of n points restrict to strata of the first n-1, so the candidates for n are the
strata of n-1 followed by every choice of the C(n-1,2) new signs (those with largest index n);
only the 4- and 5-point relations involving the new point need checking. For n = 6 that is
264 * 2**10 candidates instead of 2**20. Witnesses (``service.core.witness``) then prove each
stratum realisable; the exact adjacency candidates are the one-sign flips between strata.

>>> [len(enumerate_strata(n)) for n in (3, 4, 5)]
[2, 14, 264]
"""

from __future__ import annotations

from functools import lru_cache
from math import comb

import numpy as np

from .chirotope import valid_mask
from .errors import InvalidInput
from .signs import MAX_CODE_N, decode_many

__all__ = ["enumerate_strata", "flip_candidates"]


@lru_cache(maxsize=None)
def _strata(n: int) -> np.ndarray:
    if n == 3:
        return np.asarray([0, 1], dtype=np.int64)
    prev = _strata(n - 1)
    new = comb(n - 1, 2)
    codes = ((prev[:, None] << new) | np.arange(1 << new, dtype=np.int64)[None, :]).reshape(-1)
    keep = []
    for lo in range(0, codes.shape[0], 1 << 18):
        block = codes[lo : lo + (1 << 18)]
        keep.append(block[valid_mask(decode_many(block, n), n, newest_only=True)])
    out = np.concatenate(keep)
    out.sort()
    return out


def enumerate_strata(n: int) -> np.ndarray:
    """Sorted codes of every valid (for n <= 8: realisable) sign vector of n points."""
    if not 3 <= n <= MAX_CODE_N:
        raise InvalidInput(f"strata are enumerated for 3 <= n <= {MAX_CODE_N}; got {n}")
    return _strata(n).copy()


def flip_candidates(codes: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(a, b, pos): index pairs a < b of strata differing in exactly the sign at ``pos``."""
    T = comb(n, 3)
    a_all, b_all, p_all = [], [], []
    for pos in range(T):
        flipped = codes ^ (np.int64(1) << (T - 1 - pos))
        j = np.searchsorted(codes, flipped)
        j = np.minimum(j, len(codes) - 1)
        hit = (codes[j] == flipped) & (flipped > codes)
        a = np.nonzero(hit)[0]
        a_all.append(a)
        b_all.append(j[hit])
        p_all.append(np.full(a.shape, pos, dtype=np.int64))
    return (
        np.concatenate(a_all).astype(np.int64),
        np.concatenate(b_all).astype(np.int64),
        np.concatenate(p_all),
    )
