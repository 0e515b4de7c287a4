"""POST /v1/mesh/distribution and /v1/mesh/distance (section 4, Figs 11-13)."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Body

from ..deps import ServiceDep
from ..examples import MESH, MESH_DISTANCE
from ..problems import responses
from ..schemas import MeshDistance, MeshDistanceRequest, MeshDistribution, MeshRequest
from . import reply

router = APIRouter(prefix="/v1/mesh", tags=["mesh"])


@router.post(
    "/distribution",
    response_model=MeshDistribution,
    summary="Distribution of a mesh's vertices over states",
    description=(
        "With m = 5 each vertex that is not a corner forms a configuration with the 4 corners: "
        "the corners are p1..p4 in the order given, the vertex is p5. Its exact sign vector names "
        "a stratum of Conf_5(R^2) whose state (of `kind`) is the vertex's zone. Vertices with a "
        "zero sign (collinear with two corners) are listed in `on_wall` and not binned.\n\n"
        "`labels` lists every state of the kind in ascending order; `counts` and the normalised "
        "`histogram` follow it. 3D vertices are projected onto z = 0 seen from above, or onto the "
        "plane orthogonal to `normal`. Corner indices (0-based) must be distinct and in range. "
        "Limit: vertices per request, see /v1/meta (413 beyond)."
    ),
    responses=responses(400, 413, 422, 503),
)
def distribution(svc: ServiceDep, body: Annotated[MeshRequest, Body(openapi_examples=MESH)]):
    return reply(MeshDistribution, svc.mesh_distribution(body.vertices, body.corners, body.kind, body.m, body.normal))


@router.post(
    "/distance",
    response_model=MeshDistance,
    summary="Distances between the distributions of several meshes",
    description=(
        "The normalised histogram of each mesh (as in /v1/mesh/distribution) and the Euclidean "
        "distance matrix between them (Fig 13). All meshes share `kind`, `m` and `normal`; the "
        "vertex limit applies to all meshes together."
    ),
    responses=responses(400, 413, 422, 503),
)
def distance(svc: ServiceDep, body: Annotated[MeshDistanceRequest, Body(openapi_examples=MESH_DISTANCE)]):
    meshes = [{"vertices": m.vertices, "corners": m.corners} for m in body.meshes]
    return reply(MeshDistance, svc.mesh_distance(meshes, body.kind, body.m, body.normal))
