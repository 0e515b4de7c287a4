"""POST /v1/trajectories/label and /v1/trajectories/mesh: frames -> strata and exact wall crossings."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Body

from ..deps import ServiceDep
from ..examples import MESH_TRAJECTORY, TRAJECTORY
from ..problems import responses
from ..schemas import MeshTrajectory, MeshTrajectoryRequest, TrajectoryLabels, TrajectoryRequest
from . import reply

router = APIRouter(prefix="/v1/trajectories", tags=["trajectories"])


@router.post(
    "/label",
    response_model=TrajectoryLabels,
    summary="Label a trajectory: strata per frame and every wall crossing",
    description=(
        "`frames` (T x n x (2|3), the same labelled points in every frame; `up` / `normal` / `row_format` as "
        "in classify) and optional strictly increasing `times`. Points move linearly between frames, so every "
        "orientation determinant is a polynomial of degree <= 2 in time: its sign changes are found exactly "
        "(integer coefficients from the exact float values; irrational roots compared exactly), so a "
        "crossing is never missed, even when the sign changes twice between two frames, and never misplaced "
        "near a frame boundary. `t` is the exact time correctly rounded (in the units of `times`, else frame "
        "indices); `frame` the interval's first frame.\n\n"
        "`frames` gives each frame's stratum and states; `events` every change in time order, with the triple, "
        "which point passes between the other two (`alignment`), the signs before and after, whether it is "
        "`simultaneous` with others, whether before/after is a stored adjacency, or else `codimension2`, and "
        "the states that change. A triple that touches a wall and returns is listed in `touches`. "
        "Limits: frames per trajectory, see /v1/meta (413 beyond)."
    ),
    responses=responses(400, 413, 422, 503),
)
def label_trajectory(svc: ServiceDep, body: Annotated[TrajectoryRequest, Body(openapi_examples=TRAJECTORY)]):
    return reply(
        TrajectoryLabels,
        svc.label_trajectory(body.frames, body.times, up=body.up, normal=body.normal, row_format=body.row_format),
    )


@router.post(
    "/mesh",
    response_model=MeshTrajectory,
    summary="The state distribution of a mesh trajectory, frame by frame",
    description=(
        "`frames` (T x V x (2|3), the same vertices in every frame) with the 4 `corners`: the distribution of "
        "/v1/mesh/distribution for every frame (counts in `labels` order), and `changes`, the frames whose "
        "counts differ from the previous frame's."
    ),
    responses=responses(400, 413, 422, 503),
)
def label_mesh_trajectory(svc: ServiceDep, body: Annotated[MeshTrajectoryRequest, Body(openapi_examples=MESH_TRAJECTORY)]):
    return reply(
        MeshTrajectory,
        svc.label_mesh_trajectory(
            body.frames,
            body.corners,
            body.kind,
            body.m,
            up=body.up,
            normal=body.normal,
            row_format=body.row_format,
            tolerance=body.tolerance,
        ),
    )
