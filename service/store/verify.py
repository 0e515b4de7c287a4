"""Independent re-checks of a Stratification: witnesses with exact integer arithmetic, and
array-for-array comparison (the build runs both on what it read back from the store)."""

from __future__ import annotations

import numpy as np

from service.core.model import Stratification
from service.core.signs import decode_many, triples

from .errors import BuildError

__all__ = ["check_witnesses", "first_difference"]


def check_witnesses(s: Stratification) -> None:
    """Re-check every witness of s with exact integer arithmetic, independently of the core's
    verifier: each stratum witness has exactly its signs; each wall witness has its triple
    collinear, every other sign as in both strata, which differ in exactly that sign, and
    its ``middle`` point strictly between the other two. Raises BuildError."""
    from service.core.orientation import integer_signs

    n, T = s.n, len(triples(s.n))
    if s.n_strata == 0:
        raise BuildError(f"n={n}: no strata")
    if not np.all(np.diff(s.codes) > 0):
        raise BuildError(f"n={n}: stratum codes are not strictly ascending")
    for name, w in (("stratum", s.witnesses), ("wall", s.edge_witness)):
        if w.size and int(np.abs(w).max()) >= 2**31:
            raise BuildError(f"n={n}: a {name} witness has a coordinate of 2**31 or more")
    want = decode_many(s.codes, n)
    got = integer_signs(s.witnesses)
    bad = np.nonzero((got != want).any(axis=1))[0]
    if bad.size:
        raise BuildError(f"n={n}: the witness of stratum {int(s.codes[bad[0]])} does not realise it")
    if s.n_edges == 0:
        return
    if not np.all(s.edge_a < s.edge_b):
        raise BuildError(f"n={n}: an adjacency has edge_a >= edge_b")
    bit = np.int64(1) << (T - 1 - s.edge_triple.astype(np.int64))
    if not np.array_equal(s.codes[s.edge_a] ^ s.codes[s.edge_b], bit):
        raise BuildError(f"n={n}: an adjacency's strata do not differ in exactly its triple")
    wall = integer_signs(s.edge_witness)
    expect = decode_many(s.codes[s.edge_a], n)
    e = np.arange(s.n_edges)
    expect[e, s.edge_triple] = 0
    bad = np.nonzero((wall != expect).any(axis=1))[0]
    if bad.size:
        x = int(bad[0])
        raise BuildError(
            f"n={n}: the wall witness between strata {int(s.codes[s.edge_a[x]])} and "
            f"{int(s.codes[s.edge_b[x]])} does not check"
        )
    # the middle point lies strictly between the other two (on the wall they are collinear)
    tri = np.asarray(triples(n), dtype=np.int64)[s.edge_triple]
    mid = s.edge_middle.astype(np.int64)
    is_member = (tri == mid[:, None]).any(axis=1)
    if not is_member.all():
        raise BuildError(f"n={n}: an adjacency's middle point is not in its triple")
    others = np.where(tri == mid[:, None], -1, tri)
    others = np.sort(others, axis=1)[:, 1:]
    w = s.edge_witness.astype(object)
    pm, p0, p1 = w[e, mid], w[e, others[:, 0]], w[e, others[:, 1]]
    dot = ((p0 - pm) * (p1 - pm)).sum(axis=1)
    if not all(v < 0 for v in dot.tolist()):
        raise BuildError(f"n={n}: an adjacency's middle point is not between the other two")


def first_difference(a: Stratification, b: Stratification) -> str | None:
    """None when the arrays and states agree, else the name of the first difference."""
    for f in ("codes", "witnesses", "edge_a", "edge_b", "edge_triple", "edge_middle", "edge_witness"):
        x, y = np.asarray(getattr(a, f)), np.asarray(getattr(b, f))
        if x.shape != y.shape or not np.array_equal(x, y):
            return f
    if set(a.states) != set(b.states):
        return "states"
    for k in a.states:
        if not np.array_equal(np.asarray(a.states[k]), np.asarray(b.states[k])):
            return f"states[{k}]"
    if a.n != b.n or a.mode != b.mode:
        return "n/mode"
    return None


