"""One router per concern; each route is thin over :class:`service.ops.Service`.

Routes doing CPU work are plain ``def`` (FastAPI runs them in its thread pool) and answer with
:func:`reply`: the result is validated against the route's response model and serialised to
JSON in that same thread. Returning a plain dict instead would make FastAPI validate it in a
second trip through the thread pool, which on a 2-core machine costs about as much as the work.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any, Callable
from weakref import WeakKeyDictionary

from fastapi.responses import Response
from pydantic import TypeAdapter

__all__ = ["reply", "reply_once"]


@lru_cache(maxsize=None)
def _adapter(model: Any) -> TypeAdapter:
    return TypeAdapter(model)


def reply(model: Any, data: Any) -> Response:
    """``data`` checked against ``model`` (the route's ``response_model``), as a JSON response."""
    adapter = _adapter(model)
    return Response(adapter.dump_json(adapter.validate_python(data), by_alias=True), media_type="application/json")


_ONCE: WeakKeyDictionary = WeakKeyDictionary()


def reply_once(svc: Any, key: Any, model: Any, make: Callable[[], Any]) -> Response:
    """:func:`reply` for an answer that never changes for a loaded service (a state graph):
    validated and serialised on the first call, the bytes reused after."""
    cache = _ONCE.setdefault(svc, {})
    body = cache.get((model, key))
    if body is None:
        adapter = _adapter(model)
        body = cache[(model, key)] = adapter.dump_json(adapter.validate_python(make()), by_alias=True)
    return Response(body, media_type="application/json")
