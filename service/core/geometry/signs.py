"""Sign vectors: the paper's triple order, bit codes and ``+``/``-`` strings.

Inside the core a sign vector is an ``int8`` array of +1/-1 (0 marks an exactly degenerate
triple, a wall). At the edges it is a string of ``+``/``-`` (and ``0``) in the paper's order:
triples grouped by their largest index, lexicographic inside, so that the first C(k,3) signs are
those of p1..pk. A uniform sign vector of n <= 8 points also has an integer *code*: the bit mask
of its ``-`` signs with the first sign as the most significant bit, so that numeric order of
codes is the lexicographic order of strings with ``+`` < ``-`` (the paper's label order) and the
code of the first k points is ``code >> (C(n,3) - C(k,3))``.

>>> triples(4)
[(0, 1, 2), (0, 1, 3), (0, 2, 3), (1, 2, 3)]
>>> to_string(from_string("++-+"))
'++-+'
>>> encode(from_string("++-+")), decode(2, 4).tolist()
(2, [1, 1, -1, 1])
"""

from __future__ import annotations

from functools import lru_cache
from itertools import combinations
from math import comb

import numpy as np

from ..errors import InvalidSigns

__all__ = [
    "triples",
    "triple_index",
    "n_triples",
    "n_from_length",
    "from_string",
    "to_string",
    "encode",
    "encode_many",
    "decode",
    "decode_many",
    "prefix_code",
    "minus_count",
    "MAX_CODE_N",
]

#: largest n whose sign vectors fit an int64 code (C(8,3) = 56 bits)
MAX_CODE_N = 8


@lru_cache(maxsize=None)
def _triples(n: int) -> tuple[tuple[int, int, int], ...]:
    out = []
    for k in range(2, n):
        out.extend((i, j, k) for i, j in combinations(range(k), 2))
    return tuple(out)


def triples(n: int) -> list[tuple[int, int, int]]:
    """The 0-based triples (i, j, k), i < j < k, in the paper's order."""
    return list(_triples(n))


@lru_cache(maxsize=None)
def triple_index(n: int) -> dict[tuple[int, int, int], int]:
    """Position of each sorted 0-based triple in the sign vector of n points."""
    return {t: p for p, t in enumerate(_triples(n))}


def n_triples(n: int) -> int:
    """C(n, 3): the length of a sign vector of n points."""
    return comb(n, 3)


@lru_cache(maxsize=None)
def _length_to_n() -> dict[int, int]:
    return {comb(n, 3): n for n in range(3, 200)}


def n_from_length(length: int) -> int:
    """The n with C(n,3) == length; InvalidSigns if there is none.

    >>> n_from_length(20)
    6
    """
    try:
        return _length_to_n()[length]
    except KeyError:
        raise InvalidSigns(
            f"a sign vector has C(n,3) signs for some n >= 3 (1, 4, 10, 20, 35, ...); got {length}"
        ) from None


_CHAR = {"+": 1, "-": -1, "0": 0}


def from_string(s: str, *, allow_zero: bool = False) -> np.ndarray:
    """Parse a ``+``/``-`` string (``0`` too when ``allow_zero``) into an int8 array."""
    if not isinstance(s, str):
        raise InvalidSigns("a sign vector is a string of '+' and '-'")
    bad = sorted({c for c in s if c not in ("+-0" if allow_zero else "+-")})
    if bad:
        raise InvalidSigns(
            f"a sign vector is a string of '+' and '-'; found {', '.join(repr(c) for c in bad)}"
        )
    n_from_length(len(s))
    return np.fromiter((_CHAR[c] for c in s), dtype=np.int8, count=len(s))


def to_string(signs) -> str:
    """Render a sign array as a string of ``+``, ``-`` and ``0``."""
    return "".join("+" if v > 0 else "-" if v < 0 else "0" for v in np.asarray(signs).tolist())


@lru_cache(maxsize=None)
def _weights(length: int) -> np.ndarray:
    return (np.int64(1) << np.arange(length - 1, -1, -1, dtype=np.int64)).astype(np.int64)


def encode(signs) -> int:
    """The code (bit mask of the ``-`` signs, first sign most significant) of one sign vector."""
    a = np.asarray(signs)
    return int(((a < 0).astype(np.int64) * _weights(a.shape[-1])).sum())


def encode_many(signs: np.ndarray) -> np.ndarray:
    """Codes of a (..., T) array of sign vectors, T <= 62."""
    a = np.asarray(signs)
    return ((a < 0).astype(np.int64) * _weights(a.shape[-1])).sum(axis=-1)


def decode(code: int, n: int) -> np.ndarray:
    """The int8 sign vector of n points with this code."""
    return decode_many(np.asarray([code], dtype=np.int64), n)[0]


def decode_many(codes: np.ndarray, n: int) -> np.ndarray:
    """(S,) codes -> (S, C(n,3)) int8 sign vectors."""
    length = comb(n, 3)
    bits = (np.asarray(codes, dtype=np.int64)[:, None] >> np.arange(length - 1, -1, -1)) & 1
    return (1 - 2 * bits).astype(np.int8)


def prefix_code(codes, n: int, m: int):
    """Codes of the first m points' sign vectors, from codes of n points."""
    return np.asarray(codes, dtype=np.int64) >> (comb(n, 3) - comb(m, 3))


def minus_count(codes) -> np.ndarray:
    """Number of ``-`` signs (Hamming distance from sigma*, the all-``+`` stratum)."""
    c = np.asarray(codes, dtype=np.int64)
    out = np.zeros(c.shape, dtype=np.int64)
    for b in range(62):
        out += (c >> b) & 1
    return out
