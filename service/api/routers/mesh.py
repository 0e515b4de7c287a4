"""POST /v1/mesh/distribution and /v1/mesh/distance (section 4, Figs 11-13).

Mesh bodies are large (a 200k-vertex mesh is about 12 MB of JSON), so these routes read the raw
body and parse it with pydantic's core straight from bytes (``model_validate_json``), which is
about twice as fast as FastAPI's ``json.loads`` followed by validation of Python objects, and
turn the vertices into one numpy array. ``/v1/mesh/distribution`` also takes the vertices as
binary: ``application/octet-stream`` (little-endian float64 or float32 rows, with an
``X-Shape: N,3`` header) or ``application/x-npy`` (a ``.npy`` file), the other fields then coming
as query parameters. The work runs off the event loop: in the request's own
:class:`~service.api.offload.WorkPool` worker (with its deadline and cancellation), where
:class:`~service.api.offload.BodyGate` has put it, without a second hop to another thread.
"""

from __future__ import annotations

import io
from typing import Any

import numpy as np
from fastapi import APIRouter, Request
from fastapi.exceptions import RequestValidationError
from pydantic import BaseModel, ValidationError
from starlette.concurrency import run_in_threadpool

from ...ops.deadline import current_token
from ..deps import ServiceDep
from ..examples import MESH, MESH_DISTANCE
from ..problems import ProblemError, responses
from ..validation import JSON_HINT, _is_json, closest
from ..schemas import MeshDistance, MeshDistanceRequest, MeshDistribution, MeshRequest
from ..schemas.mesh import MeshParams
from ..vertices import split_vertices
from . import reply

__all__ = ["router", "run_work", "particle_layout_hint", "parse_json", "parse_mesh_json", "vertex_array", "binary_vertices", "query_params"]

router = APIRouter(prefix="/v1/mesh", tags=["mesh"])

_BINARY = ("application/octet-stream", "application/x-npy")


async def run_work(fn, *args):
    """``fn(*args)`` off the event loop: right here when the request already runs in a WorkPool
    worker (a thread and event loop of its own; the deadline token is set), else in the thread
    pool (an app mounted without :class:`~service.api.offload.BodyGate`)."""
    if current_token() is not None:
        return fn(*args)
    return await run_in_threadpool(fn, *args)


def _invalid(loc: tuple, msg: str, kind: str = "value_error", where: str = "body") -> RequestValidationError:
    return RequestValidationError([{"loc": (where, *loc), "msg": msg, "type": kind}])


def parse_json(model: type[BaseModel], body: bytes) -> Any:
    """``model`` from raw JSON bytes; errors as FastAPI's (so they become the same 422/400)."""
    try:
        return model.model_validate_json(body or b"null")
    except ValidationError as exc:
        errors = [{**e, "loc": ("body", *e["loc"])} for e in exc.errors(include_url=False, include_input=False)]
        error = RequestValidationError(errors)
        error.body_model = model  # names the fields for "did you mean" (service.api.validation)
        raise error from None


def vertex_array(vertices: list | np.ndarray, dim: int | None, loc: tuple = ("vertices",)) -> np.ndarray:
    """(N, d) float64 from the nested or flat list of a body (or its array: (N, d) or flat (K,))."""
    flat = vertices.ndim == 1 if isinstance(vertices, np.ndarray) else bool(vertices) and not isinstance(vertices[0], list)
    if flat:
        if dim is None:
            raise _invalid(loc, "a flat vertices list needs `dim` (2 or 3): the length of each row")
        if len(vertices) % dim:
            raise _invalid(loc, f"a flat vertices list of {len(vertices)} numbers is not a multiple of dim={dim}")
        return np.asarray(vertices, dtype=np.float64).reshape(-1, dim)
    try:
        v = np.asarray(vertices, dtype=np.float64)
    except ValueError:
        raise _invalid(loc, "every vertex must have the same number of coordinates (2, 3, or 4 with row_format xyzw)") from None
    if dim is not None and v.ndim == 2 and v.shape[1] != dim:
        raise _invalid(loc, f"rows have {v.shape[1]} coordinates but dim={dim}")
    return v.reshape(0, 3) if v.size == 0 else v


