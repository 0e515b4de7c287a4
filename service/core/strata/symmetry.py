"""The action of S_n (relabelling the points) and of the mirror on sign vectors (section 3.2).

Relabelling a configuration by g gives q_i = p_{g(i)} (``points[g]``); its sign vector is
``act(g, sigma)``: the sign of d_ijk for q is the sign of d_{g(i) g(j) g(k)} for p, times the
parity of sorting (g(i), g(j), g(k)). Acting twice composes as ``act(h, act(g, s)) ==
act(g[h], s)``. The mirror (x -> -x) negates every sign.

>>> from service.core.geometry.signs import from_string, to_string
>>> to_string(act((1, 0, 2, 3), from_string("++++")))
'--++'
>>> to_string(sn_label(from_string("----")))
'++++'
"""

from __future__ import annotations

from functools import lru_cache
from itertools import permutations
from math import comb

import numpy as np

from ..errors import InvalidInput
from ..geometry.chirotope import chi
from ..geometry.signs import MAX_CODE_N, encode_many, n_from_length, triples

__all__ = [
    "action_table",
    "act",
    "act_many",
    "all_permutations",
    "sn_label",
    "sn_label_codes",
    "compose",
    "inverse",
]


@lru_cache(maxsize=None)
def action_table(perm: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """(src, sgn): ``act(perm, s)[t] == s[src[t]] * sgn[t]``."""
    n = len(perm)
    src, sgn = [], []
    for i, j, k in triples(n):
        p, s = chi(n, perm[i], perm[j], perm[k])
        src.append(p)
        sgn.append(s)
    return np.asarray(src, dtype=np.intp), np.asarray(sgn, dtype=np.int8)


def act(perm, signs) -> np.ndarray:
    """Sign vector of the relabelled configuration ``points[perm]``."""
    s = np.asarray(signs, dtype=np.int8)
    perm = tuple(int(x) for x in perm)
    if sorted(perm) != list(range(len(perm))) or comb(len(perm), 3) != s.shape[-1]:
        raise InvalidInput("perm must be a permutation of 0..n-1 matching the sign vector")
    src, sgn = action_table(perm)
    return s[..., src] * sgn


def act_many(perm, signs: np.ndarray) -> np.ndarray:
    """``act`` on a (N, C(n,3)) array without checks (hot path)."""
    src, sgn = action_table(tuple(perm))
    return signs[:, src] * sgn


def compose(g, h) -> tuple[int, ...]:
    """The permutation k with act(k, s) == act(h, act(g, s)), i.e. ``g[h]``."""
    return tuple(int(g[x]) for x in h)


def inverse(g) -> tuple[int, ...]:
    out = [0] * len(g)
    for i, x in enumerate(g):
        out[int(x)] = i
    return tuple(out)


@lru_cache(maxsize=None)
def all_permutations(n: int) -> tuple[np.ndarray, np.ndarray]:
    """(src, sgn) of every permutation of n points, shapes (n!, C(n,3)), built vectorised."""
    perms = np.asarray(list(permutations(range(n))), dtype=np.intp)
    tri = np.asarray(triples(n), dtype=np.intp)
    img = perms[:, tri]  # (P, T, 3): the relabelled triple
    a, b, c = img[..., 0], img[..., 1], img[..., 2]
    inversions = (a > b).astype(np.int8) + (a > c) + (b > c)
    sgn = (1 - 2 * (inversions % 2)).astype(np.int8)
    srt = np.sort(img, axis=-1)
    lookup = np.zeros((n, n, n), dtype=np.intp)
    lookup[tri[:, 0], tri[:, 1], tri[:, 2]] = np.arange(len(tri))
    return lookup[srt[..., 0], srt[..., 1], srt[..., 2]], sgn


def sn_label_codes(signs: np.ndarray, n: int) -> np.ndarray:
    """S_n-state label codes of many uniform sign vectors (N, C(n,3)), n <= 8: min over S_n."""
    if n > MAX_CODE_N:
        raise InvalidInput(f"S_n labels are computed for n <= {MAX_CODE_N}")
    src, sgn = all_permutations(n)
    s = np.asarray(signs, dtype=np.int8)
    out = np.empty(s.shape[0], dtype=np.int64)
    chunk = max(1, 2_000_000 // (src.shape[0] * src.shape[1]))
    for lo in range(0, s.shape[0], chunk):
        block = s[lo : lo + chunk][:, src] * sgn  # (b, n!, T)
        out[lo : lo + chunk] = encode_many(block).min(axis=1)
    return out


def sn_label(signs) -> np.ndarray:
    """The S_n-state label of one uniform sign vector: its lowest relabelling (``+`` < ``-``)."""
    s = np.asarray(signs, dtype=np.int8).reshape(-1)
    n = n_from_length(s.shape[0])
    if (s == 0).any():
        raise InvalidInput("S_n labels are defined for sign vectors without zeros")
    src, sgn = all_permutations(n)
    block = s[src] * sgn
    return block[int(np.argmin(encode_many(block)))].astype(np.int8)
