"""The work budget of one request, checked after its JSON is parsed and before anything else.

A route's cost is read off the raw JSON (list lengths only: no validation yet, nothing built):

- classify: the orientation signs it computes, ``C(n,3)`` per configuration (times the noise
  ``samples``), and for an n the store does not hold (7 <= n <= 8) the S_n label's relabellings,
  ``n! * C(n,3)`` per configuration;
- trajectories: ``C(n,3)`` signs per frame;
- mesh routes: the subsets of m points (the 4 corners and m - 4 other vertices), ``C(N-4, m-4)``
  per mesh, over all meshes of the request.

Beyond ``Settings.max_signs``, ``max_label_work`` or ``max_subsets`` the answer is 413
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

__all__ = ["check_budget", "COSTS", "classify_cost", "mesh_subsets"]


def _points_count(value: Any) -> int:
    return len(value) if isinstance(value, list) else 0


def classify_cost(body: dict, stored: set[int]) -> dict[str, int]:
    """``{"signs": ..., "label_work": ...}`` of a classify body (raw JSON)."""
    configs = body.get("configurations")
    if isinstance(configs, list):
        sizes = [_points_count(c) for c in configs]
    else:
        sizes = [_points_count(body.get("points"))]
    noise = body.get("noise")
    samples = noise.get("samples") if isinstance(noise, dict) else None
    repeat = 1 + (samples if isinstance(samples, int) and not isinstance(samples, bool) and samples > 0 else 0)
    signs = sum(comb(n, 3) for n in sizes) * repeat
    label = sum(factorial(n) * comb(n, 3) for n in sizes if 7 <= n <= 8 and n not in stored)
    return {"signs": signs, "label_work": label}


def trajectory_cost(body: dict, stored: set[int]) -> dict[str, int]:
    frames = body.get("frames")
    if not isinstance(frames, list):
        return {}
    return {"signs": sum(comb(_points_count(f), 3) for f in frames)}


def mesh_subsets(n_vertices: int, m: Any) -> int:
    """Subsets of m points of one mesh: the 4 corners and m - 4 of its other vertices."""
    if not isinstance(m, int) or isinstance(m, bool) or not 5 <= m <= 7:
        m = 5
    return comb(max(n_vertices - 4, 0), m - 4)


def mesh_cost(body: dict, stored: set[int]) -> dict[str, int]:
    meshes = body.get("meshes")
    if not isinstance(meshes, list):
        meshes = [body]
    m = body.get("m", 5)
    return {"subsets": sum(mesh_subsets(_points_count(x.get("vertices")), m) for x in meshes if isinstance(x, dict))}


#: the cost function of each budgeted route (path -> cost of its raw JSON body)
COSTS: dict[str, Callable[[dict, set[int]], dict[str, int]]] = {
    "/v1/classify": classify_cost,
    "/v1/trajectories/label": trajectory_cost,
    "/v1/mesh/distribution": mesh_cost,
    "/v1/mesh/distance": mesh_cost,
    "/v1/pictures/zones": mesh_cost,
    "/v1/pictures/distances": mesh_cost,
}

_WHAT = {
    "signs": ("max_signs", "orientation signs (C(n,3) per configuration or frame)"),
    "label_work": ("max_label_work", "S_n relabellings for an n the store does not hold (n!*C(n,3) per configuration)"),
    "subsets": ("max_subsets", "mesh subsets (C(N-4, m-4) per mesh)"),
}


async def check_budget(request: Request) -> None:
    """413 when the parsed body of a budgeted route costs more than the settings allow."""
    cost_of = COSTS.get(request.scope.get("path", ""))
    if cost_of is None or request.method != "POST":
        return
    ctype = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if not (ctype == "application/json" or ctype.endswith("+json")):
        return  # FastAPI did not parse it as JSON: the route's own validation answers
    try:
        body = await request.json()  # parsed already by FastAPI for the route: cached, no second parse
    except ValueError:
        return  # not JSON: the route's own validation answers
    if not isinstance(body, dict):
        return
    service = request.app.state.store.service
    stored = set(service.n_values) if service is not None else set()
    settings = request.app.state.settings
    for key, cost in cost_of(body, stored).items():
        field, words = _WHAT[key]
        limit = getattr(settings, field)
        if cost > limit:
            raise ProblemError(
                "payload-too-large",
                f"this request needs {cost:,} {words}; the limit is {limit:,} (CLOTHSTRATA_{field.upper()}): "
                "split it into smaller requests",
                limit=limit,
                cost=cost,
                budget=key,
            )
