"""POST /v1/mesh/apply (a primitive on a mesh), /v1/mesh/apply/file, /v1/mesh/plans, and the
picture of a plan, POST /v1/pictures/mesh-plan (Fig 14).

Bodies are read raw and parsed as the distribution route parses them (the vertices straight
into numpy); the work runs in the request's WorkPool worker under its deadline.
"""

from __future__ import annotations

import json

import numpy as np
from fastapi import APIRouter, Request
from fastapi.responses import Response
from pydantic import ValidationError
from fastapi.exceptions import RequestValidationError

from ...ops.pictures import MEDIA_TYPES
from ..deps import ServiceDep
from ..problems import responses
from ..schemas.mesh import MeshParams
from ..schemas.primitives import ApplyAnswer, ApplyRequest, MeshPlanAnswer, MeshPlanPictureRequest, MeshPlanRequest
from . import reply
from .mesh import _FILE_FIELDS, _coerce, _invalid, _schema, parse_corners, parse_mesh_json, run_work, vertex_array
from .pictures import _IMAGE, FormatQuery

__all__ = ["router", "pictures_router", "APPLY_EXAMPLES", "PLAN_EXAMPLES"]

router = APIRouter(prefix="/v1/mesh", tags=["mesh"])
pictures_router = APIRouter(prefix="/v1/pictures", tags=["pictures"])

_XS = [round(0.1 * i, 1) for i in range(7)]
_YS = [round(0.1 * j, 1) for j in range(5)]
_CLOTH = [[x, y, 0.0] for y in _YS for x in _XS]  # a flat 0.6 x 0.4 cloth, vertex 7 * row + column
_CORNERS = [0, 6, 34, 28]


def _ex(summary: str, value, description: str = "") -> dict:
    return {"summary": summary, "value": value, **({"description": description} if description else {})}


APPLY_EXAMPLES = {
    "corner_fold": _ex(
        "Corner p1 laid 40 % of the way along the diagonal",
        {"vertices": _CLOTH, "corners": _CORNERS, "kind": "sigma",
         "primitive": {"type": "corner-fold", "corner": 1, "to": [0.24, 0.16]}},
        "The ideal model folds along the perpendicular bisector of p1 -> to.",
    ),
    "half_fold": _ex(
        "A half fold: p1 and p4 laid onto p2 and p3 (degenerate)",
        {"vertices": _CLOTH, "corners": _CORNERS, "primitive": {"type": "fold", "line": [[0.3, 0.0], [0.3, 0.4]]}},
        "The corners coincide: `warnings` says so and `nearby` gives the distribution under a small placement noise.",
    ),
    "flip": _ex("Turn the cloth over", {"vertices": _CLOTH, "corners": _CORNERS,
                                          "primitive": {"type": "flip", "axis": [[0.0, 0.2], [0.6, 0.2]]}}),
}
PLAN_EXAMPLES = {
    "corner_fold_goal": _ex(
        "To the distribution of a corner fold, in one step",
        {"vertices": _CLOTH, "corners": _CORNERS, "kind": "sigma", "target": {"goal": "corner-fold"}, "max_steps": 1},
    ),
    "counts": _ex(
        "To given counts",
        {"vertices": _CLOTH, "corners": _CORNERS, "target": {"counts": {"++++++++++": 10, "+++++++++-": 12}},
         "max_steps": 2, "primitives": ["corner-fold"]},
    ),
}


def _body(model, examples) -> dict:
    return {"requestBody": {"required": True, "content": {"application/json": {"schema": _schema(model), "examples": examples}}}}


def _faces(req):
    return None if req.faces is None else np.asarray(req.faces, dtype=np.int64).reshape(-1, 3)


def _apply(svc, body: bytes):
    req, vertices = parse_mesh_json(body, ApplyRequest)
    params = req.model_dump(include=set(MeshParams.model_fields))
    rest = None if req.rest_vertices is None else vertex_array(req.rest_vertices, req.dim, ("rest_vertices",))
    noise = None if req.noise is None else req.noise.model_dump(exclude_none=True)
    data = svc.apply_primitive(vertices, req.corners, req.primitive.model_dump(), model=req.model, faces=_faces(req),
                               thickness=req.thickness, rest_vertices=rest, noise=noise, params=req.params, **params)
    return reply(ApplyAnswer, data)


