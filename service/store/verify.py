"""Re-checks of a Stratification before it is written and after it is read back: witnesses with
exact integer arithmetic (the core's verifier, as a BuildError), and array-for-array comparison."""

from __future__ import annotations

import numpy as np

from service.core.strata.model import Stratification, Transported

from .errors import BuildError

__all__ = ["check_witnesses", "first_difference"]


def check_witnesses(s: Stratification) -> None:
    """Re-check every witness of s with exact integer arithmetic (the core's verifier: each
    stratum witness has exactly its signs; each wall witness has its triple collinear, every
    other sign as in both strata, which differ in exactly that sign, and its ``middle`` point
    strictly between the other two). Raises BuildError."""
    from service.core.errors import WitnessError
    from service.core.build.stratify import verify_stratification

    try:
        verify_stratification(s)
    except WitnessError as exc:
        raise BuildError(str(exc)) from exc


def first_difference(a: Stratification, b: Stratification) -> str | None:
    """None when the arrays and states agree, else the name of the first difference."""
    for f in ("codes", "witnesses", "edge_a", "edge_b", "edge_triple", "edge_middle", "edge_witness"):
        x, y = getattr(a, f), getattr(b, f)
        if isinstance(x, Transported) and isinstance(y, Transported):  # compare per orbit
            if not all(np.array_equal(np.asarray(getattr(x, k)), np.asarray(getattr(y, k))) for k in ("base", "ref", "perm")):
                return f
            continue
        x, y = np.asarray(x), np.asarray(y)
        if x.shape != y.shape or not np.array_equal(x, y):
            return f
    if set(a.states) != set(b.states):
        return "states"
    for k in a.states:
        if not np.array_equal(np.asarray(a.states[k]), np.asarray(b.states[k])):
            return f"states[{k}]"
    if (a.distances is None) != (b.distances is None) or (
        a.distances is not None and not np.array_equal(a.distances, b.distances)
    ):
        return "orbit distances"
    if a.n != b.n or a.mode != b.mode:
        return "n/mode"
    return None


