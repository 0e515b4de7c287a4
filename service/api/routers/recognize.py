"""POST /v1/recognize: cloth states from a depth image, by the configured model (approximate).

The model is the file named by ``CLOTHSTRATA_MODEL`` (``clothstrata learn``), loaded on the first
request and kept (:class:`service.ops.recognize.Recognizer`); without one, or with one that
cannot be used (another format version), the route answers 503 ``model-unavailable`` saying
how to configure one. The body is the image itself: a ``.npy`` file or a 16-bit PNG.
"""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query, Request

from ...ops.recognize import HOW_TO_CONFIGURE
from ..problems import responses
from ..schemas.recognize import Recognition
from . import reply
from .mesh import run_work

__all__ = ["router"]

router = APIRouter(prefix="/v1", tags=["recognize"])

_BODY = {
    "requestBody": {
        "required": True,
        "content": {
            "application/x-npy": {
                "schema": {"type": "string", "format": "binary"},
                "description": "a .npy file: a 2-D array of depths in metres from the camera (NaN: no depth)",
            },
            "image/png": {
                "schema": {"type": "string", "format": "binary"},
                "description": "a 16-bit grayscale PNG of depths in units of `scale` metres (0: no depth)",
            },
        },
    }
}


def _recognize(recognizer, body: bytes, scale: float):
    return reply(Recognition, recognizer.recognize(body, scale))


@router.post(
    "/recognize",
    response_model=Recognition,
    summary="Cloth state distributions from a depth image (a learned, approximate model)",
    description=(
        "A depth image seen from above (orthographic, looking down the up axis, as `clothstrata simulate` "
        "renders them), of the size and pixel size the configured model was trained on (`model.image_shape`, "
        "`model.pixel`; the bare table at `model.camera_height` metres). The answer: the predicted "
        "distribution of the mesh's vertices over the states of each kind (as /v1/mesh/distribution would "
        "count them), the most likely most-populated state, and what the model is with its held-out error. "
        "It is approximate (`approximate: true`): for exact states, send the mesh to /v1/mesh/distribution. "
        "`warnings` says when the image is unlike the training data (depths or features outside the ranges "
        "trained on, pixels with no depth).\n\n"
        f"Needs a model: {HOW_TO_CONFIGURE}; without one the route answers 503 `model-unavailable`."
    ),
    responses=responses(
        413, 422, 503,
        notes={422: "Also an image of another size than the model's, or a body that is no .npy or 16-bit PNG",
               503: "Also `model-unavailable`: no model configured, or one of another format version"},
    ),
    openapi_extra=_BODY,
)
async def recognize(
    request: Request,
    scale: Annotated[float, Query(gt=0, le=1, description="metres per unit of a PNG's values (default 0.001: mm)")] = 0.001,
):
    body = await request.body()
    return await run_work(_recognize, request.app.state.recognizer, body, scale)
