"""GET /v1/states and /v1/states/graph."""

from __future__ import annotations

import threading
from collections import OrderedDict
from typing import Annotated
from weakref import WeakKeyDictionary

from fastapi import APIRouter, Query
from fastapi.responses import Response

from ..deps import ServiceDep
from ..examples import KIND, N
from ..problems import responses
from ..schemas import StateGraph, StatesList
from ..schemas.common import KIND_PATTERN
from . import _adapter, reply_once

#: states (nodes) per page unless ``limit`` says otherwise, and the most one page holds: every
#: kind of n <= 6 fits one page; n = 7's larger kinds (cyclic: 171228 states, an 85 MB graph)
#: come in pages of a few MB
PAGE = 10_000
MAX_PAGE = 50_000
#: serialised pages kept per loaded service (validating a 10000-node page costs 1-3 s)
PAGES_KEPT = 8
_PAGES: WeakKeyDictionary = WeakKeyDictionary()
_PAGES_LOCK = threading.Lock()


def _page_reply(svc, key, model, make) -> Response:
    """One page as JSON, from a small per-service LRU of serialised pages."""
    with _PAGES_LOCK:
        cache = _PAGES.setdefault(svc, OrderedDict())
        body = cache.get((model, key))
        if body is not None:
            cache.move_to_end((model, key))
    if body is None:  # two threads may both serialise one page: the same bytes
        adapter = _adapter(model)
        body = adapter.dump_json(adapter.validate_python(make()), by_alias=True)
        with _PAGES_LOCK:
            cache[(model, key)] = body
            while len(cache) > PAGES_KEPT:
                cache.popitem(last=False)
    return Response(body, media_type="application/json")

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
OffsetQuery = Annotated[int, Query(ge=0, le=10**9, description="first state of the page (label order)")]
LimitQuery = Annotated[
    int, Query(ge=1, le=MAX_PAGE, description=f"states per page (default {PAGE}, at most {MAX_PAGE}); `next_offset` "
               "in the answer gives the next page")
]


@router.get(
    "",
    response_model=StatesList,
    summary="The states of a kind",
    description=(
        "Every state of `kind` for `n` points in ascending label order (a label is the lowest sign "
        "vector of the state's strata, `+` < `-`): its number of strata, whether it is internal, "
        "whether two adjacent strata share it (a self-loop), and its degree in the state graph. "
        "An n the store does not hold is 404; an unknown kind is 422. One page holds at most `limit` "
        f"states (default {PAGE}: every kind of n <= 6 fits one page); `next_offset` gives the next page."
    ),
    responses=responses(404, 422, 503, notes={422: "An unknown `kind` for this n is `invalid-input`"}),
)
def list_states(svc: ServiceDep, n: NQuery, kind: KindQuery = "sn", offset: OffsetQuery = 0, limit: LimitQuery = PAGE):
    if offset == 0 and svc.state_count(n, kind) <= limit:  # the whole list: serialised once
        return reply_once(svc, (n, kind), StatesList, lambda: svc.states(n, kind))
    return _page_reply(svc, (n, kind, offset, limit), StatesList, lambda: svc.states(n, kind, offset, limit))


@router.get(
    "/graph",
    response_model=StateGraph,
    summary="The adjacency graph of the states of a kind",
    description=(
        "Node-link JSON (networkx `node_link_data`, edges under `links`): nodes are state labels "
        "with their `size` and `self_loop`, links carry `weight`, the number of stratum "
        "adjacencies between the two states; self-loops are included. One page holds at most `limit` "
        f"nodes (default {PAGE}; n = 7 cyclic has 171228) in label order and the links whose `source` is "
        "among them, so the pages together hold every link once; `next_offset` gives the next page."
    ),
    responses=responses(404, 422, 503, notes={422: "An unknown `kind` for this n is `invalid-input`"}),
)
def state_graph(svc: ServiceDep, n: NQuery, kind: KindQuery = "sn", offset: OffsetQuery = 0, limit: LimitQuery = PAGE):
    if offset == 0 and svc.state_count(n, kind) <= limit:
        return reply_once(svc, (n, kind), StateGraph, lambda: svc.state_graph(n, kind))
    return _page_reply(svc, (n, kind, offset, limit), StateGraph, lambda: svc.state_graph(n, kind, offset, limit))
