"""Algorithms 1, 2 and 3 of the paper, as published (the ``paper`` adjacency test).

Algorithm 1 is ambiguous as printed; this is the reading that reproduces Table 1 exactly
(n = 3..6: 2/14/264/11904 strata, 1/24/600/30240 adjacencies):

- after relabelling the crossed triple to p1 p2 p3 (in increasing order), a negative d_123 is
  handled by negating every sign (the mirror), not by swapping p1 and p2;
- ``sigma_j`` is the 4-point pattern (d_123, d_12j, d_13j, d_23j); (++-+) is the self-dual
  region and is refused for every single j >= 4; the dual couples are the patterns whose last
  three signs are complementary ({++++, +---}, {+--+, +++-}, {++--, +-++});
- the first loop refuses a pair j < k whose patterns are neither equal nor dual;
- the auxiliary point p4 of the second loop may be any point outside the triple: the test
  accepts if the second loop accepts for some choice; with no pair left (n <= 5) it accepts
  once the first loop passes;
- ``sigma_{j,k}`` is the pattern of (p1, p3, p_j, p_k), internal when it has an odd number of
  minuses; the second loop accepts at the first pair with equal patterns and an external
  sigma_{j,k}, or dual patterns and an internal one.

Everything is vectorised over many sign vectors at once.
"""

from __future__ import annotations

from functools import lru_cache
from itertools import combinations
from math import comb

import numpy as np

from ..geometry.chirotope import chi
from ..geometry.signs import decode_many, triples
from .symmetry import action_table

__all__ = ["paper_adjacent", "paper_reachable", "paper_cspace", "relabel_to_front"]


def relabel_to_front(n: int, triple: tuple[int, int, int]) -> tuple[int, ...]:
    """The permutation g (q = p[g]) putting the triple's points first, in increasing order."""
    rest = [x for x in range(n) if x not in triple]
    return tuple(triple) + tuple(rest)


@lru_cache(maxsize=None)
def _tables(n: int):
    others = list(range(3, n))
    pat = np.asarray(
        [[chi(n, *t) for t in ((0, 1, 2), (0, 1, j), (0, 2, j), (1, 2, j))] for j in others],
        dtype=np.int64,
    ).reshape(len(others), 4, 2)
    pairs = list(combinations(range(len(others)), 2))
    jk = np.asarray(
        [
            [chi(n, *t) for t in ((0, 2, others[a]), (0, 2, others[b]), (0, others[a], others[b]), (2, others[a], others[b]))]
            for a, b in pairs
        ],
        dtype=np.int64,
    ).reshape(len(pairs), 4, 2)
    return others, pat, pairs, jk


def paper_adjacent(alpha: np.ndarray, n: int) -> np.ndarray:
    """Algorithm 1 on (N, C(n,3)) sign vectors with d_123 > 0: may d_123 be nullified?"""
    alpha = np.asarray(alpha, dtype=np.int8)
    N = alpha.shape[0]
    others, pat_t, pairs, jk_t = _tables(n)
    if not others:
        return np.ones(N, dtype=bool)
    # patterns sigma_j as small integers: the last three signs as bits (minus = 1)
    pat = alpha[:, pat_t[..., 0]] * pat_t[..., 1]  # (N, J, 4)
    bits = ((pat[..., 1:] < 0) * np.asarray([4, 2, 1])).sum(axis=-1)  # (N, J)
    self_dual = bits == 0b010  # (+, -, +) after the leading +
    ok = ~self_dual.any(axis=1)
    eq = np.zeros((N, len(pairs)), dtype=bool)
    dual = np.zeros((N, len(pairs)), dtype=bool)
    for p, (a, b) in enumerate(pairs):
        eq[:, p] = bits[:, a] == bits[:, b]
        dual[:, p] = bits[:, a] == (7 - bits[:, b])
    ok &= (eq | dual).all(axis=1)
    if n <= 5:
        return ok
    jk = alpha[:, jk_t[..., 0]] * jk_t[..., 1]  # (N, P, 4)
    internal = ((jk < 0).sum(axis=-1) % 2) == 1
    pair_accepts = (eq & ~internal) | (dual & internal)  # (N, P)
    some_aux = np.zeros(N, dtype=bool)
    for aux in range(len(others)):
        rest = [p for p, (a, b) in enumerate(pairs) if aux not in (a, b)]
        some_aux |= pair_accepts[:, rest].any(axis=1)
    return ok & some_aux


def paper_reachable(signs: np.ndarray, n: int) -> np.ndarray:
    """Algorithm 2: (N, C(n,3)) bool, which triples the paper's test lets each stratum cross."""
    s = np.asarray(signs, dtype=np.int8)
    out = np.zeros(s.shape, dtype=bool)
    for pos, t in enumerate(triples(n)):
        src, sgn = action_table(relabel_to_front(n, t))
        alpha = s[:, src] * sgn
        alpha = alpha * alpha[:, :1]  # mirror when d_123 < 0 after relabelling
        out[:, pos] = paper_adjacent(alpha, n)
    return out


def paper_cspace(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Algorithm 3 from sigma* (all ``+``): (codes, a, b, pos) of strata and claimed adjacencies.

    ``a``, ``b`` index ``codes`` (a < b); an adjacency is kept when the test accepts it from
    either side (the reading above makes the test symmetric, so both sides agree).
    """
    T = comb(n, 3)
    seen = {0}
    frontier = np.asarray([0], dtype=np.int64)
    edges: set[tuple[int, int, int]] = set()
    while frontier.size:
        reach = paper_reachable(decode_many(frontier, n), n)
        new = []
        for pos in range(T):
            hit = frontier[reach[:, pos]]
            flipped = hit ^ (np.int64(1) << (T - 1 - pos))
            for x, y in zip(hit.tolist(), flipped.tolist()):
                edges.add((min(x, y), max(x, y), pos))
                if y not in seen:
                    seen.add(y)
                    new.append(y)
        frontier = np.asarray(sorted(set(new)), dtype=np.int64)
    codes = np.asarray(sorted(seen), dtype=np.int64)
    e = np.asarray(sorted(edges), dtype=np.int64).reshape(-1, 3)
    a = np.searchsorted(codes, e[:, 0])
    b = np.searchsorted(codes, e[:, 1])
    return codes, a.astype(np.int64), b.astype(np.int64), e[:, 2].copy()

