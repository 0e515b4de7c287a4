"""POST /v1/plans/motion: single-point motion plans a robot can execute, from the real configuration."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Body, Query
from fastapi.responses import Response

from ..deps import ServiceDep
from ..examples import PLANS
from ..problems import responses
from ..schemas import MotionPlan, PlanRequest
from . import reply

motion = APIRouter(prefix="/v1/plans", tags=["plans"])


def _run(svc, body: PlanRequest, picture: str | None = None):
    call = svc.plan if picture is None else (lambda *a, **k: svc.plan_picture(*a, fmt=picture, **k))
    return call(
        body.points,
        body.target.model_dump(exclude_none=True),
        movable=body.movable,
        clearance=body.clearance,
        bounds=body.bounds,
        max_steps=body.max_steps,
        normal=body.normal,
        up=body.up,
        row_format=body.row_format,
        noise=None if body.noise is None else body.noise.model_dump(),
        actuation=None if body.actuation is None else body.actuation.model_dump(exclude_none=True),
        objective=body.objective,
        min_success=body.min_success,
    )


@motion.post(
    "/motion",
    response_model=MotionPlan,
    summary="Plan single-point moves from a configuration to a target stratum or state",
    description=(
        "Where `/v1/transitions/shortest` names sign vectors, this names motions: each step moves "
        "**one** point (`move`, 1-based) along a straight segment `from` -> `to` while every other "
        "point stands still, and crosses exactly one wall (`crosses.triple`, with `alignment` "
        "`i-j-k`: p_j passes between p_i and p_k) or none (`reposition`: a move inside the point's "
        "cell that opens a later crossing). `waypoints` are the full configurations after each "
        "step, in the input's frame and row format; points not in `movable` stay bit for bit "
        "where they are, and a moved 3D point keeps its height.\n\n"
        "Moving p changes only the signs of the triples containing p, and each is linear along "
        "the segment, so a step whose two ends differ in one sign crosses that wall exactly once "
        "and no other: the plan is searched over the cells of the lines through pairs of the other "
        "points, exactly (waypoints are short dyadic floats re-checked with exact signs). "
        "`length` counts crossings; `minimal` is true when it equals `shortest`, the combinatorial "
        "shortest length under the same `movable`.\n\n"
        "Options: `clearance` (every point placed keeps this distance from every wall through it, "
        "relative to the configuration's bounding-box diagonal), `bounds` (a box, in table "
        "coordinates, that every point stays in), `max_steps`. When no plan exists the answer is "
        "a 422 `no-plan` problem whose `reason` says why: fixed-wall (the target needs a fixed "
        "point to move), no-cell (the lines through the fixed points bound no cell the target "
        "needs), bounds, clearance, max-steps, unreachable, not-found, or success.\n\n"
        "Uncertainty: `actuation` (`{\"sigma\": s}` or `{\"covariance\": [[a, b], [b, d]]}`) says where a placed "
        "point lands around `to`, `noise` (as for /v1/classify) how well the points are seen. Each step's "
        "`p_success` is then the probability that the point lands in the planned cell, the Gaussian mass of a "
        "convex polygon computed exactly up to `bound` (Owen's T function, not sampling); the other points' "
        "noise enters to first order (see `model`). The plan's `p_success` is the product, `p_start` the "
        "probability that the observed start stratum is the true one. `objective: robust` places each `to` where "
        "it most likely lands and prefers the most probable of the shortest plans found; `min_success` refuses "
        "a plan below it (`reason` success, with `best`, the probability found, and `step`, the step limiting it)."
    ),
    responses=responses(400, 404, 413, 422, 503),
)
def plan_motion(svc: ServiceDep, body: Annotated[PlanRequest, Body(openapi_examples=PLANS)]):
    return reply(MotionPlan, _run(svc, body))


pictures = APIRouter(prefix="/v1/pictures", tags=["pictures"])


@pictures.post(
    "/plan",
    response_class=Response,
    summary="Picture of a motion plan (SVG, or PNG with ?format=png)",
    description=(
        "The plan of `POST /v1/plans/motion` for the same body, drawn in table coordinates: the "
        "points where they end (filled; fixed points grey), where moved points started (hollow), "
        "one arrow per step (dashed for a reposition) labelled with its number and alignment, and "
        "the line of each wall crossed, as it was when crossed (dotted red). In the SVG each "
        "element has an id: `point-<i>`, `start-<i>`, `move-<k>`, `wall-<k>`."
    ),
    responses={
        200: {"content": {"image/svg+xml": {}, "image/png": {}}, "description": "the picture"},
        **responses(400, 404, 413, 422, 503),
    },
)
def plan_picture(
    svc: ServiceDep,
    body: Annotated[PlanRequest, Body(openapi_examples=PLANS)],
    format: Annotated[str, Query(pattern="^(svg|png)$", description="svg (default) or png")] = "svg",
):
    content, media_type = _run(svc, body, picture=format)
    return Response(content, media_type=media_type)


router = APIRouter()
router.include_router(motion)
router.include_router(pictures)