def parse_mesh_json(body: bytes, model: type[BaseModel] = MeshRequest) -> tuple[Any, np.ndarray]:
    """``model`` (a body with ``vertices`` and ``dim``) from JSON bytes, and its vertices (N, d):
    read straight into numpy (:func:`service.api.vertices.split_vertices`) when the body allows,
    else the whole body parsed the ordinary way, with the ordinary errors."""
    fast = split_vertices(body)
    if fast is not None:
        rest, values = fast
        try:
            req = model.model_validate_json(rest)
        except ValidationError:
            pass  # parse it whole below, so that the errors are those of the body as sent
        else:
            return req, vertex_array(values, req.dim)
    req = parse_json(model, body)
    return req, vertex_array(req.vertices, req.dim)


def binary_vertices(body: bytes, media_type: str, headers) -> np.ndarray:
    """Vertices of an ``application/octet-stream`` (with ``X-Shape``) or ``application/x-npy`` body."""
    if media_type == "application/x-npy":
        try:
            v = np.load(io.BytesIO(body), allow_pickle=False)
        except Exception as exc:  # a truncated or foreign file: say so
            raise _invalid((), f"the body is not a readable .npy file: {exc}") from None
        if v.dtype.kind not in "iuf":
            raise _invalid((), f"a .npy body must hold numbers; got dtype {v.dtype}")
        return v
    shape = headers.get("x-shape")
    dtype = (headers.get("x-dtype") or "float64").lower()
    if dtype not in ("float64", "float32"):
        raise _invalid(("x-dtype",), "X-Dtype is float64 (default) or float32, little-endian", where="header")
    try:
        n, d = (int(x) for x in (shape or "").split(","))
    except ValueError:
        raise _invalid(("x-shape",), "an application/octet-stream body needs the header X-Shape: N,2 or N,3 (N,4 with row_format=xyzw)", where="header") from None
    size = np.dtype(dtype).itemsize
    if n < 0 or d not in (2, 3, 4) or len(body) != n * d * size:
        raise _invalid(
            ("x-shape",), f"X-Shape {shape} with {dtype} needs {max(n, 0) * d * size} bytes (d = 2, 3 or 4); the body has {len(body)}",
            where="header",
        )
    return np.frombuffer(body, dtype="<f8" if dtype == "float64" else "<f4").reshape(n, d).astype(np.float64)


def query_params(request: Request, model: type[BaseModel] = MeshParams, extra: tuple[str, ...] = ("corners",)) -> dict:
    """The body fields of ``model`` given as query parameters (binary bodies, file uploads)."""
    raw = dict(request.query_params)
    raw.pop("format", None)
    out: dict[str, Any] = {}
    for name in extra:
        if name in raw:
            out[name] = raw.pop(name)
    values: dict[str, Any] = {}
    for name, value in raw.items():
        field = model.model_fields.get(name)
        if field is None:
            raise _unknown(name, [*model.model_fields, *extra, "format"], "query", "parameter")
        values[name] = _coerce(name, value)
    try:
        params = model.model_validate(values)
    except ValidationError as exc:
        raise RequestValidationError([{**e, "loc": ("query", *e["loc"])} for e in exc.errors(include_url=False, include_input=False)]) from None
    out.update(params.model_dump())
    return out


def _unknown(name: str, known, where: str, what: str) -> RequestValidationError:
    """An unknown query parameter or form field, with the closest known name."""
    guess = closest(name, known)
    hint = f"; did you mean `{guess}`?" if guess else "; the " + what + "s here are " + ", ".join(f"`{k}`" for k in known)
    return _invalid((name,), f"unknown {what} `{name}`{hint}", "extra_forbidden", where=where)


