"""GET /v1/states and /v1/states/graph."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query

from ..deps import ServiceDep
from ..examples import KIND, N
from ..problems import responses
from ..schemas import StateGraph, StatesList
from ..schemas.common import KIND_PATTERN
from . import reply, reply_once

router = APIRouter(prefix="/v1/states", tags=["states"])

NQuery = Annotated[int, Query(description="number of points (a stored n)", ge=3, le=64, openapi_examples=N)]
KindQuery = Annotated[
    str,
    Query(
        max_length=64,
        description="state kind: sn, sigma, cyclic, gamma_mn_<m>, gamma_nm_<m> (4 <= m < n)",
        openapi_examples=KIND,
        json_schema_extra={"pattern": KIND_PATTERN},
    ),
]


@router.get(
    "",
    response_model=StatesList,
    summary="The states of a kind",
    description=(
        "Every state of `kind` for `n` points in ascending label order (a label is the lowest sign "
        "vector of the state's strata, `+` < `-`): its number of strata, whether it is internal, "
        "whether two adjacent strata share it (a self-loop), and its degree in the state graph. "
        "An n the store does not hold is 404; an unknown kind is 422."
    ),
    responses=responses(404, 422, 503, notes={422: "An unknown `kind` for this n is `invalid-input`"}),
)
def list_states(svc: ServiceDep, n: NQuery, kind: KindQuery = "sn"):
    return reply_once(svc, (n, kind), StatesList, lambda: svc.states(n, kind))


@router.get(
    "/graph",
    response_model=StateGraph,
    summary="The adjacency graph of the states of a kind",
    description=(
        "Node-link JSON (networkx `node_link_data`, edges under `links`): nodes are state labels "
        "with their `size` and `self_loop`, links carry `weight`, the number of stratum "
        "adjacencies between the two states; self-loops are included."
    ),
    responses=responses(404, 422, 503, notes={422: "An unknown `kind` for this n is `invalid-input`"}),
)
def state_graph(svc: ServiceDep, n: NQuery, kind: KindQuery = "sn"):
    return reply_once(svc, (n, kind), StateGraph, lambda: svc.state_graph(n, kind))