_APPLY_DESCRIPTION = (
    "The body of /v1/mesh/distribution plus a `primitive`, in table coordinates (seen from above):\n\n"
    "- `{\"type\": \"fold\", \"line\": [[x1, y1], [x2, y2]]}`: the part left of the directed line is turned over onto the rest;\n"
    "- `{\"type\": \"corner-fold\", \"corner\": 1..4, \"to\": [x, y]}`: corner p_c laid at `to` (ideal: the fold along the "
    "perpendicular bisector of corner -> to);\n"
    "- `{\"type\": \"flip\", \"axis\": [[x1, y1], [x2, y2]]}`: the whole cloth turned over;\n"
    "- `{\"type\": \"pick-place\", \"vertex\": v, \"to\": [x, y]}`: one grasped vertex carried to `to` (ideal: a corner only).\n\n"
    "`model` `ideal` (default) is exact geometry: the moved part is reflected across the line, its layers reversed, and "
    "it rests one `thickness` above what it lands on; on a flat cloth every edge not straddling the line keeps its "
    "length. `mujoco` runs the cloth simulator (the `[sim]` extra; 501 without it) under the request deadline: the "
    "answer's `details` say it is approximate, with the MuJoCo version, parameters and whether the cloth settled.\n\n"
    "The answer: the new `vertices` (the input's frame), their `distribution`, the input's counts `before`, per state "
    "`changes`, the Euclidean `distance` between the two count vectors, and `warnings`: the fold line misses the "
    "cloth, or the prediction is unstable because a corner lands on a corner or a wall (`degenerate`); then `nearby` "
    "gives the distributions under a small placement noise, as probabilities."
)


@router.post(
    "/apply",
    response_model=ApplyAnswer,
    summary="Apply a manipulation primitive to a mesh",
    description=_APPLY_DESCRIPTION,
    responses=responses(
        400, 413, 415, 422, 501, 503, 504,
        notes={422: "Also a fold line of two equal points, a corner out of 1..4, a `to` off the table, pick-place of a "
                    "non-corner in the ideal model, mujoco without faces (`invalid-input`)",
               501: "model mujoco without the simulator installed (`simulator-unavailable`): pip install 'clothstrata[sim]'"},
    ),
    openapi_extra=_body(ApplyRequest, APPLY_EXAMPLES),
)
async def mesh_apply(request: Request, svc: ServiceDep):
    body = await request.body()
    return await run_work(_apply, svc, body)


def _form_json(fields: dict, name: str):
    text = fields.pop(name, None)
    if text is None:
        return None
    try:
        return json.loads(text)
    except ValueError:
        raise _invalid((name,), f"{name} is a JSON object in a form field, e.g. {name}={{\"type\": \"fold\", ...}}") from None


def _file_apply(svc, data: bytes, fmt: str, name: str, fields: dict):
    from ...io import read_mesh

    mesh = read_mesh(data, format=fmt, name=name)
    corners = fields.pop("corners", None)
    if isinstance(corners, str):
        text = corners.strip()
        corners = parse_corners(text.strip("[]")) if text != "auto" else "auto"
    return reply(ApplyAnswer, svc.apply_primitive(mesh, corners, **fields))


_OWN_FIELDS = ("primitive", "model", "thickness", "noise", "params")
_APPLY_FILE_BODY = {
    "requestBody": {
        "required": True,
        "content": {
            "multipart/form-data": {
                "schema": {
                    "type": "object",
                    "required": ["file", "primitive"],
                    "properties": {
                        "file": {"type": "string", "format": "binary", "description": "OBJ, PLY, STL, OFF, GLB, NPZ or NPY (by suffix)"},
                        "primitive": {"type": "string", "description": 'the primitive as JSON, e.g. {"type": "fold", "line": [[0, -1], [0, 1]]}'},
                        "model": {"type": "string", "enum": ["ideal", "mujoco"], "default": "ideal"},
                        "thickness": {"type": "number"},
                        "noise": {"type": "string", "description": 'JSON: {"sigma": s, "samples": n, "seed": k}'},
                        "params": {"type": "string", "description": "JSON: the simulator's parameters"},
                        **_FILE_FIELDS,
                    },
                }
            }
        },
    }
}