def _coerce(name: str, value: str) -> Any:
    if name in ("kind", "method", "up", "row_format"):
        return value
    try:
        if name == "normal":
            return [float(x) for x in value.split(",")]
        if name in ("m", "samples", "seed"):
            return int(value)
        return float(value)
    except ValueError:
        raise _invalid((name,), f"{name}={value!r} is not a number" if name != "normal" else "normal is a,b,c", where="query") from None


def parse_corners(text: str) -> list[int] | str:
    """``"0,36,628,592"`` -> [0, 36, 628, 592]; ``"auto"`` stays."""
    if text.strip() == "auto":
        return "auto"
    try:
        out = [int(x) for x in text.split(",")]
    except ValueError:
        raise _invalid(("corners",), "corners is 4 comma-separated vertex indices (0-based), e.g. corners=0,36,628,592", where="query") from None
    if len(out) != 4:
        raise _invalid(("corners",), f"corners needs 4 vertex indices; got {len(out)}", where="query")
    return out


def _schema(model: type[BaseModel]) -> dict:
    """The model's JSON schema with its ``$defs`` inlined (the body is declared by hand)."""
    s = model.model_json_schema()
    defs = s.pop("$defs", {})

    def inline(x):
        if isinstance(x, dict):
            ref = x.get("$ref", "")
            if ref.startswith("#/$defs/"):
                return inline(defs[ref.removeprefix("#/$defs/")])
            return {k: inline(v) for k, v in x.items()}
        if isinstance(x, list):
            return [inline(v) for v in x]
        return x

    return inline(s)


_QUERY_FIELDS = {
    "corners": {"type": "string", "description": 'c1,c2,c3,c4 (0-based) or "auto"; default: the corners an .npz names'},
    "kind": {"type": "string", "default": "sn"},
    "m": {"type": "integer", "default": 5},
    "tolerance": {"type": "number", "default": 1e-5},
    "normal": {"type": "string", "description": "a,b,c"},
    "up": {"type": "string", "enum": ["z", "y", "x", "-z", "-y", "-x"]},
    "row_format": {"type": "string", "enum": ["xy", "xyz", "xyzw"]},
    # no enum: the generated client would name it like the answer's `method` enum (exact, sampled) and skip the route
    "method": {"type": "string", "default": "auto", "description": "auto, exact or sampled"},
    "samples": {"type": "integer"},
    "seed": {"type": "integer", "default": 0},
}


def _query_parameters(names, when: str) -> list[dict]:
    """The body fields that come as query parameters with a binary body, declared as such (a
    client generated by openapi-python-client needs them to import: with several body types and
    no optional parameter its module names `Unset` without importing it)."""
    out = []
    for k in names:
        schema = {x: v for x, v in _QUERY_FIELDS[k].items() if x not in ("default", "description")}  # a generated
        default = f"; default {_QUERY_FIELDS[k]['default']}" if "default" in _QUERY_FIELDS[k] else ""  # client sends defaults
        out.append({"name": k, "in": "query", "required": False, "schema": schema,
                    "description": f"{_QUERY_FIELDS[k].get('description', 'as in the JSON body')}{default} ({when})"})
    return out


_DISTRIBUTION_BODY = {
    "parameters": _query_parameters(
        ("corners", "kind", "m", "tolerance", "normal", "up", "row_format", "method", "samples", "seed"),
        "with an application/octet-stream or application/x-npy body only; a JSON body holds them itself"),
    "requestBody": {
        "required": True,
        "content": {
            "application/json": {"schema": _schema(MeshRequest), "examples": MESH},
            "application/octet-stream": {
                "schema": {"type": "string", "format": "binary"},
                "description": "little-endian float64 (or X-Dtype: float32) rows; header X-Shape: N,2 or N,3; "
                "the other fields as query parameters (corners=c1,c2,c3,c4)",
            },
            "application/x-npy": {
                "schema": {"type": "string", "format": "binary"},
                "description": "a .npy array (N, 2) or (N, 3); the other fields as query parameters",
            },
        },
    }
}
_DISTANCE_BODY = {
    "requestBody": {
        "required": True,
        "content": {"application/json": {"schema": _schema(MeshDistanceRequest), "examples": MESH_DISTANCE}},
    }
}


