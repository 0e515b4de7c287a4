"""GET /v1/strata/{signs} and its neighbours."""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Path

from ...core.errors import NotRealisable
from ..deps import ServiceDep
from ..examples import SIGNS
from ..problems import ProblemError, responses
from ..schemas import Neighbors, Stratum
from ..schemas.strata import OrbitStratum
from ..schemas.common import SIGNS_PATTERN
from . import reply

router = APIRouter(prefix="/v1/strata", tags=["strata"])

SignsPath = Annotated[
    str,
    Path(
        max_length=4096,
        description="the stratum's sign vector: `+`/`-` in the paper's triple order (length C(n,3))",
        openapi_examples=SIGNS,
        json_schema_extra={"pattern": SIGNS_PATTERN},
    ),
]


def _lookup(call, signs: str):
    try:
        return call(signs)
    except NotRealisable as exc:  # a path naming nothing that exists: 404, with the subset
        raise ProblemError(
            "not-realisable", str(exc), status=404, subset=list(exc.subset), relation=exc.relation
        ) from None


@router.get(
    "/{signs}",
    response_model=OrbitStratum | Stratum,
    summary="A stratum by its sign vector",
    description=(
        "The stratum with these signs: its integer witness configuration (re-checkable with exact "
        "arithmetic), degree in the adjacency graph, Hamming distance from sigma*, whether it is "
        "internal, and the label of its state of every kind.\n\n"
        "A malformed string (other characters, or a length that is no C(n,3)) is 422; a well-formed "
        "vector that no configuration has is 404 naming the 4 or 5 points (`subset`) that make it "
        "impossible; an n the store does not hold is 404.\n\n"
        "n = 8 (a store built with `clothstrata build --n-max 8`) is held by its S_n orbits: the "
        "answer adds `orbit` (its lowest member, the relabelling to it, the stabiliser's order and "
        "the orbit's size); the witness is the orbit's, relabelled; `states` has the S_n-state and the cyclic state."
    ),
    responses=responses(
        404, 422, 503,
        notes={
            404: "Also `not-realisable`: a well-formed sign vector no configuration has (`subset`, `relation`)",
            422: "A malformed sign vector (other characters, or a length that is no C(n,3)) is `invalid-signs`",
        },
    ),
)
def get_stratum(svc: ServiceDep, signs: SignsPath):
    body = _lookup(svc.stratum, signs)
    return reply(OrbitStratum if "orbit" in body else Stratum, body)


@router.get(
    "/{signs}/neighbors",
    response_model=Neighbors,
    summary="The strata adjacent to a stratum",
    description=(
        "Every stratum reached by crossing one wall, ascending by sign vector: the crossed triple "
        "(i, j, k), the alignment `i-j-k` of appendix A (on the wall p_j lies between p_i and p_k), "
        "and the wall witness: an integer configuration with exactly that triple collinear and "
        "every other sign as in both strata. Errors as for the stratum."
    ),
    responses=responses(
        404, 422, 503,
        notes={
            404: "Also `not-realisable`: a well-formed sign vector no configuration has (`subset`, `relation`)",
            422: "A malformed sign vector (other characters, or a length that is no C(n,3)) is `invalid-signs`",
        },
    ),
)
def get_neighbors(svc: ServiceDep, signs: SignsPath):
    return reply(Neighbors, _lookup(svc.neighbors, signs))