@router.post(
    "/apply/file",
    response_model=ApplyAnswer,
    summary="Apply a manipulation primitive to a mesh file",
    description=(
        "As /v1/mesh/apply, for a mesh file: multipart `file` (OBJ, PLY, STL, OFF, GLB, NPZ or NPY) with the other "
        "fields as form fields; `primitive` (and `noise`, `params`) as JSON text, e.g. "
        "`primitive={\"type\": \"corner-fold\", \"corner\": 1, \"to\": [-0.06, -0.04]}`. An `.npz` may carry "
        "`faces`, `corners` and `rest_vertices` (what the simulator needs)."
    ),
    responses=responses(400, 413, 422, 501, 503, 504),
    openapi_extra=_APPLY_FILE_BODY,
)
async def mesh_apply_file(request: Request, svc: ServiceDep):
    from ...io import format_of

    media_type = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if media_type != "multipart/form-data":
        raise _invalid((), "send multipart/form-data with a part `file` and a form field `primitive` (JSON)", "missing")
    form = await request.form()
    upload = form.get("file")
    if upload is None or isinstance(upload, str):
        raise _invalid(("file",), "a multipart body needs a part named `file` holding the mesh file", "missing")
    data = await upload.read()
    name = upload.filename or ""
    fields = {k: v for k, v in form.multi_items() if k != "file"}
    fmt = fields.pop("format", None) or format_of(name, upload.content_type if upload.content_type != "application/octet-stream" else None)
    own = {k: fields.pop(k) for k in _OWN_FIELDS if k in fields}
    primitive = _form_json(own, "primitive")
    if primitive is None:
        raise _invalid(("primitive",), "field required: primitive (a JSON object)", "missing")
    try:
        params = MeshParams.model_validate({k: _coerce(k, v) for k, v in fields.items() if k != "corners"})
    except ValidationError as exc:
        raise RequestValidationError([{**e, "loc": ("body", *e["loc"])} for e in exc.errors(include_url=False, include_input=False)]) from None
    values = params.model_dump()
    if "corners" in fields:
        values["corners"] = fields["corners"]
    values["primitive"] = primitive
    values["model"] = own.get("model", "ideal")
    if "thickness" in own:
        values["thickness"] = _coerce("thickness", own["thickness"])
    values["noise"] = _form_json(own, "noise")
    values["params"] = _form_json(own, "params")
    return await run_work(_file_apply, svc, data, fmt, name, values)


def _plan_args(req) -> dict:
    params = req.model_dump(include=set(MeshParams.model_fields))
    target = req.target.model_dump(exclude_none=True)
    if "vertices" in target:
        target["vertices"] = vertex_array(req.target.vertices, req.target.dim, ("target", "vertices"))
        target.pop("dim", None)
        if req.target.faces is not None:
            target["faces"] = np.asarray(req.target.faces, dtype=np.int64).reshape(-1, 3)
    return dict(target=target, faces=_faces(req), max_steps=req.max_steps, primitives=req.primitives,
                distance_tolerance=req.distance_tolerance, beam=req.beam, model=req.model, thickness=req.thickness,
                **params)


def _plans(svc, body: bytes):
    req, vertices = parse_mesh_json(body, MeshPlanRequest)
    return reply(MeshPlanAnswer, svc.plan_mesh(vertices, req.corners, **_plan_args(req)))


@router.post(
    "/plans",
    response_model=MeshPlanAnswer,
    summary="A plan of primitives from a mesh to a target distribution",
    description=(
        "The body of /v1/mesh/distribution (m = 5) plus a `target`: `{\"counts\": {label: count}}`, a target mesh "
        "`{\"vertices\": [...], \"corners\", \"faces\"}` (the start's corners by default), or `{\"goal\": \"half-fold\" | "
        "\"quarter-fold\" | \"diagonal-fold\" | \"corner-fold\"}`. A beam search (`beam`, default 2) over a finite "
        "candidate set of ideal primitives per step (fold lines through pairs of 16 points on the cloth's convex "
        "hull, each corner on an 11 x 11 grid over its bounding box, 4 flips; the best refined locally), at most "
        "`max_steps` (default 3) steps of the `primitives` types. Each step gives its primitive, predicted pose, "
        "distribution and Euclidean distance (between count vectors) to the target; `reached` when the final "
        "distance is at most `distance_tolerance`. This is the subpath of Fig 14."
    ),
    responses=responses(400, 413, 415, 422, 503, 504,
                        notes={422: "Also a target label of another kind or m, a max_steps out of 1..6 (`invalid-input`)"}),
    openapi_extra=_body(MeshPlanRequest, PLAN_EXAMPLES),
)
async def mesh_plans(request: Request, svc: ServiceDep):
    body = await request.body()
    return await run_work(_plans, svc, body)


def _plan_picture(svc, body: bytes, fmt: str) -> Response:
    req, vertices = parse_mesh_json(body, MeshPlanPictureRequest)
    args = _plan_args(req)
    image = svc.mesh_plan_picture(vertices, req.corners, fmt=fmt, title=req.title, **args)
    return Response(image, media_type=MEDIA_TYPES[fmt])


@pictures_router.post(
    "/mesh-plan",
    response_class=Response,
    summary="The picture of a plan between distributions (Fig 14)",
    description=(
        "The body of /v1/mesh/plans (plus an optional `title`): a strip of the poses of the plan, the start first, "
        "each seen from above with its vertices coloured by zone and its histogram beneath, as in Fig 14. SVG by "
        "default, PNG with `?format=png`; at most 7 panels (max_steps <= 6)."
    ),
    responses={**_IMAGE, **responses(400, 413, 422, 503, 504)},
    openapi_extra=_body(MeshPlanPictureRequest, PLAN_EXAMPLES),
)
async def mesh_plan_picture(request: Request, svc: ServiceDep, format: FormatQuery = "svg"):
    body = await request.body()
    return await run_work(_plan_picture, svc, body, format)