_FILE_TYPES = ("multipart/form-data", "model/obj", "model/ply", "model/stl", "model/gltf-binary", "application/x-npz")


def _json_only(media_type: str, content_type: str | None) -> None:
    """415 unless the body is JSON (or binary vertices): a form or a mesh file is told where it goes."""
    if media_type in _FILE_TYPES or media_type.startswith("model/"):
        raise ProblemError(
            "unsupported-media-type",
            f"this route takes JSON (or the vertices alone as application/octet-stream or application/x-npy); "
            f"a mesh file ({media_type}) goes to POST /v1/mesh/distribution/file, as a multipart `file` "
            "or as the raw file with its media type",
        )
    if not _is_json(content_type):
        got = f"got `{content_type}`" if content_type else "the request has no Content-Type"
        raise ProblemError("unsupported-media-type", f"the body must be JSON: {JSON_HINT} ({got})")


def _distribution(svc, body: bytes, media_type: str, headers, request: Request):
    if media_type not in _BINARY:
        _json_only(media_type, headers.get("content-type"))
    if media_type in _BINARY:
        vertices = binary_vertices(body, media_type, headers)
        params = query_params(request)
        if "corners" not in params:
            raise _invalid(("corners",), "field required: corners=c1,c2,c3,c4 (0-based)", "missing", where="query")
        corners = parse_corners(params.pop("corners"))
        hints = []
    else:
        for name in request.query_params:
            raise _invalid((name,), f"`{name}` as a query parameter is for binary bodies; a JSON body holds its fields "
                           f"itself: put `{name}` in the body", "extra_forbidden", where="query")
        req, vertices = parse_mesh_json(body)
        corners = req.corners
        params = req.model_dump(include=set(MeshParams.model_fields))
        params["faces"] = None if req.faces is None else np.asarray(req.faces, dtype=np.int64).reshape(-1, 3)
        hints = particle_layout_hint(vertices) if req.dim == 3 else []
    data = svc.mesh_distribution(vertices, corners, **params)
    data["warnings"] = hints + data["warnings"]
    return reply(MeshDistribution, data)


def particle_layout_hint(vertices: np.ndarray) -> list[str]:
    """A warning when ``dim: 3`` vertices look like PyFleX particles (SoftGym's
    ``pyflex.get_positions()``: x, y, z, inverse mass): read in fours, every 4th number takes
    at most two values >= 0 (the inverse masses; 0 for pinned particles). Read in threes they
    are other "vertices" and another answer, so the request is answered with the warning."""
    flat = vertices.ravel()
    if flat.size % 4 or flat.size < 16:
        return []
    w = flat[3::4]
    rows = flat.reshape(-1, 4)[:, :3]
    if np.unique(w).size > 2 or (w < 0).any() or np.ptp(rows, axis=0).min() == np.ptp(rows, axis=0).max() == 0:
        return []
    return [
        f"these {flat.size} numbers look like {flat.size // 4} SoftGym/PyFleX particles (x, y, z, inverse mass: "
        f"every 4th number is {', '.join(f'{x:g}' for x in np.unique(w))}), read here as {flat.size // 3} vertices "
        "of 3 numbers; send `\"dim\": 4, \"row_format\": \"xyzw\"` (and `\"up\": \"y\"` for SoftGym)"
    ]


