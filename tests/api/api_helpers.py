"""Shared checks of the API tests."""

from __future__ import annotations

import numpy as np

from service.core.geometry.orientation import integer_signs
from service.core.geometry.signs import from_string, to_string


def pop_witness(body: dict, signs: str) -> list:
    """Remove ``witness`` from a stratum body after re-checking it realises ``signs`` exactly."""
    w = body.pop("witness")
    assert to_string(integer_signs(np.array(w, dtype=np.int64))) == signs
    return w


def check_wall(witness, a: str, b: str) -> None:
    """A wall witness between strata a and b: a zero where they differ, their signs elsewhere."""
    s = integer_signs(np.array(witness, dtype=np.int64))
    x, y = from_string(a), from_string(b)
    differ = x != y
    assert differ.sum() == 1
    assert (s[differ] == 0).all() and (s[~differ] == x[~differ]).all()
