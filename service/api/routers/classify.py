"""POST /v1/classify: configurations of points -> exact sign vector, stratum and states.

Two ways in, one answer:

- :func:`fast_answer` answers the common case straight from the body's bytes, before FastAPI's
  routing, dependencies and body parsing (:class:`~service.api.middleware.FastPath` calls it):
  a body that is a plain JSON object of ``points`` (or ``configurations``) whose every
  coordinate is a finite number, parsed by pydantic's core into one (B, n, d) float array, and
  classified vectorised (:meth:`~service.ops.batch.BatchOps.stratum_indices`). Configurations lying
  in a stored stratum are answered from JSON serialised once per stratum.
- Everything else, every error included, takes the documented route :func:`classify` with the
  same body, so validation messages, 413/415/422 problems and the OpenAPI schema are those of
  the route.
"""

from __future__ import annotations

from typing import Annotated, Any
from weakref import WeakKeyDictionary

import numpy as np
from fastapi import APIRouter, Body
from fastapi.responses import Response
from pydantic import ValidationError
from pydantic_core import from_json

from ...core.errors import ClothstrataError
from ..budget import over_budget
from ..deps import ServiceDep
from ..examples import CLASSIFY
from ..problems import responses
from ..schemas import ClassifyBatch, ClassifyRequest, ClassifyResult
from ..schemas.common import ROW_LENGTHS
from ..validation import duplicate_key
from . import _adapter, reply

__all__ = ["router", "fast_answer"]

router = APIRouter(prefix="/v1", tags=["classify"])


@router.post(
    "/classify",
    response_model=ClassifyResult | ClassifyBatch,
    summary="Classify a configuration of points",
    description=(
        "Computes the exact sign of every orientation determinant d_ijk (exact for the float "
        "values given: a float filter with a proven error bound, and where it cannot decide an "
        "exact evaluation (error-free float expansions, each triple scaled by an exact power of two)). "
        "3D points are seen from above: looking down the `up` axis (`z` by default; `y` for SoftGym / "
        "PyFleX), in a right-handed frame, so one cloth gives the same signs in any frame; an axis is an "
        "exact coordinate selection. Or give `normal`: the plane orthogonal to it, seen from the side it "
        "points to (a float rotation unless it is an axis; signs are exact for the projected floats). "
        "Rows of 4 numbers (x, y, z, w) need `\"row_format\": \"xyzw\"` (the 4th column is ignored). "
        "`warnings` says when the points do not lie roughly in the table plane (the spread along "
        "`up` exceeds an in-plane spread) and which axis is likely meant.\n\n"
        "For 3 <= n <= the store's n_max the answer names the stratum and its states. A triple "
        "within `tolerance` of a wall (or exactly on one) is listed in `degenerate`, and "
        "`consistent` lists every stored stratum resolving those walls either way; `states` then "
        "keeps the kinds on which they all agree. Larger n gives the signs, their validity and "
        "the S_n-state label (n <= 8), and `note` says no stored stratum exists.\n\n"
        "`configurations` classifies a batch (answer: `results`). Coincident points: 422 naming them. "
        "Limits: points per configuration and configurations per batch, see /v1/meta (413 beyond)."
    ),
    responses=responses(
        400, 413, 415, 422, 503,
        notes={
            413: "More points per configuration or configurations per batch than allowed",
            422: "Also `coincident-points` (two points coincide: `pairs` names them) and fewer than 3 points",
        },
    ),
)
def classify(svc: ServiceDep, body: Annotated[ClassifyRequest, Body(openapi_examples=CLASSIFY)]):
    frame = {"up": body.up, "row_format": body.row_format}
    if body.configurations is not None:
        return _batch_reply(svc, svc.classify_keys(body.configurations, body.tolerance, body.normal, **frame))
    noise = body.noise.model_dump() if body.noise is not None else None
    return reply(ClassifyResult, svc.classify(body.points, body.tolerance, body.normal, noise=noise, **frame))


# per service and n: stratum index -> the JSON of that stratum's classify answer, validated once
_ANSWER_JSON: WeakKeyDictionary = WeakKeyDictionary()
#: strata kept per n (about 1.5 kB each): all of n <= 6; for n = 7 (1.2 M strata) the most asked
_ANSWER_JSON_MAX = 1 << 15


def _stratum_parts(svc, n: int, indices: list[int]) -> list[bytes]:
    """The JSON of the classify answers of stored strata ``indices`` of n."""
    cache = _ANSWER_JSON.setdefault(svc, {}).setdefault(n, {})
    parts = [cache.get(i) for i in indices]
    if None in parts:
        adapter = _adapter(ClassifyResult)
        for j, i in enumerate(indices):
            if parts[j] is None:
                part = cache.get(i)
                if part is None:
                    part = adapter.dump_json(adapter.validate_python(svc.stratum_answer(n, i)), by_alias=True)
                    if len(cache) < _ANSWER_JSON_MAX:
                        cache[i] = part
                parts[j] = part
    return parts