@router.post(
    "/distribution",
    response_model=MeshDistribution,
    summary="Distribution of a mesh's vertices over states",
    description=(
        "With m = 5 each vertex that is not a corner forms a configuration with the 4 corners: "
        "the corners are p1..p4 in the order given, the vertex is p5. Its exact sign vector names "
        "a stratum of Conf_5(R^2) whose state (of `kind`) is the vertex's zone. Vertices on a wall "
        "(collinear with two corners) or within `tolerance` of one are listed in `on_wall` and not "
        "binned. `tolerance` is relative to the diagonal of the projected vertices' bounding box "
        "(default 1e-5: 7 um on a 0.6 m x 0.4 m cloth; 0 for exact signs only).\n\n"
        "`labels` lists every state of the kind in ascending order; `counts` and the normalised "
        "`histogram` follow it. 3D vertices are projected onto z = 0 seen from above, or onto the "
        "plane orthogonal to `normal`. Corner indices (0-based) must be distinct and in range.\n\n"
        "Bodies: JSON (vertices nested, or flat with `dim`), or the vertices alone as "
        "`application/octet-stream` (header `X-Shape: N,3`, float64 little-endian, or "
        "`X-Dtype: float32`) or `application/x-npy`, with the other fields as query parameters "
        "(`?corners=0,36,628,592&kind=sn`). Limit: vertices per request, see /v1/meta (413 beyond)."
    ),
    responses=responses(
        400, 413, 415, 422, 503,
        notes={
            413: "More vertices (or meshes) than allowed",
            422: "Also corner indices that repeat or are out of range, and a `kind` or `m` the store cannot answer (`invalid-input`)",
        },
    ),
    openapi_extra=_DISTRIBUTION_BODY,
)
async def mesh_distribution(request: Request, svc: ServiceDep):
    body = await request.body()
    media_type = request.headers.get("content-type", "").split(";")[0].strip().lower()
    return await run_work(_distribution, svc, body, media_type, request.headers, request)


def _distance(svc, body: bytes, content_type: str | None = "application/json"):
    _json_only((content_type or "").split(";")[0].strip().lower(), content_type)
    req = parse_json(MeshDistanceRequest, body)
    meshes = [
        {"vertices": vertex_array(m.vertices, m.dim, ("meshes", i, "vertices")), "corners": m.corners,
         "faces": None if m.faces is None else np.asarray(m.faces, dtype=np.int64).reshape(-1, 3)}
        for i, m in enumerate(req.meshes)
    ]
    params = req.model_dump(include=set(MeshParams.model_fields))
    return reply(MeshDistance, svc.mesh_distance(meshes, **params))


@router.post(
    "/distance",
    response_model=MeshDistance,
    summary="Distances between the distributions of several meshes",
    description=(
        "The normalised histogram of each mesh (as in /v1/mesh/distribution) and the Euclidean "
        "distance matrix between them (Fig 13). All meshes share `kind`, `m`, `normal` and "
        "`tolerance`; the vertex limit applies to all meshes together."
    ),
    responses=responses(
        400, 413, 415, 422, 503,
        notes={
            413: "More vertices (or meshes) than allowed",
            422: "Also corner indices that repeat or are out of range, and a `kind` or `m` the store cannot answer (`invalid-input`)",
        },
    ),
    openapi_extra=_DISTANCE_BODY,
)
async def mesh_distance(request: Request, svc: ServiceDep):
    body = await request.body()
    return await run_work(_distance, svc, body, request.headers.get("content-type"))


