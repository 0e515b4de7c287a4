"""Every stratum of Conf_n(R^2): the valid sign vectors, found by adding one sign at a time.

The strata of n points restrict to strata of the first n-1, so the candidates for n are the
strata of n-1 followed by the C(n-1,2) new signs (those of the triples with largest index n);
only the 4- and 5-point relations involving the new point need checking. Rather than trying
all 2**C(n-1,2) patterns of new signs per stratum (390 M candidates at n = 7), the new signs
are added one at a time, in the paper's triple order, to a frontier of partial sign vectors:
after each sign the frontier doubles, and every relation whose signs have just all been
decided is checked at once, dropping the rows that break it. Rows are kept as one ``uint8``
column of ``-`` bits per triple, so a relation is a few XORs over contiguous columns: a 4-point
or 3-term Grassmann-Pluecker relation is broken exactly when its terms' signs all agree.
Witnesses (``service.core.strata.witness``) then prove each stratum realisable; the exact adjacency
candidates are the one-sign flips between strata.

>>> [len(enumerate_strata(n)) for n in (3, 4, 5, 6, 7)]
[2, 14, 264, 11904, 1198560]
"""

from __future__ import annotations

from functools import lru_cache
from math import comb

import numpy as np

from ..errors import InvalidInput
from ..geometry.chirotope import relation_tables

__all__ = ["enumerate_strata", "extend_codes", "flip_candidates", "relations_hold", "ENUMERATE_N_MAX"]

#: largest n enumerated (n = 8 would hold ~2.6e8 strata: beyond what a store keeps in memory)
ENUMERATE_N_MAX = 7


@lru_cache(maxsize=None)
def _step_relations(n: int) -> tuple[tuple[tuple[tuple[tuple[int, ...], ...], tuple[int, ...]], ...], ...]:
    """For each new sign k (0-based among the C(n-1,2) new ones): the relations decided by it.

    A relation is (terms, negated): each term a tuple of sign positions whose ``-`` bits XOR to
    the term's sign bit, flipped when ``negated``; the relation is broken when all terms agree.
    """
    pos4, coef4, _, pos5, coef5, _, _ = relation_tables(n, newest_only=True)
    base, new = comb(n - 1, 3), comb(n - 1, 2)
    steps: list[list] = [[] for _ in range(new)]
    for p, c in zip(pos4.tolist(), coef4.tolist()):
        steps[max(p) - base].append((tuple((x,) for x in p), tuple(int(k < 0) for k in c)))
    for p, c in zip(pos5.tolist(), coef5.tolist()):
        terms = tuple((int(u), int(v)) for u, v in p)
        steps[max(max(t) for t in terms) - base].append((terms, tuple(int(k < 0) for k in c)))
    return tuple(tuple(s) for s in steps)


def _broken_rows(cols: list[np.ndarray], relations) -> np.ndarray | None:
    """uint8 (F,) 1 where some relation's terms all agree (the row is no configuration)."""
    bad = None
    for terms, negated in relations:
        xs = []
        for term, neg in zip(terms, negated):
            x = cols[term[0]]
            for q in term[1:]:
                x = x ^ cols[q]
            xs.append(x ^ 1 if neg else x)
        agree = (xs[0] ^ xs[1]) ^ 1
        for x in xs[2:]:
            agree &= (xs[0] ^ x) ^ 1
        bad = agree if bad is None else bad | agree
    return bad


@lru_cache(maxsize=None)
def _strata(n: int) -> np.ndarray:
    if n == 3:
        return np.asarray([0, 1], dtype=np.int64)
    return extend_codes(_strata(n - 1), n)


def extend_codes(prev: np.ndarray, n: int) -> np.ndarray:
    """Codes (sorted) of every valid sign vector of n points (n <= 8) whose first n - 1 points
    have one of the valid sign vectors ``prev`` (sorted codes): their one-point extensions."""
    prev = np.asarray(prev, dtype=np.int64)
    if not 4 <= n <= 8:
        raise InvalidInput(f"extensions are computed for 4 <= n <= 8; got {n}")
    base, T = comb(n - 1, 3), comb(n, 3)
    shifts = np.arange(base - 1, -1, -1, dtype=np.int64)
    cols = [((prev >> s) & 1).astype(np.uint8) for s in shifts.tolist()]
    for k, relations in enumerate(_step_relations(n)):
        # every row twice: '+' then '-' for the new sign (this keeps the rows in code order)
        cols = [np.repeat(c, 2) for c in cols]
        bit = np.zeros(cols[0].shape[0], dtype=np.uint8)
        bit[1::2] = 1
        cols.append(bit)
        bad = _broken_rows(cols, relations)
        if bad is not None:
            keep = np.flatnonzero(bad == 0)
            cols = [c[keep] for c in cols]
    out = np.zeros(cols[0].shape[0], dtype=np.int64)
    for t, c in enumerate(cols):
        out |= c.astype(np.int64) << (T - 1 - t)
    return out


@lru_cache(maxsize=None)
def _all_relations(n: int):
    pos4, coef4, _, pos5, coef5, _, _ = relation_tables(n)
    rel = [(tuple((x,) for x in p), tuple(int(k < 0) for k in c)) for p, c in zip(pos4.tolist(), coef4.tolist())]
    rel += [
        (tuple((int(u), int(v)) for u, v in p), tuple(int(k < 0) for k in c))
        for p, c in zip(pos5.tolist(), coef5.tolist())
    ]
    return tuple(rel)


def relations_hold(codes: np.ndarray, n: int) -> np.ndarray:
    """(S,) bool: which uniform sign vectors (codes) pass every 4-point and Grassmann-Pluecker
    relation of n points (the same test as ``chirotope.valid_mask``, on bit columns)."""
    codes = np.asarray(codes, dtype=np.int64)
    T = comb(n, 3)
    cols = [((codes >> (T - 1 - t)) & 1).astype(np.uint8) for t in range(T)]
    bad = _broken_rows(cols, _all_relations(n))
    return np.ones(codes.shape, dtype=bool) if bad is None else bad == 0


def enumerate_strata(n: int) -> np.ndarray:
    """Sorted codes of every valid (for n <= 8: realisable) sign vector of n points."""
    if not 3 <= n <= ENUMERATE_N_MAX:
        raise InvalidInput(f"strata are enumerated for 3 <= n <= {ENUMERATE_N_MAX}; got {n}")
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
