"""Pictures: /v1/pictures/zones, /v1/pictures/state-graph, /v1/pictures/distances.

SVG (``image/svg+xml``) by default, PNG with ``?format=png``; drawn by matplotlib
(:mod:`service.ops.pictures`) off the event loop, in the request's WorkPool worker.
"""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from fastapi import APIRouter, Query, Request
from fastapi.responses import Response

from ...ops.pictures import MAX_PICTURE_STATES, MEDIA_TYPES
from ..deps import ServiceDep
from ..examples import KIND, MESH, MESH_DISTANCE, N
from ..problems import responses
from ..schemas.mesh import MeshParams
from ..schemas.pictures import DistancesPictureRequest, ZonesPictureRequest
from .mesh import _schema, parse_json, parse_mesh_json, run_work, vertex_array

__all__ = ["router"]

router = APIRouter(prefix="/v1/pictures", tags=["pictures"])

FormatQuery = Annotated[Literal["svg", "png"], Query(description="svg (default) or png")]
_IMAGE = {200: {"content": {"image/svg+xml": {}, "image/png": {}}, "description": "the picture"}}


def _body(model, examples) -> dict:
    return {"requestBody": {"required": True, "content": {"application/json": {"schema": _schema(model), "examples": examples}}}}


def _zones(svc, body: bytes, fmt: str) -> Response:
    req, vertices = parse_mesh_json(body, ZonesPictureRequest)
    params = req.model_dump(include=set(MeshParams.model_fields) - {"m", "method", "samples", "seed"})
    kind = params.pop("kind")
    faces = None if req.faces is None else np.asarray(req.faces, dtype=np.int64).reshape(-1, 3)
    rest = None if req.rest_vertices is None else vertex_array(req.rest_vertices, req.dim, ("rest_vertices",))
    image = svc.zones_picture(vertices, req.corners, kind, fmt=fmt, rest_vertices=rest,
                              title=req.title, faces=faces, **params)
    return Response(image, media_type=MEDIA_TYPES[fmt])


@router.post(
    "/zones",
    response_class=Response,
    summary="The zone map of a mesh",
    description=(
        "The body of /v1/mesh/distribution (m = 5), plus an optional `rest_vertices` layout: each "
        "vertex drawn in its zone's colour, on-wall vertices as x, corners as squares p1..p4, a "
        "legend of labels with counts (Fig 11). Drawn on the rest layout when given, else on the "
        "pose seen from above. SVG by default, PNG with `?format=png`."
    ),
    responses={**_IMAGE, **responses(400, 413, 422, 503)},
    openapi_extra=_body(ZonesPictureRequest, MESH),
)
async def zones_picture(request: Request, svc: ServiceDep, format: FormatQuery = "svg"):
    body = await request.body()
    return await run_work(_zones, svc, body, format)


@router.get(
    "/state-graph",
    response_class=Response,
    summary="The drawing of a state graph",
    description=(
        "The states of `kind` for `n` points on a circle in label order (numbered, with a legend "
        "of labels), an edge per adjacent pair and a red loop beside each state with a self-loop "
        "(Figs 9, 10, 19, 20). SVG by default, PNG with `?format=png`. A kind with more than "
        f"{MAX_PICTURE_STATES} states (n = 7: cyclic and the larger Gamma kinds) is 422: its data is in `/v1/states/graph`."
    ),
    responses={**_IMAGE, **responses(404, 422, 503)},
)
def state_graph_picture(
    svc: ServiceDep,
    n: Annotated[int, Query(ge=3, le=64, description="number of points (a stored n)", openapi_examples=N)],
    kind: Annotated[str, Query(max_length=64, description="state kind", openapi_examples=KIND)] = "sn",
    format: FormatQuery = "svg",
):
    return Response(svc.state_graph_picture(n, kind, fmt=format), media_type=MEDIA_TYPES[format])


def _distances(svc, body: bytes, fmt: str) -> Response:
    req = parse_json(DistancesPictureRequest, body)
    meshes = [
        {"vertices": vertex_array(m.vertices, m.dim, ("meshes", i, "vertices")), "corners": m.corners,
         "faces": None if m.faces is None else np.asarray(m.faces, dtype=np.int64).reshape(-1, 3)}
        for i, m in enumerate(req.meshes)
    ]
    params = req.model_dump(include=set(MeshParams.model_fields))
    kind = params.pop("kind")
    image = svc.distances_picture(meshes, kind, fmt=fmt, names=req.names, **params)
    return Response(image, media_type=MEDIA_TYPES[fmt])


@router.post(
    "/distances",
    response_class=Response,
    summary="The distance matrix of several meshes as a heatmap",
    description=(
        "The body of /v1/mesh/distance (plus optional `names`): the Euclidean distances between the "
        "meshes' distributions as a heatmap with the values written in (Fig 13). SVG by default, "
        "PNG with `?format=png`."
    ),
    responses={**_IMAGE, **responses(400, 413, 422, 503)},
    openapi_extra=_body(DistancesPictureRequest, MESH_DISTANCE),
)
async def distances_picture(request: Request, svc: ServiceDep, format: FormatQuery = "svg"):
    body = await request.body()
    return await run_work(_distances, svc, body, format)
