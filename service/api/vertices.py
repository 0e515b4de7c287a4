"""Mesh vertices read from a JSON body straight into numpy, without a Python list per vertex.

A 200k-vertex body holds 200k inner lists: building them (and the 600k floats) as Python objects
and then an array costs several times what the numbers alone do. :func:`split_vertices` finds the
``"vertices"`` array in the raw bytes and checks, with a few byte-level passes at C speed, that
the text is exactly a JSON array of rows of one length (2, 3 or 4) holding one number per slot;
then pydantic-core's JSON parser reads the numbers as one flat list into numpy, keeping them only
when all are finite (what :data:`~service.api.schemas.mesh.MeshVertices` accepts; a flat
``vertices`` list is validated as that type). The rest of the body, with ``[]`` in place of the
vertices, is then validated by the model as usual.

It is only a shortcut: whenever anything is unusual (the key written twice or escaped, rows of
different lengths, a string, ``null``, ``true``, a missing comma, ...) it returns None and the route
parses the whole body the ordinary way, so every error message stays the ordinary one.
"""

from __future__ import annotations

import numpy as np
from pydantic import TypeAdapter, ValidationError
from pydantic_core import from_json

from .schemas.mesh import FiniteFloat

__all__ = ["split_vertices"]

_KEY = b'"vertices"'
_WS = b" \t\r\n"
_NUMBER_OR_WS = b"0123456789+-.eE" + _WS
_BRACKETS_AS_SPACES = bytes.maketrans(b"[]", b"  ")
_FLOATS = TypeAdapter(list[FiniteFloat])
_SKIP = frozenset(_WS)
_TRAILING = frozenset(_WS + b",")


def _skip_ws(body: bytes, i: int) -> int:
    while i < len(body) and body[i] in _SKIP:
        i += 1
    return i


def split_vertices(body: bytes) -> tuple[bytes, np.ndarray] | None:
    """(the body with ``"vertices": []``, the vertices as float64) or None (parse it whole).

    The vertices are (N, d) for rows ``[[x, y, z], ...]`` (d = 2, 3, 4) and (K,) for a flat list.
    """
    at = body.find(_KEY)
    if at < 0:
        return None
    i = _skip_ws(body, at + len(_KEY))
    if body[i : i + 1] != b":":
        return None
    start = _skip_ws(body, i + 1)
    if body[start : start + 1] != b"[":
        return None
    # the array ends before the next string or object brace: it may only hold numbers and [ , ]
    stops = [s for s in (body.find(b'"', start), body.find(b"}", start)) if s >= 0]
    if not stops:
        return None
    end = min(stops)
    while end > start and body[end - 1] in _TRAILING:  # white space and the comma after the array
        end -= 1
    if body[end - 1 : end] != b"]" or body.find(_KEY, end) >= 0:  # the key twice (the array holds no quote)
        return None
    nested = body[_skip_ws(body, start + 1) : _skip_ws(body, start + 1) + 1] == b"["
    values = _rows(body, start, end) if nested else _flat(body[start:end])
    if values is None:
        return None
    return body[:start] + b"[]" + body[end:], values


def _flat(seg: bytes) -> np.ndarray | None:
    if seg.count(b"[") != 1:
        return None
    try:
        values = _FLOATS.validate_json(seg)
    except ValidationError:
        return None
    return np.array(values, dtype=np.float64) if values else None  # [] is no flat list: parse it whole


def _rows(body: bytes, start: int, end: int) -> np.ndarray | None:
    """(N, d) from the ``[[..], ..]`` text ``body[start:end]``, or None unless it is exactly N rows
    of d numbers. Whole-body passes (no 13 MB slice of the array first)."""
    # the structure: brackets and commas, in the one order N rows of d numbers have
    full = body.translate(None, _NUMBER_OR_WS)
    before, after = len(body[:start].translate(None, _NUMBER_OR_WS)), len(body[end:].translate(None, _NUMBER_OR_WS))
    struct = full[before : len(full) - after]
    n = struct.count(b"[") - 1
    first = struct[1 : struct.find(b"]") + 1]
    d = first.count(b",") + 1
    if n < 1 or d not in (2, 3, 4) or first != b"[" + b"," * (d - 1) + b"]":
        return None
    if struct != b"[" + (first + b",") * (n - 1) + first + b"]":
        return None
    # no number outside a row: "[[", "],[" and "]]" touch once the white space is gone (most
    # writers put none or one space there: then no copy is needed)
    tight = body[start : start + 2] == b"[[" and body[end - 2 : end] == b"]]"
    if not (tight and (body.count(b"], [", start, end) == n - 1 or body.count(b"],[", start, end) == n - 1)):
        compact = body[start:end].translate(None, _WS)
        if not (compact.startswith(b"[[") and compact.endswith(b"]]") and compact.count(b"],[") == n - 1):
            return None
    # each slot between two commas (or a bracket and a comma) holds exactly one JSON number:
    # the rows read as one flat list with the brackets turned into spaces
    # (the structure left only number characters between them, so JSON's own parser suffices:
    # each value is an int or a float; finite floats are what FiniteFloat would accept)
    spaced = memoryview(body.translate(_BRACKETS_AS_SPACES))[start + 1 : end - 1]
    try:
        values = from_json(b"".join((b"[", spaced, b"]")), allow_inf_nan=False)
        if len(values) != n * d:
            return None
        out = np.array(values, dtype=np.float64)
    except (ValueError, OverflowError):  # not JSON numbers; an integer beyond the float range
        return None
    if not np.isfinite(out).all():  # 1e400 and the like: FiniteFloat's error, from the whole parse
        return None
    return out.reshape(n, d)
