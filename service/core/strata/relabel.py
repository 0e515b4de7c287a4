"""S_n-state labels of many sign vectors by a pruned lexicographic search (n <= 8).

The S_n label of a sign vector is its lowest relabelling (``+`` < ``-``, the first sign most
significant). :func:`service.core.strata.symmetry.sn_label_codes` evaluates all n! relabellings; here
the relabelling is chosen one point at a time. The first C(k,3) signs of a relabelled vector
depend only on which points come first (p1..pk), so a prefix whose signs are not the smallest
among the prefixes of its length cannot start the lowest relabelling and is dropped before it
is extended. For 7 points this looks at a few hundred prefixes per vector instead of 5040
relabellings of 35 signs, vectorised over all vectors at once.

>>> from service.core.geometry.signs import from_string, to_string, encode
>>> s = from_string("----")
>>> int(sn_label_search(s[None, :], 4)[0]) == encode(from_string("++++"))
True
"""

from __future__ import annotations

from functools import lru_cache
from itertools import permutations
from math import comb

import numpy as np

from ..errors import InvalidInput
from ..geometry.signs import MAX_CODE_N, triples

__all__ = ["sn_label_search", "sn_canonical", "sn_label_by_sublabels"]


@lru_cache(maxsize=None)
def _lookup(n: int) -> tuple[np.ndarray, np.ndarray]:
    """(pos, sgn) (n, n, n): the sign of the ordered triple (a, b, c) is s[pos] * sgn."""
    pos = np.zeros((n, n, n), dtype=np.intp)
    sgn = np.zeros((n, n, n), dtype=np.int8)
    for t, tri in enumerate(triples(n)):
        for perm in permutations(range(3)):
            a, b, c = (tri[p] for p in perm)
            inversions = sum(perm[x] > perm[y] for x in range(3) for y in range(x + 1, 3))
            pos[a, b, c] = t
            sgn[a, b, c] = 1 - 2 * (inversions % 2)
    return pos, sgn


@lru_cache(maxsize=None)
def _group(level: int) -> tuple[np.ndarray, np.ndarray]:
    """The new triples (i, j, level) of a prefix of level + 1 points, in the paper's order."""
    pairs = [(i, j) for (i, j, k) in triples(level + 1) if k == level]
    return np.array([p[0] for p in pairs], dtype=np.intp), np.array([p[1] for p in pairs], dtype=np.intp)


def sn_label_search(signs: np.ndarray, n: int, chunk: int = 4096) -> np.ndarray:
    """(U,) S_n label codes of (U, C(n,3)) uniform sign vectors (no zeros), n <= 8."""
    s = np.asarray(signs, dtype=np.int8)
    if n > MAX_CODE_N or n < 3:
        raise InvalidInput(f"S_n labels are computed for 3 <= n <= {MAX_CODE_N}")
    if s.ndim != 2 or s.shape[1] != comb(n, 3):
        raise InvalidInput(f"signs must have shape (U, {comb(n, 3)}) for n={n}")
    if (s == 0).any():
        raise InvalidInput("S_n labels are defined for sign vectors without zeros")
    out = np.empty(s.shape[0], dtype=np.int64)
    for lo in range(0, s.shape[0], chunk):
        out[lo : lo + chunk] = _search(s[lo : lo + chunk], n)
    return out


