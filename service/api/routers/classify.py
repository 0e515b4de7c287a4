"""POST /v1/classify: configurations of points -> exact sign vector, stratum and states."""

from __future__ import annotations

from typing import Annotated
from weakref import WeakKeyDictionary

from fastapi import APIRouter, Body
from fastapi.responses import Response

from ..deps import ServiceDep
from ..examples import CLASSIFY
from ..problems import responses
from ..schemas import ClassifyBatch, ClassifyRequest, ClassifyResult
from . import _adapter, reply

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


# per service: (n, stratum index) -> the JSON of that stratum's classify answer, validated once
_ANSWER_JSON: WeakKeyDictionary = WeakKeyDictionary()


def _batch_reply(svc, keys: list) -> Response:
    """The ClassifyBatch answer of :meth:`Service.classify_keys`, byte for byte what
    ``reply(ClassifyBatch, {"results": svc.classify_many(...)})`` gives, from cached parts."""
    adapter = _adapter(ClassifyResult)
    cache = _ANSWER_JSON.setdefault(svc, {})
    parts = []
    for key in keys:
        if isinstance(key, tuple):
            part = cache.get(key)
            if part is None:
                part = cache[key] = adapter.dump_json(adapter.validate_python(svc.stratum_answer(*key)), by_alias=True)
        else:
            part = adapter.dump_json(adapter.validate_python(key), by_alias=True)
        parts.append(part)
    return Response(b'{"results":[' + b",".join(parts) + b"]}", media_type="application/json")
