"""Request-validation errors as problems that say how to fix the request.

Every route inherits this formatting (it is the app's ``RequestValidationError`` handler):

- an unknown field names the closest known one (``pts`` -> "did you mean `points`?"), or lists
  the fields of that object when nothing is close;
- pydantic's generic messages are rewritten in terms of JSON (object, array, string);
- a body that is not sent as JSON (no or another ``Content-Type``) is a 415 that says to send
  ``application/json``; an empty body says so;
- errors of one kind repeated over rows (72 rows of 4 numbers) collapse into one entry with a
  ``count``, the first location standing for all of them.

The field-level messages themselves (a point is ``[x, y]``...) come from the field types in
:mod:`service.api.schemas.common`.
"""

from __future__ import annotations

import bisect
import difflib
import email.message
import json
import re
import types
import typing
from typing import Any, Iterable

from fastapi import Request
from fastapi.concurrency import run_in_threadpool
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from pydantic import BaseModel

from .problems import ProblemError, problem_response
from .schemas.common import POINT_SHAPE, XYZW_HINT

__all__ = ["validation_problem", "reject_duplicates", "duplicate_key", "describe", "closest", "MAX_ERRORS", "JSON_HINT"]

MAX_ERRORS = 20
JSON_HINT = "send a JSON object with the header `Content-Type: application/json`"