def _batch_json(svc, keys: list) -> bytes:
    """The ClassifyBatch answer of :meth:`Service.classify_keys`, byte for byte what
    ``reply(ClassifyBatch, {"results": svc.classify_many(...)})`` gives, from cached parts."""
    adapter = _adapter(ClassifyResult)
    parts = [
        _stratum_parts(svc, key[0], [key[1]])[0] if isinstance(key, tuple) else adapter.dump_json(adapter.validate_python(key), by_alias=True)
        for key in keys
    ]
    return _results(parts)


def _results(parts: list[bytes]) -> bytes:
    """``{"results":[...]}`` of the parts, copied once (an answer of 1000 is about 1.4 MB)."""
    if not parts:
        return b'{"results":[]}'
    parts = list(parts)
    parts[0] = b'{"results":[' + parts[0]
    parts[-1] = parts[-1] + b"]}"
    return b",".join(parts)


def _batch_reply(svc, keys: list) -> Response:
    return Response(_batch_json(svc, keys), media_type="application/json")


#: beyond this an integer coordinate is refused by the route (and a float is left to it too)
_EXACT = 2**53  # an int: an int64 array compares with it exactly (2**53 + 1 is not rounded down)
_FIELDS = ("points", "configurations")


def fast_answer(state: Any, body: bytes) -> bytes | None:
    """The JSON answer of ``POST /v1/classify`` for ``body``, or None: then the route answers.

    ``state`` is the app's state (the loaded store, the settings). Answered here: exactly one
    of ``points`` (without ``noise``) and ``configurations``, each configuration n >= 3 rows of
    one length of finite numbers (|x| <= 2**53), the other fields as the route accepts them
    (checked by :class:`ClassifyRequest` itself), no duplicated key, within the work budget.
    The coordinates go from pydantic's JSON parser into numpy as they are: JSON numbers give a
    float or integer array, anything else (a string, null, an object, ragged rows) another
    dtype or an error, and a body holding ``true`` or ``false`` anywhere is declined first
    (numpy would read a boolean as a number; no field of this body is a boolean).
    A single configuration, and a body of at most ``inline_body_bytes`` (served on the event
    loop), are answered only when every configuration lies in a stored stratum; a larger batch
    (run off the event loop) is classified whole, :meth:`~service.ops.batch.BatchOps.classify_keys`.
    Anything else, errors included, is None, so the route reports it as it always has.
    """
    svc = state.store.service
    if svc is None:
        return None
    try:
        raw = from_json(body)
    except ValueError:
        return None
    if not isinstance(raw, dict) or "noise" in raw or ("points" in raw) == ("configurations" in raw):
        return None
    if b"true" in body or b"false" in body:
        return None
    single = "points" in raw
    settings = state.settings
    if duplicate_key(body) is not None or over_budget("/v1/classify", raw, set(svc.n_values), settings) is not None:
        return None
    rows = [raw["points"]] if single else raw["configurations"]
    try:
        # every field but the points, by the route's own model (an empty batch stands in for them)
        frame = ClassifyRequest.model_validate({k: v for k, v in raw.items() if k not in _FIELDS} | {"configurations": []})
        arr = np.asarray(rows)
    except (ValidationError, ValueError, TypeError):  # ragged lists make numpy raise ValueError
        return None
    if arr.dtype.kind not in "if" or arr.ndim != 3 or arr.shape[0] == 0 or arr.shape[1] < 3:
        return None
    if arr.shape[2] not in _dims(frame.row_format) or arr.shape[0] > svc.limits.max_configurations:
        return None
    if arr.dtype.kind == "f" and not np.isfinite(arr).all():
        return None
    if arr.min() < -_EXACT or arr.max() > _EXACT:  # not np.abs: it wraps int64's minimum
        return None
    arr = arr.astype(np.float64, copy=False)
    args = (arr, frame.tolerance, frame.normal)
    kwargs = {"up": frame.up, "row_format": frame.row_format}
    index = svc.stratum_indices(*args, **kwargs)
    if (index >= 0).all():
        parts = _stratum_parts(svc, arr.shape[1], index.tolist())
        return parts[0] if single else _results(parts)
    if single or len(body) <= settings.inline_body_bytes:
        return None
    try:  # a large batch, off the event loop: the others one by one, as the route would
        return _batch_json(svc, svc.classify_keys(*args, **kwargs))
    except ClothstrataError:
        return None


def _dims(row_format: str | None) -> tuple[int, ...]:
    """Row lengths the route accepts: 2 or 3, or the one ``row_format`` names (xyzw: 4)."""
    return (2, 3) if row_format is None else (ROW_LENGTHS[row_format],)