_FILE_FIELDS = {k: _QUERY_FIELDS[k] for k in ("corners", "kind", "m", "tolerance", "normal", "up", "row_format")}
_FILE_BODY = {
    "parameters": [
        *_query_parameters(("corners", "kind", "m", "tolerance", "normal", "up", "row_format", "method", "samples", "seed"),
                           "with the file as the raw body; a multipart form gives them as form fields"),
        {"name": "format", "in": "query", "required": False,
         "schema": {"type": "string", "enum": ["obj", "ply", "stl", "off", "glb", "npz", "npy"]},
         "description": "the file's format, when its media type does not say (application/octet-stream)"},
    ],
    "requestBody": {
        "required": True,
        "content": {
            "multipart/form-data": {
                "schema": {
                    "type": "object",
                    "required": ["file"],
                    "properties": {"file": {"type": "string", "format": "binary", "description": "OBJ, PLY, STL, OFF, GLB, NPZ or NPY (by suffix)"},
                                   **_FILE_FIELDS},
                }
            },
            **{mt: {"schema": {"type": "string", "format": "binary"}} for mt in ("model/obj", "model/ply", "model/stl", "model/gltf-binary", "application/x-npz")},
            "application/octet-stream": {
                "schema": {"type": "string", "format": "binary"},
                "description": "any supported file with ?format=obj|ply|stl|off|glb|npz|npy",
            },
        },
    }
}


def _file_distribution(svc, data: bytes, fmt: str, name: str, fields: dict):
    from ...io import read_mesh

    mesh = read_mesh(data, format=fmt, name=name, max_vertices=svc.limits.max_vertices)
    corners = fields.pop("corners", None)
    if isinstance(corners, str):
        text = corners.strip()
        corners = parse_corners(text.strip("[]")) if text != "auto" else "auto"
    return reply(MeshDistribution, svc.mesh_distribution(mesh, corners, **fields))


@router.post(
    "/distribution/file",
    response_model=MeshDistribution,
    summary="Distribution of a mesh file's vertices over states",
    description=(
        "As /v1/mesh/distribution, for a mesh file: multipart `file` (OBJ, PLY, STL, OFF, GLB, NPZ "
        "or NPY, told by its suffix) with the other fields as form fields, or the file as the raw "
        "body with its media type (`model/obj`, `model/ply`, `model/stl`, `model/gltf-binary`, "
        "`application/x-npz`, ...) or `?format=obj`, the other fields as query parameters. "
        '`corners` is `c1,c2,c3,c4`, `auto` (from the faces) or absent to take the corners an '
        "`.npz` names. Vertex indices are the file's own (nothing merged), except STL, whose "
        "triangle soup is merged by position."
    ),
    responses=responses(400, 413, 422, 503),
    openapi_extra=_FILE_BODY,
)
async def mesh_distribution_file(request: Request, svc: ServiceDep):
    from ...io import format_of

    media_type = request.headers.get("content-type", "").split(";")[0].strip().lower()
    if media_type == "multipart/form-data":
        from ..multipart import read_form

        form = await read_form(request, request.app.state.settings.max_body_bytes)
        upload = form.get("file")
        if upload is None or isinstance(upload, str):
            raise _invalid(("file",), "a multipart body needs a part named `file` holding the mesh file", "missing")
        data = await upload.read()
        name = upload.filename or ""
        fields = {k: v for k, v in form.multi_items() if k != "file"}
        for k in fields:
            if k not in MeshParams.model_fields and k not in ("corners", "format"):
                raise _unknown(k, ["file", "corners", "format", *MeshParams.model_fields], "body", "form field")
        fmt = fields.pop("format", None) or format_of(name, upload.content_type if upload.content_type != "application/octet-stream" else None)
        try:
            params = MeshParams.model_validate({k: _coerce(k, v) for k, v in fields.items() if k != "corners"})
        except ValidationError as exc:
            raise RequestValidationError([{**e, "loc": ("body", *e["loc"])} for e in exc.errors(include_url=False, include_input=False)]) from None
        values = params.model_dump()
        if "corners" in fields:
            values["corners"] = fields["corners"]
    else:
        data = await request.body()
        fmt = request.query_params.get("format") or format_of(None, media_type)
        name = f"<{fmt} body>"
        values = query_params(request)
    return await run_work(_file_distribution, svc, data, fmt, name, values)
