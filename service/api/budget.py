"""The work budget of one request, checked after its JSON is parsed and before anything else.

A route's cost is read off the raw JSON (list lengths only: no validation yet, nothing built):

- classify: the orientation signs it computes, ``C(n,3)`` per configuration, and for an n the
  store does not hold (7 <= n <= 8) the S_n label's relabellings, ``n! * C(n,3)`` per
  configuration (noise samples have their own limit, ``max_samples``);
- trajectories: ``C(n,3)`` signs per frame.

Mesh routes are bounded by their vertex limit (checked while the body streams) and by the
operations' own subset budget (exact up to a budget, sampled beyond it).

Beyond ``Settings.max_signs`` or ``max_label_work`` the answer is 413
``payload-too-large`` with ``limit`` and ``cost``, before the body is validated, so that an
oversized request costs one JSON parse (off the event loop for large bodies; a body grossly
beyond the budget is refused while it streams, see :mod:`service.api.offload`). The budget also
bounds the answer: a classify answer carries one character per sign.

Installed as a router dependency (``create_app``): FastAPI has already parsed the JSON body for
the route, and ``Request.json()`` returns that same parsed value.
"""

from __future__ import annotations

from math import comb, factorial
from typing import Any, Callable

from fastapi import Request

from .problems import ProblemError

__all__ = ["check_budget", "over_budget", "COSTS", "classify_cost", "trajectory_cost"]


def _points_count(value: Any) -> int:
    return len(value) if isinstance(value, list) else 0


def classify_cost(body: dict, stored: set[int]) -> dict[str, int]:
    """``{"signs": ..., "label_work": ...}`` of a classify body (raw JSON)."""
    configs = body.get("configurations")
    if isinstance(configs, list):
        sizes = [_points_count(c) for c in configs]
    else:
        sizes = [_points_count(body.get("points"))]
    signs = sum(comb(n, 3) for n in sizes)
    label = sum(factorial(n) * comb(n, 3) for n in sizes if 7 <= n <= 8 and n not in stored)
    return {"signs": signs, "label_work": label}


def trajectory_cost(body: dict, stored: set[int]) -> dict[str, int]:
    frames = body.get("frames")
    if not isinstance(frames, list):
        return {}
    return {"signs": sum(comb(_points_count(f), 3) for f in frames)}


#: the cost function of each budgeted route (path -> cost of its raw JSON body)
COSTS: dict[str, Callable[[dict, set[int]], dict[str, int]]] = {
    "/v1/classify": classify_cost,
    "/v1/trajectories/label": trajectory_cost,
}

_WHAT = {
    "signs": ("max_signs", "orientation signs (C(n,3) per configuration or frame)"),
    "label_work": ("max_label_work", "S_n relabellings for an n the store does not hold (n!*C(n,3) per configuration)"),
}


def over_budget(path: str, body: Any, stored: set[int], settings) -> ProblemError | None:
    """The 413 problem when the raw JSON ``body`` of a budgeted route costs more than
    ``settings`` allow, else None (also for a route without a budget or a body that is no object)."""
    cost_of = COSTS.get(path)
    if cost_of is None or not isinstance(body, dict):
        return None
    for key, cost in cost_of(body, stored).items():
        field, words = _WHAT[key]
        limit = getattr(settings, field)
        if cost > limit:
            return ProblemError(
                "payload-too-large",
                f"this request needs {cost:,} {words}; the limit is {limit:,} (CLOTHSTRATA_{field.upper()}): "
                "split it into smaller requests",
                limit=limit,
                cost=cost,
                budget=key,
            )
    return None


async def check_budget(request: Request) -> None:
    """413 when the parsed body of a budgeted route costs more than the settings allow."""
    path = request.scope.get("path", "")
    if path not in COSTS or request.method != "POST":
        return
    ctype = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if not (ctype == "application/json" or ctype.endswith("+json")):
        return  # FastAPI did not parse it as JSON: the route's own validation answers
    try:
        body = await request.json()  # parsed already by FastAPI for the route: cached, no second parse
    except ValueError:
        return  # not JSON: the route's own validation answers
    service = request.app.state.store.service
    stored = set(service.n_values) if service is not None else set()
    problem = over_budget(path, body, stored, request.app.state.settings)
    if problem is not None:
        raise problem