def describe(value: Any) -> str:
    """What a JSON value is, in words: ``an object``, ``an array``, ``a string``..."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, (int, float)):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, (list, tuple)):
        return "an array"
    if isinstance(value, dict):
        return "an object"
    return type(value).__name__


def closest(word: str, names: Iterable[str]) -> str | None:
    """The known name nearest to ``word`` (difflib), if any is close enough; a name that differs
    only in case (``Points``, ``Up``) first."""
    names = sorted(names)
    same = [n for n in names if n.lower() == word.lower()]
    if same:
        return same[0]
    matches = difflib.get_close_matches(word, names, n=1, cutoff=0.6)
    if not matches and len(word) >= 2:  # "conf" -> "configurations": a prefix is close too
        prefixed = sorted(n for n in names if n.startswith(word) or word.startswith(n))
        matches = prefixed[:1]
    return matches[0] if matches else None


def _alternatives(tp: Any) -> list[Any]:
    """The concrete types behind Annotated / Optional / Union."""
    origin = typing.get_origin(tp)
    if origin is typing.Annotated:
        return _alternatives(typing.get_args(tp)[0])
    if origin is typing.Union or origin is types.UnionType:
        return [u for a in typing.get_args(tp) for u in _alternatives(a)]
    return [tp]


def _is_model(tp: Any) -> bool:
    return isinstance(tp, type) and issubclass(tp, BaseModel)


def _model_field(model: type[BaseModel], key: str):
    for name, field in model.model_fields.items():
        if key in (name, field.alias):
            return field
    return None


def _names(model: type[BaseModel]) -> list[str]:
    return [field.alias or name for name, field in model.model_fields.items()]


def _fields_at(root: Any, path: Iterable[Any]) -> list[str]:
    """The field names of the object at ``path`` (a validation loc without ``body``) under the
    body type ``root``; loc elements that name no field (union tags) are skipped."""
    current = [root]
    for key in path:
        found = []
        for tp in current:
            for alt in _alternatives(tp):
                if isinstance(key, str) and _is_model(alt):
                    field = _model_field(alt, key)
                    if field is not None:
                        found.append(field.annotation)
                elif isinstance(key, int):
                    origin, args = typing.get_origin(alt), typing.get_args(alt)
                    if origin in (list, set, frozenset) and args:
                        found.append(args[0])
                    elif origin is tuple and args:
                        found.append(args[min(key, len(args) - 1)] if args[-1] is not Ellipsis else args[0])
                elif isinstance(key, str) and typing.get_origin(alt) is dict:
                    found.append(typing.get_args(alt)[1])
        if found:
            current = found
    names: list[str] = []
    for tp in current:
        for alt in _alternatives(tp):
            if _is_model(alt):
                names += [n for n in _names(alt) if n not in names]
    return names


def _body_type(request: Request, exc: RequestValidationError) -> Any:
    """The body's type: the route's body parameter, or ``exc.body_model`` for a route that
    parses its raw body itself."""
    if getattr(exc, "body_model", None) is not None:
        return exc.body_model
    route = request.scope.get("route")
    field = getattr(route, "body_field", None)
    if field is None:
        return None
    info = getattr(field, "field_info", None)
    return getattr(info, "annotation", None) or getattr(field, "type_", None)


# pydantic's own wording per error type: only these are rewritten (a route's own message stays)
_DEFAULT_MSG = {
    "extra_forbidden": "Extra inputs are not permitted",
    "missing": "Field required",
    "model_attributes_type": "Input should be a valid dictionary or object to extract fields from",
    "dict_type": "Input should be a valid dictionary",
    "model_type": "Input should be a valid dictionary or instance of",
    "list_type": "Input should be a valid list",
    "tuple_type": "Input should be a valid tuple",
    "string_type": "Input should be a valid string",
    "too_short": "List should have at least",
    "too_long": "List should have at most",
}
_ROWS = ("points", "vertices")


def _message(err: dict, body_type: Any) -> str:
    """The message of one pydantic error, saying what to send instead."""
    kind, loc = err.get("type", ""), tuple(err.get("loc", ()))
    got = f"; got {describe(err['input'])}" if "input" in err else ""
    ctx = err.get("ctx") or {}
    msg = str(err.get("msg", "")).removeprefix("Value error, ")
    if kind in _DEFAULT_MSG and not msg.startswith(_DEFAULT_MSG[kind]):
        return msg
    row = len(loc) >= 2 and isinstance(loc[-1], int) and loc[-2] in _ROWS
    if row and kind == "too_long" and ctx.get("max_length") == 3 and ctx.get("actual_length") == 4:
        return f"{POINT_SHAPE}; {XYZW_HINT}"
    if row and kind in ("list_type", "too_short", "too_long"):
        return f"{POINT_SHAPE}{got}"
    if kind == "extra_forbidden" and loc:
        names = _fields_at(body_type, loc[1:-1]) if loc[0] == "body" else []
        key = str(loc[-1])
        guess = closest(key, names)
        if guess is not None:
            return f"unknown field `{key}`; did you mean `{guess}`?"
        if names:
            return f"unknown field `{key}`; the fields here are " + ", ".join(f"`{n}`" for n in names)
        return f"unknown field `{key}`"
    if kind == "missing":
        if loc == ("body",):
            return f"the request has no body; {JSON_HINT}"
        if len(loc) >= 2 and loc[0] in ("query", "header", "cookie"):
            return f"the {loc[0]} parameter `{loc[-1]}` is required"
        return f"`{loc[-1]}` is required" if loc else "required"
    if kind in ("model_attributes_type", "dict_type", "model_type"):
        return f"expected a JSON object{got}"
    if kind in ("list_type", "tuple_type"):
        return f"expected a JSON array{got}"
    if kind == "string_type":
        return f"expected a string{got}"
    if kind == "too_short" and "min_length" in ctx:
        return f"expected at least {ctx['min_length']} items; got {ctx.get('actual_length', '?')}"
    if kind == "too_long" and "max_length" in ctx:
        return f"expected at most {ctx['max_length']} items; got {ctx.get('actual_length', '?')}"
    return msg


_PYTHON_TAGS = {"str", "int", "float", "bool", "bytes", "none", "list", "dict", "tuple", "set"}


def _is_tag(x: Any) -> bool:
    """A loc element naming a union member (``list[float]``, ``function-after[...]``, ``Model``),
    not a field: our fields are lowercase identifiers."""
    return isinstance(x, str) and (any(c in x for c in "[]()") or x[:1].isupper() or x in _PYTHON_TAGS)


def _one_branch(errors: list[dict]) -> list[dict]:
    """For a value that matched no member of a union, pydantic reports every member's errors
    under a tag in ``loc``. Keep the member with the fewest errors (the one the client most
    likely meant; the first on a tie) and drop the tags."""
    for _ in range(8):  # nested unions: one level per pass
        tagged = []
        for i, e in enumerate(errors):
            # the key of an unknown field is never a tag, even capitalised (`Points`)
            last = len(e["loc"]) - (e.get("type") == "extra_forbidden")
            t = next((j for j, x in enumerate(e["loc"][:last]) if j > 0 and _is_tag(x)), None) if e["loc"][:1] == ["body"] else None
            if t is not None:
                tagged.append((i, tuple(e["loc"][:t]), e["loc"][t]))
        if not tagged:
            return errors
        branches: dict[tuple, dict[str, int]] = {}
        for _i, prefix, tag in tagged:
            counts = branches.setdefault(prefix, {})
            counts[tag] = counts.get(tag, 0) + 1
        keep = {prefix: min(counts, key=counts.get) for prefix, counts in branches.items()}
        drop, out = set(), []
        for i, prefix, tag in tagged:
            if keep[prefix] != tag:
                drop.add(i)
        tags = {i: len(prefix) for i, prefix, _tag in tagged}
        for i, e in enumerate(errors):
            if i in drop:
                continue
            if i in tags:
                e = {**e, "loc": [*e["loc"][: tags[i]], *e["loc"][tags[i] + 1 :]]}
            out.append(e)
        errors = out
    return errors


def _pattern(loc: tuple) -> tuple:
    return tuple("*" if isinstance(x, int) else x for x in loc)


def _collapse(errors: list[dict]) -> list[dict]:
    """Errors of one type and message at locations differing only in indices: one entry,
    the first location standing for all, ``count`` saying how many."""
    groups: dict[tuple, dict] = {}
    for e in errors:
        key = (_pattern(tuple(e["loc"])), e["type"], e["msg"])
        if key in groups:
            groups[key]["count"] = groups[key].get("count", 1) + 1
        else:
            groups[key] = dict(e)
    return list(groups.values())


def _is_json(content_type: str | None) -> bool:
    if not content_type:
        return False
    m = email.message.Message()
    m["content-type"] = content_type
    sub = m.get_content_subtype()
    return m.get_content_maintype() == "application" and (sub == "json" or sub.endswith("+json"))


def validation_problem(request: Request, exc: RequestValidationError) -> JSONResponse:
    """The problem answering a request that failed validation."""
    raw = list(exc.errors())
    if any(e.get("type") == "json_invalid" for e in raw):
        e = next(e for e in raw if e.get("type") == "json_invalid")
        pos = e.get("loc", (None, None))[-1]
        reason = (e.get("ctx") or {}).get("error", "JSON decode error")
        where = f" at character {pos}" if isinstance(pos, int) else ""
        return problem_response(
            request,
            "malformed-json",
            f"the body is not valid JSON: {reason}{where}",
            errors=[{"loc": [str(x) if not isinstance(x, (str, int)) else x for x in e.get("loc", ())],
                     "msg": reason, "type": "json_invalid"}],
        )
    content_type = request.headers.get("content-type")
    if any(tuple(e.get("loc", ())) == ("body",) and isinstance(e.get("input"), (bytes, bytearray)) for e in raw) and not _is_json(
        content_type
    ):
        got = f"got `{content_type}`" if content_type else "the request has no Content-Type"
        return problem_response(request, "unsupported-media-type", f"the body must be JSON: {JSON_HINT} ({got})")
    body_type = _body_type(request, exc)
    plain = _one_branch([{**e, "loc": [x if isinstance(x, (str, int)) else str(x) for x in e.get("loc", ())]} for e in raw])
    # `corner` for `corners`: the "unknown field, did you mean" says it all, drop "corners is required"
    covered = set()
    for e in plain:
        if e.get("type") == "extra_forbidden" and e["loc"][:1] == ["body"]:
            guess = closest(str(e["loc"][-1]), _fields_at(body_type, e["loc"][1:-1]))
            if guess is not None:
                covered.add((*e["loc"][:-1], guess))
    plain = [e for e in plain if not (e.get("type") == "missing" and tuple(e["loc"]) in covered)]
    errors = _collapse(
        [{"loc": e["loc"], "msg": _message(e, body_type), "type": str(e.get("type", ""))} for e in plain]
    )
    first = errors[0] if errors else {"loc": [], "msg": "invalid request"}
    where = ".".join(str(x) for x in first["loc"])
    notes = []
    if first.get("count", 1) > 1:
        notes.append(f"{first['count']} rows alike, the first shown")
    if len(errors) > 1:
        notes.append(f"and {len(errors) - 1} more error{'s' if len(errors) > 2 else ''}")
    detail = f"{where}: {first['msg']}" + (f" ({'; '.join(notes)})" if notes else "")
    extra = {"errors": errors[:MAX_ERRORS]}
    if len(errors) > MAX_ERRORS:
        extra["errors_omitted"] = len(errors) - MAX_ERRORS
    return problem_response(request, "invalid-request", detail, **extra)


# --- duplicated keys and repeated query parameters ------------------------------------------

# a JSON string, with the colon after it when it is a key. Scanning starts at a quote (a literal
# prefix: the regex engine skips numbers and arrays in C), and a string is consumed whole, so
# quotes, braces and colons inside it are not seen.
_STRING = re.compile(rb'"((?:[^"\\]|\\.)*)"(\s*:)?')
_OFF_LOOP_BYTES = 256 * 1024


def _find_all(body: bytes, byte: bytes) -> list[int]:
    out, i = [], body.find(byte)
    while i != -1:
        out.append(i)
        i = body.find(byte, i + 1)
    return out


def _key(raw: bytes) -> str:
    return json.loads(b'"' + raw + b'"') if b"\\" in raw else raw.decode("utf-8", "replace")


def duplicate_key(body: bytes) -> str | None:
    """The first key that appears twice in one object of the JSON text ``body``, or None.

    Keys of sibling objects (the meshes of a distance request) do not collide; escaped keys are
    decoded. When no key repeats anywhere (or there is one object) no structure is needed;
    otherwise the braces outside strings give each key its object. Invalid JSON gives None
    (the parser reports it).
    """
    strings = [(m.start(), m.end(), _key(m.group(1)) if m.group(2) else None) for m in _STRING.finditer(body)]
    keys = [k for _s, _e, k in strings if k is not None]
    if len(keys) == len(set(keys)):
        return None
    opens = _find_all(body, b"{")
    if len(opens) <= 1:
        seen: set[str] = set()
        for k in keys:
            if k in seen:
                return k
            seen.add(k)
        return None
    starts = [s for s, _e, _k in strings]
    events = [(s, k) for s, _e, k in strings if k is not None]
    for byte, found in ((b"{", opens), (b"}", _find_all(body, b"}"))):
        for pos in found:
            i = bisect.bisect_right(starts, pos) - 1
            if i < 0 or strings[i][1] <= pos:  # not inside a string
                events.append((pos, byte))
    events.sort(key=lambda e: e[0])
    stack: list[set[str]] = []
    for _pos, what in events:
        if what == b"{":
            stack.append(set())
        elif what == b"}":
            if not stack:
                return None
            stack.pop()
        elif stack:
            if what in stack[-1]:
                return what
            stack[-1].add(what)
    return None


def _list_like(field) -> bool:
    tp = getattr(getattr(field, "field_info", None), "annotation", None)
    return any(typing.get_origin(a) in (list, set, frozenset, tuple) for a in _alternatives(tp))


_single_params: dict[int, frozenset] = {}


def _single_query_params(route) -> frozenset:
    """The names of the query parameters a route reads as one value (a list may repeat)."""
    key = id(route)
    if key not in _single_params:
        names, stack = set(), [getattr(route, "dependant", None)]
        while stack:
            dep = stack.pop()
            if dep is None:
                continue
            names |= {f.alias for f in dep.query_params if not _list_like(f)}
            stack.extend(dep.dependencies)
        _single_params[key] = frozenset(names)
    return _single_params[key]


async def reject_duplicates(request: Request) -> None:
    """An app-wide dependency: a query parameter given twice (``?n=4&n=6``) or a key repeated in
    one JSON object of the body is a 422 ``duplicate-key`` naming it, instead of the last value
    silently winning. Large bodies are checked off the event loop."""
    query = request.query_params
    if len(query) != len(query.multi_items()):
        single = _single_query_params(request.scope.get("route"))
        for name in query:
            values = query.getlist(name)
            if len(values) > 1 and name in single:
                shown = "&".join(f"{name}={v}" for v in values)
                raise ProblemError(
                    "duplicate-key",
                    f"the query parameter `{name}` is given {len(values)} times (?{shown}): give it once",
                    key=name,
                    **{"in": "query"},
                )
    if request.method not in ("POST", "PUT", "PATCH") or not _is_json(request.headers.get("content-type")):
        return
    body = await request.body()
    if not body:
        return
    key = await run_in_threadpool(duplicate_key, body) if len(body) > _OFF_LOOP_BYTES else duplicate_key(body)
    if key is not None:
        raise ProblemError(
            "duplicate-key",
            f"the key `{key}` appears twice in one object of the body: give each key once",
            key=key,
            **{"in": "body"},
        )
