"""One router per concern; each route is thin over :class:`service.ops.Service`.

Routes doing CPU work are plain ``def`` (FastAPI runs them in its thread pool) and answer with
:func:`reply`: the result is validated against the route's response model and serialised to
JSON in that same thread. Returning a plain dict instead would make FastAPI validate it in a
second trip through the thread pool, which on a 2-core machine costs about as much as the work.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

from fastapi.responses import Response
from pydantic import TypeAdapter

__all__ = ["reply"]


@lru_cache(maxsize=None)
def _adapter(model: Any) -> TypeAdapter:
    return TypeAdapter(model)


def reply(model: Any, data: Any) -> Response:
    """``data`` checked against ``model`` (the route's ``response_model``), as a JSON response."""
    adapter = _adapter(model)
    return Response(adapter.dump_json(adapter.validate_python(data), by_alias=True), media_type="application/json")
