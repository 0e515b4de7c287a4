"""The OpenAPI document: operation ids, error responses, and the conventions every route inherits.

- **Operation ids** are the route function's name (``classify``, ``get_stratum``,
  ``mesh_distribution``): :func:`operation_id` is the app's ``generate_unique_id_function``, so
  a route added by any router gets a clean id (and a clean module name in generated clients)
  without doing anything. Name the function after what it does; ``operation_id=`` overrides.
- **Errors** are ``application/problem+json`` of the ``Problem`` schema; a route with a JSON
  body also documents 400 (malformed JSON), 415 (not sent as JSON) and 422.
"""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI
from fastapi.openapi.utils import get_openapi
from fastapi.routing import APIRoute

from .problems import PROBLEM_JSON, STATUS_TEXT, Problem

__all__ = ["operation_id", "openapi_schema", "BODY_ERRORS"]

PROBLEM_REF = {"$ref": "#/components/schemas/Problem"}

# documented on every operation that takes a JSON body (unless the route says more)
BODY_ERRORS = (400, 415, 422)


def operation_id(route: APIRoute) -> str:
    """The operation id of a route: its function's name (or the ``name=`` it was given)."""
    return route.name


def _unique_ids(schema: dict) -> None:
    """One route serving several methods (GET and HEAD) gets ``<id>_<method>`` for the others."""
    seen: set[str] = set()
    for item in schema.get("paths", {}).values():
        for method, op in item.items():
            oid = op.get("operationId")
            if oid is None:
                continue
            if oid in seen:
                op["operationId"] = f"{oid}_{method}"
            seen.add(op["operationId"])


def openapi_schema(app: FastAPI) -> dict[str, Any]:
    """The schema, with every error response as ``application/problem+json`` of ``Problem``."""
    if app.openapi_schema:
        return app.openapi_schema
    schema = get_openapi(
        title=app.title,
        version=app.version,
        description=app.description,
        routes=app.routes,
        tags=app.openapi_tags,
    )
    components = schema.setdefault("components", {}).setdefault("schemas", {})
    components["Problem"] = Problem.model_json_schema(ref_template="#/components/schemas/{model}")
    for path in schema.get("paths", {}).values():
        for op in path.values():
            responses = op.setdefault("responses", {})
            if "application/json" in op.get("requestBody", {}).get("content", {}):
                for status in BODY_ERRORS:
                    responses.setdefault(str(status), {"description": STATUS_TEXT[status]})
            for status, resp in responses.items():
                if status.isdigit() and int(status) >= 400:
                    resp["content"] = {PROBLEM_JSON: {"schema": PROBLEM_REF}}
                    if resp.get("description") == "Validation Error":
                        resp["description"] = STATUS_TEXT[422]
    _unique_ids(schema)
    for unused in ("HTTPValidationError", "ValidationError"):
        components.pop(unused, None)
    app.openapi_schema = schema
    return schema
