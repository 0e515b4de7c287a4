"""Which sign vectors are strata: acyclic rank-3 chirotopes, checked on 4- and 5-point subsets.

A sign vector of n points is the orientation of a point configuration in general position iff
(for n <= 8, where every rank-3 oriented matroid is realisable) it is

- *acyclic on every 4 points*: d_abc - d_abd + d_acd - d_bcd = 0 for points in the affine
  plane, so the signs (d_abc, -d_abd, d_acd, -d_bcd) cannot all agree (the paper's 4-point
  equation, section 3.1: +-+- and -+-+ are the two impossible patterns);
- *a chirotope*: on every 5 points, with a pivot a and the other four x1 < x2 < x3 < x4, the
  3-term Grassmann-Pluecker relation
  [a x1 x2][a x3 x4] - [a x1 x3][a x2 x4] + [a x1 x4][a x2 x3] = 0 must be satisfiable by signs.

Both tests also accept zeros (walls): a relation holds when its terms are all zero or include
both signs. That is how a wall (one collinear triple) is checked before a witness is searched.

>>> from service.core.geometry.signs import from_string
>>> find_violation(from_string("+-+-")).subset
(1, 2, 3, 4)
>>> find_violation(from_string("++++++++++")) is None
True
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from itertools import combinations

import numpy as np

from ..errors import InvalidInput
from .signs import n_from_length, triple_index

__all__ = ["Violation", "find_violation", "is_valid", "valid_mask", "relation_tables", "chi"]


@dataclass(frozen=True)
class Violation:
    """Why a sign vector is no configuration: the points (1-based) and the relation broken."""

    subset: tuple[int, ...]
    relation: str
    message: str


def chi(n: int, a: int, b: int, c: int) -> tuple[int, int]:
    """(position, sign) such that d_abc = sign * sigma[position], for distinct 0-based a, b, c."""
    perm = [a, b, c]
    inversions = sum(1 for x in range(3) for y in range(x + 1, 3) if perm[x] > perm[y])
    return triple_index(n)[tuple(sorted(perm))], (-1 if inversions % 2 else 1)


@lru_cache(maxsize=None)
def relation_tables(n: int, newest_only: bool = False):
    """Index tables of every 4-point and Grassmann-Pluecker relation of n points.

    Returns (pos4 (R4,4), coef4 (R4,4), sub4 (R4,4), pos5 (R5,3,2), coef5 (R5,3), sub5 (R5,5),
    pivot5 (R5,)). A 4-point relation is violated when ``sigma[pos4] * coef4`` is all +1 or all
    -1; a GP relation when the products ``sigma[pos5[...,0]] * sigma[pos5[...,1]] * coef5`` are.
    With ``newest_only`` only relations involving the last point (n-1) are listed: the ones to
    check when a point is added to a valid configuration.
    """
    pos4, coef4, sub4 = [], [], []
    for s in combinations(range(n), 4):
        if newest_only and s[-1] != n - 1:
            continue
        a, b, c, d = s
        terms = [(a, b, c, 1), (a, b, d, -1), (a, c, d, 1), (b, c, d, -1)]
        pos4.append([triple_index(n)[(x, y, z)] for x, y, z, _ in terms])
        coef4.append([k for *_, k in terms])
        sub4.append(s)
    pos5, coef5, sub5, piv5 = [], [], [], []
    for s in combinations(range(n), 5):
        if newest_only and s[-1] != n - 1:
            continue
        for a in s:
            x1, x2, x3, x4 = [x for x in s if x != a]
            rows, coefs = [], []
            for (u, v), (w, z), k in (((x1, x2), (x3, x4), 1), ((x1, x3), (x2, x4), -1), ((x1, x4), (x2, x3), 1)):
                p1, s1 = chi(n, a, u, v)
                p2, s2 = chi(n, a, w, z)
                rows.append([p1, p2])
                coefs.append(k * s1 * s2)
            pos5.append(rows)
            coef5.append(coefs)
            sub5.append(s)
            piv5.append(a)
    as_arr = lambda x, shape: np.asarray(x, dtype=np.intp).reshape(shape)  # noqa: E731
    return (
        as_arr(pos4, (-1, 4)),
        as_arr(coef4, (-1, 4)).astype(np.int8),
        as_arr(sub4, (-1, 4)),
        as_arr(pos5, (-1, 3, 2)),
        as_arr(coef5, (-1, 3)).astype(np.int8),
        as_arr(sub5, (-1, 5)),
        np.asarray(piv5, dtype=np.intp),
    )


def _broken(terms: np.ndarray) -> np.ndarray:
    """A relation's sign terms (..., R, k) are unsatisfiable when nonzero ones all agree."""
    return ~(((terms.max(axis=-1) > 0) & (terms.min(axis=-1) < 0)) | (terms == 0).all(axis=-1))


def valid_mask(signs: np.ndarray, n: int, newest_only: bool = False) -> np.ndarray:
    """(N,) bool for a (N, C(n,3)) int8 array: which rows pass every relation (vectorised)."""
    s = np.asarray(signs, dtype=np.int8)
    pos4, coef4, _, pos5, coef5, _, _ = relation_tables(n, newest_only)
    ok = np.ones(s.shape[0], dtype=bool)
    if len(pos4):
        ok &= ~_broken(s[:, pos4] * coef4).any(axis=1)
    if len(pos5):
        t = s[:, pos5[..., 0]] * s[:, pos5[..., 1]] * coef5
        ok &= ~_broken(t).any(axis=1)
    return ok


def find_violation(signs) -> Violation | None:
    """The first 4- or 5-point subset whose signs no configuration has, or None if valid.

    Accepts +1/-1 (and 0 for walls). For n <= 8 ``None`` means the signs are realisable.
    """
    s = np.asarray(signs, dtype=np.int8).reshape(-1)
    n = n_from_length(s.shape[0])
    if n > 12:
        raise InvalidInput("validity is checked for n <= 12 points")
    pos4, coef4, sub4, pos5, coef5, sub5, piv5 = relation_tables(n)
    if len(pos4):
        bad = np.nonzero(_broken(s[pos4] * coef4))[0]
        if len(bad):
            a, b, c, d = (int(x) + 1 for x in sub4[bad[0]])
            pat = "".join("+" if v > 0 else "-" if v < 0 else "0" for v in s[pos4[bad[0]]])
            return Violation(
                (a, b, c, d),
                "4-point",
                f"points {a},{b},{c},{d}: signs ({a}{b}{c},{a}{b}{d},{a}{c}{d},{b}{c}{d}) = {pat} "
                f"break d{a}{b}{c} + d{a}{c}{d} = d{a}{b}{d} + d{b}{c}{d}: no 4 points in the plane have them",
            )
    if len(pos5):
        t = s[pos5[..., 0]] * s[pos5[..., 1]] * coef5
        bad = np.nonzero(_broken(t))[0]
        if len(bad):
            r = bad[0]
            sub = tuple(int(x) + 1 for x in sub5[r])
            a = int(piv5[r]) + 1
            x1, x2, x3, x4 = [x for x in sub if x != a]
            return Violation(
                sub,
                "Grassmann-Pluecker",
                f"points {','.join(map(str, sub))}: the relation [{a}{x1}{x2}][{a}{x3}{x4}] - "
                f"[{a}{x1}{x3}][{a}{x2}{x4}] + [{a}{x1}{x4}][{a}{x2}{x3}] = 0 cannot hold with these signs",
            )
    return None


def is_valid(signs) -> bool:
    """True when the sign vector passes every 4- and 5-point relation."""
    return find_violation(signs) is None
