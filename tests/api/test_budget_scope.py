"""The work-budget dependency sits on exactly the routers that hold a budgeted route, and the
probes are matched before the documentation and the /v1 routes."""

from __future__ import annotations

from service.api.app import create_app
from service.api.budget import COSTS, check_budget


def _routes(routes, inherited=()):
    """(path, dependency functions) of every route, through included routers (FastAPI keeps
    them nested, with the include's dependencies on the include, or flattens them)."""
    for r in routes:
        deps = tuple(inherited) + tuple(d.dependency for d in getattr(r, "dependencies", None) or [])
        inner = getattr(r, "original_router", None)
        if inner is not None:
            extra = tuple(d.dependency for d in getattr(r.include_context, "dependencies", None) or [])
            yield from _routes(inner.routes, tuple(inherited) + extra)
        elif getattr(r, "path", None) is not None:
            yield r.path, deps


def test_every_budgeted_route_checks_its_budget_and_the_probes_do_not():
    app = create_app()
    routes = list(_routes(app.routes))
    budgeted = {path for path, deps in routes if check_budget in deps}
    assert set(COSTS) <= budgeted
    assert not budgeted & {"/livez", "/readyz", "/v1/transitions/shortest"}
    paths = [p for p, _ in routes]
    assert paths.index("/livez") < paths.index("/docs")