def sn_canonical(signs: np.ndarray, n: int, chunk: int = 2048) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(label (U,), perm (U, n), stabiliser (U,)) of (U, C(n,3)) uniform sign vectors, n <= 8.

    ``act(perm[u], signs[u])`` is the S_n label (the relabelled configuration ``points[perm]``
    has the label's signs) and ``stabiliser[u]`` is the order of the label's stabiliser in S_n:
    the search keeps every relabelling that reaches the lowest vector, and those are a coset of
    the stabiliser."""
    s = np.asarray(signs, dtype=np.int8)
    if n > MAX_CODE_N or n < 3:
        raise InvalidInput(f"S_n labels are computed for 3 <= n <= {MAX_CODE_N}")
    if s.ndim != 2 or s.shape[1] != comb(n, 3) or (s == 0).any():
        raise InvalidInput(f"signs must be uniform (no zeros), of shape (U, {comb(n, 3)}) for n={n}")
    label = np.empty(s.shape[0], dtype=np.int64)
    perm = np.empty((s.shape[0], n), dtype=np.int64)
    stab = np.empty(s.shape[0], dtype=np.int64)
    for lo in range(0, s.shape[0], chunk):
        lab, owner, cand = _search(s[lo : lo + chunk], n, survivors=True)
        starts = np.flatnonzero(np.r_[True, owner[1:] != owner[:-1]])
        label[lo : lo + chunk] = lab
        perm[lo : lo + chunk] = cand[starts]
        stab[lo : lo + chunk] = np.diff(np.r_[starts, owner.size])
    return label, perm, stab


def _search(s: np.ndarray, n: int, survivors: bool = False):
    pos, sgn = _lookup(n)
    pos, sgn = pos.ravel(), sgn.ravel()  # flat lookups: np.take is far faster than 3-D indexing
    flat = np.ascontiguousarray(s).ravel()
    width = s.shape[1]
    u = s.shape[0]
    label = np.zeros(u, dtype=np.int64)
    # level 3: every ordered triple; the lowest first sign is always + (reverse the triple)
    t3 = np.array(list(permutations(range(n), 3)), dtype=np.intp)
    owner = np.repeat(np.arange(u), t3.shape[0])
    cand = np.tile(t3, (u, 1))
    key = (cand[:, 0] * n + cand[:, 1]) * n + cand[:, 2]
    keep = flat.take(owner * width + pos.take(key)) * sgn.take(key) > 0
    owner, cand = owner[keep], cand[keep]
    for level in range(3, n):
        used = np.zeros((cand.shape[0], n), dtype=bool)
        np.put_along_axis(used, cand, True, axis=1)
        rows, new = np.nonzero(~used)  # row-major: grouped by candidate, so owners stay sorted
        ext = np.concatenate([cand[rows], new[:, None]], axis=1)
        own = owner[rows]
        gi, gj = _group(level)
        key = (ext[:, gi] * n + ext[:, gj]) * n + ext[:, [level]]  # (C, C(level, 2))
        minus = flat.take(own[:, None] * width + pos.take(key)) * sgn.take(key) < 0
        code = (minus.astype(np.int64) << np.arange(gi.size - 1, -1, -1, dtype=np.int64)).sum(axis=1)
        starts = np.flatnonzero(np.r_[True, own[1:] != own[:-1]])
        best = np.minimum.reduceat(code, starts)
        label = (label << gi.size) | best
        lengths = np.diff(np.r_[starts, own.size])
        keep = code == np.repeat(best, lengths)
        owner, cand = own[keep], ext[keep]
    return (label, owner, cand) if survivors else label


def sn_label_by_sublabels(signs: np.ndarray, n: int, sub_label) -> np.ndarray:
    """(U,) S_n label codes of (U, C(n,3)) uniform sign vectors, given the S_(n-1) labels.

    ``sub_label(codes)`` maps codes of n - 1 points to their S_(n-1) label codes (a store's
    table). The first C(n-1,3) signs of the lowest relabelling are the lowest S_(n-1) label of
    the n sub-configurations without one point; the relabellings achieving it are those of the
    sub-configurations that reach it (found once per sub-configuration code among all (n-1)!
    relabellings), each followed by the point left out; the last signs decide among them.
    """
    from ..geometry.signs import encode_many
    from .symmetry import all_permutations

    s = np.asarray(signs, dtype=np.int8)
    u = s.shape[0]
    tri = triples(n)
    keep = [[t for t, x in enumerate(tri) if d not in x] for d in range(n)]
    sub_codes = np.stack([encode_many(s[:, k]) for k in keep], axis=1)  # (U, n)
    labs = np.asarray(sub_label(sub_codes.ravel()), dtype=np.int64).reshape(u, n)
    best = labs.min(axis=1)
    src, sgn = all_permutations(n - 1)
    rows, drops = np.nonzero(labs == best[:, None])
    codes = sub_codes[rows, drops]
    uniq, first, inverse = np.unique(codes, return_index=True, return_inverse=True)
    all_perms = np.asarray(list(permutations(range(n - 1))), dtype=np.intp)
    rest_of = np.array([[x for x in range(n) if x != d] for d in range(n)], dtype=np.intp)
    owner_parts, order_parts = [], []
    for k in range(uniq.size):
        r0, d0 = rows[first[k]], drops[first[k]]
        block = encode_many(s[r0, keep[d0]][src] * sgn)
        g = all_perms[block == block.min()]  # (m_k, n - 1): the relabellings reaching the label
        sel = np.flatnonzero(inverse == k)
        rest = rest_of[drops[sel]]  # (len, n - 1) original indices of the points kept
        ords = rest[:, g]  # (len, m_k, n - 1)
        last = np.broadcast_to(drops[sel][:, None, None], ords.shape[:2] + (1,))
        order_parts.append(np.concatenate([ords, last], axis=2).reshape(-1, n))
        owner_parts.append(np.repeat(rows[sel], g.shape[0]))
    owner = np.concatenate(owner_parts)
    orders = np.concatenate(order_parts)
    pos, sg = _lookup(n)
    pos, sg = pos.ravel(), sg.ravel()
    gi, gj = _group(n - 1)
    key = (orders[:, gi] * n + orders[:, gj]) * n + orders[:, [n - 1]]
    minus = s.ravel().take(owner[:, None] * s.shape[1] + pos.take(key)) * sg.take(key) < 0
    last = (minus.astype(np.int64) << np.arange(gi.size - 1, -1, -1, dtype=np.int64)).sum(axis=1)
    tail = np.full(u, np.iinfo(np.int64).max)
    np.minimum.at(tail, owner, last)
    return (best << gi.size) | tail
