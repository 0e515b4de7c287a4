"""POST /v1/transitions/shortest: shortest sequences of wall crossings."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Body

from ..deps import ServiceDep
from ..examples import TRANSITIONS
from ..problems import responses
from ..schemas import Transition, TransitionRequest
from . import reply

router = APIRouter(prefix="/v1/transitions", tags=["transitions"])


@router.post(
    "/shortest",
    response_model=Transition,
    summary="Shortest transition between strata or states",
    description=(
        "A shortest path in the certified adjacency graph of strata (`over: strata`, A* with the "
        "Hamming distance as a consistent heuristic), or in the quotient graph of a state kind "
        "(`over: sn`, `sigma`, ...; breadth-first). `source` is a stratum (`signs`) or a "
        "configuration (`points`, not on a wall); `target` also accepts a state (`state` label "
        "and `kind`): its nearest member.\n\n"
        "Each step of `path` names the stratum (or state) reached and the wall crossed: the "
        "triple, the alignment `i-j-k` (p_j ends up between p_i and p_k), the points of the triple "
        "allowed to move (`movers`), the wall witness and the strata left and entered. Over a state "
        "kind the crossing shown is the lowest-numbered stratum adjacency realising the step.\n\n"
        "Options: `movable` (1-based points that may move: every crossing's triple must contain "
        "one, e.g. only the grasped corners), `avoid` (strata, or over a kind state labels, not to "
        "visit) and `avoid_states` (every stratum of these states, e.g. the S_n-state of strata with "
        "two points inside the hull). Note that avoiding all internal strata leaves no path at all: "
        "any wall crossing out of convex position puts a point inside the hull of the others. "
        "When no path exists the answer is a 422 `no-path` problem whose `reason` says why.\n\n"
        "To execute it: with the source given as `points`, `plan` holds the request of "
        "`POST /v1/plans/motion` (`href`, `method`, `body`) whose answer names the motions: which "
        "point to move, from where to where, leaving the points not in `movable` where they are."
    ),
    responses=responses(
        400, 404, 413, 415, 422, 503,
        notes={
            422: (
                "Also `no-path` (no allowed sequence of crossings joins source and target: `reason`), "
                "`invalid-signs` and `not-realisable` for a bad sign vector, `coincident-points`"
            ),
        },
    ),
)
def shortest_transition(svc: ServiceDep, body: Annotated[TransitionRequest, Body(openapi_examples=TRANSITIONS)]):
    result = svc.shortest(
        body.source.model_dump(exclude_none=True),
        body.target.model_dump(exclude_none=True),
        over=body.over,
        movable=body.movable,
        avoid=body.avoid,
        avoid_states=[a.model_dump() for a in body.avoid_states or []],
    )
    return reply(Transition, result)
