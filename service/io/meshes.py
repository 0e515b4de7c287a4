"""Mesh files and arrays into :class:`MeshData` (vertices, faces, corners, rest layout).

Formats: OBJ, PLY, STL, OFF and GLB through **trimesh**; ``.npz`` (arrays ``vertices`` and
optionally ``faces``, ``corners``, ``rest_vertices``) and ``.npy`` (the vertices alone) through
numpy. In process a source may also be a path, a ``trimesh.Trimesh``, a mapping of arrays or an
(N, 2|3) array.

Vertex indices are the file's own: trimesh loads with ``process=False``, so nothing is merged or
reordered and an OBJ's indices match the ``.npz`` written beside it (trimesh does drop vertices
that no face uses, when there are faces). A file that stores
vertices per face corner (duplicated along texture seams) keeps its duplicates; its boundary
then has several loops and ``corners: "auto"`` says so. STL has no shared vertices at all
(a triangle soup), so its vertices are merged by exact position (first occurrence order).

Files are read under ``max_vertices`` (the caller's limit; :data:`DEFAULT_MAX_VERTICES` by
default): ``.npy`` and ``.npz`` headers are checked before any array is inflated
(:mod:`service.io.arrays`), PLY and OFF headers before trimesh believes their counts
(:mod:`service.io.declared`), a GLB's textures are not decoded and its instances are counted
before they are concatenated. Beyond the limit: :class:`~service.core.errors.PayloadTooLarge`.
"""

from __future__ import annotations

import io
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..core.errors import InvalidInput, PayloadTooLarge
from .arrays import read_npy, read_npz
from .declared import FACES_PER_VERTEX, check_declared

__all__ = ["MeshData", "FORMATS", "MEDIA_TYPES", "format_of", "read_mesh", "DEFAULT_MAX_VERTICES"]

#: the vertex limit of :func:`read_mesh` when the caller gives none
DEFAULT_MAX_VERTICES = 10_000_000
#: an .npz array besides the mesh's own is kept (in ``MeshData.extra``) up to this size; larger
#: ones are not inflated
EXTRA_BYTES = 1 << 20

#: formats read by trimesh, and by numpy
TRIMESH_FORMATS = ("obj", "ply", "stl", "off", "glb")
FORMATS = TRIMESH_FORMATS + ("npz", "npy")
#: media types of raw bodies -> format
MEDIA_TYPES = {
    "model/obj": "obj",
    "text/x-obj": "obj",
    "application/x-tgif": "obj",
    "model/ply": "ply",
    "application/ply": "ply",
    "model/stl": "stl",
    "application/sla": "stl",
    "model/x-off": "off",
    "application/x-off": "off",
    "model/gltf-binary": "glb",
    "application/x-npz": "npz",
    "application/x-npy": "npy",
}


@dataclass
class MeshData:
    """A mesh as arrays: ``vertices`` (N, 2|3) float64; ``faces`` (F, 3) int64 or None;
    ``corners`` (4,) int64 or None (when the file names them); ``rest_vertices`` or None."""

    vertices: np.ndarray
    faces: np.ndarray | None = None
    corners: np.ndarray | None = None
    rest_vertices: np.ndarray | None = None
    source: str = ""
    extra: dict = field(default_factory=dict)


def format_of(name: str | None = None, media_type: str | None = None) -> str:
    """The format of a file name's suffix, or of a media type; InvalidInput when unknown."""
    if name:
        suffix = Path(name).suffix.lower().lstrip(".")
        if suffix in FORMATS:
            return suffix
    if media_type:
        mt = media_type.split(";")[0].strip().lower()
        if mt in MEDIA_TYPES:
            return MEDIA_TYPES[mt]
    what = " and ".join(x for x in (name and f"file name {name!r}", media_type and f"media type {media_type!r}") if x)
    raise InvalidInput(
        f"unknown mesh format ({what or 'nothing to tell it by'}); formats: {', '.join(FORMATS)} "
        f"(by file suffix, or a media type: {', '.join(sorted(MEDIA_TYPES))})"
    )


def _arrays(data: Mapping[str, Any], source: str) -> MeshData:
    if "vertices" not in data:
        raise InvalidInput(f"{source}: an .npz mesh needs an array named 'vertices'; it has {', '.join(data) or 'none'}")

    def get(name, kind):
        if name not in data:
            return None
        a = np.asarray(data[name])
        if a.dtype.kind not in kind:
            raise InvalidInput(f"{source}: {name!r} must hold {'integers' if kind == 'iu' else 'numbers'}; got {a.dtype}")
        return a

    v = get("vertices", "iuf").astype(np.float64)
    faces = get("faces", "iu")
    corners = get("corners", "iu")
    rest = get("rest_vertices", "iuf")
    extra = {k: np.asarray(data[k]) for k in data if k not in ("vertices", "faces", "corners", "rest_vertices")}
    return MeshData(
        v,
        None if faces is None else faces.astype(np.int64),
        None if corners is None else corners.astype(np.int64).reshape(-1),
        None if rest is None else rest.astype(np.float64),
        source,
        extra,
    )


def _array_check(source: str, max_vertices: int):
    """check(name, shape, dtype) of an .npz/.npy member's header (see :mod:`service.io.arrays`)."""

    def check(name: str, shape: tuple, dtype: np.dtype) -> bool:
        size = int(np.prod(shape, dtype=object)) if shape else 1
        if name in ("vertices", "rest_vertices"):
            if dtype.kind not in "iuf":
                raise InvalidInput(f"{source}: {name!r} must hold numbers; got {dtype}")
            rows = shape[0] if shape else 1
            if rows > max_vertices:
                raise PayloadTooLarge(f"{source}: {name!r} has {rows:,} rows; a mesh has at most {max_vertices:,} vertices")
            if size > 4 * max(rows, 1):
                raise InvalidInput(f"{source}: {name!r} must be rows of 2, 3 or 4 numbers; got shape {list(shape)}")
            return True
        if name in ("faces", "corners"):
            if dtype.kind not in "iu":
                raise InvalidInput(f"{source}: {name!r} must hold integers; got {dtype}")
            most = 3 * FACES_PER_VERTEX * max_vertices if name == "faces" else 16
            if size > most:
                raise PayloadTooLarge(f"{source}: {name!r} has {size:,} entries; at most {most:,} are read")
            return True
        return size * dtype.itemsize <= EXTRA_BYTES  # another array: kept when small, else never inflated

    return check


def _max_bytes(max_vertices: int) -> int:
    """The most array bytes one .npz may inflate: vertices and rest layout (4 float64 a row),
    faces (int64), and the small extras."""
    return 8 * (2 * 4 + 3 * FACES_PER_VERTEX) * max_vertices + 16 * EXTRA_BYTES


def _instances(scene) -> int:
    """Vertices of a scene once every node's instance of its geometry is placed."""
    total = 0
    for node in scene.graph.nodes_geometry:
        _, name = scene.graph[node]
        g = scene.geometry.get(name)
        total += len(getattr(g, "vertices", ()))
    return total


def _from_trimesh(mesh, source: str, fmt: str | None = None, max_vertices: int = DEFAULT_MAX_VERTICES) -> MeshData:
    import trimesh

    if isinstance(mesh, trimesh.Scene):
        if not mesh.geometry:
            raise InvalidInput(f"{source}: the file holds no geometry")
        placed = _instances(mesh)
        if placed > max_vertices:
            raise PayloadTooLarge(
                f"{source}: the scene places {placed:,} vertices (its geometry instanced by its nodes); "
                f"a mesh has at most {max_vertices:,}"
            )
        mesh = mesh.to_mesh() if hasattr(mesh, "to_mesh") else mesh.dump(concatenate=True)
    if isinstance(mesh, trimesh.PointCloud):  # vertices without faces
        return MeshData(np.asarray(mesh.vertices, dtype=np.float64), None, None, None, source)
    if not isinstance(mesh, trimesh.Trimesh):
        raise InvalidInput(f"{source}: holds no triangle mesh (found {type(mesh).__name__})")
    v = np.asarray(mesh.vertices, dtype=np.float64)
    f = np.asarray(mesh.faces, dtype=np.int64)
    if fmt == "stl" and f.size:
        v, inverse = _merge_exact(v)
        f = inverse[f]
    return MeshData(v, f if f.size else None, None, None, source)


def _merge_exact(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Identical positions merged, in order of first occurrence; (vertices, old -> new)."""
    _, first, inverse = np.unique(v, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first)
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)
    return v[first[order]], rank[inverse.reshape(-1)]


def read_mesh(source, format: str | None = None, name: str | None = None, max_vertices: int | None = None) -> MeshData:
    """A :class:`MeshData` from a path, bytes or a file object (with ``format`` or ``name``),
    a ``trimesh.Trimesh``, a mapping of arrays, an (N, 2|3) array, or a MeshData.

    Files declaring more than ``max_vertices`` vertices (default :data:`DEFAULT_MAX_VERTICES`)
    are refused (:class:`~service.core.errors.PayloadTooLarge`) before they are inflated."""
    limit = DEFAULT_MAX_VERTICES if max_vertices is None else int(max_vertices)
    if isinstance(source, MeshData):
        return source
    if isinstance(source, (str, Path)):
        path = Path(source)
        if not path.is_file():
            raise InvalidInput(f"no such mesh file: {path}")
        fmt = format or format_of(path.name)
        return _read_bytes(path.read_bytes(), fmt, str(path), limit)
    if isinstance(source, (bytes, bytearray, memoryview)):
        fmt = format or format_of(name)
        return _read_bytes(bytes(source), fmt, name or f"<{fmt} body>", limit)
    if hasattr(source, "read"):
        fmt = format or format_of(name or getattr(source, "name", None))
        return _read_bytes(source.read(), fmt, name or getattr(source, "name", f"<{fmt} file>"), limit)
    if isinstance(source, Mapping) or type(source).__name__ == "NpzFile":
        return _arrays(source, name or "<arrays>")
    if type(source).__module__.startswith("trimesh"):
        return _from_trimesh(source, name or "<trimesh>")
    a = np.asarray(source)
    if a.dtype.kind in "iuf":
        return MeshData(a.astype(np.float64), source=name or "<array>")
    raise InvalidInput(f"cannot read a mesh from a {type(source).__name__}")


def _read_bytes(data: bytes, fmt: str, source: str, max_vertices: int = DEFAULT_MAX_VERTICES) -> MeshData:
    if fmt not in FORMATS:
        raise InvalidInput(f"unknown mesh format {fmt!r}; formats: {', '.join(FORMATS)}")
    if not data:
        raise InvalidInput(f"{source}: the file is empty")
    check = _array_check(source, max_vertices)
    if fmt == "npy":
        return _arrays({"vertices": read_npy(data, source, check, _max_bytes(max_vertices))}, source)
    if fmt == "npz":
        return _arrays(read_npz(data, source, check, _max_bytes(max_vertices)), source)
    check_declared(data, fmt, source, max_vertices)
    import trimesh

    options = {"skip_materials": True} if fmt == "glb" else {}  # textures are never decoded
    try:
        mesh = trimesh.load(io.BytesIO(data), file_type=fmt, process=False, **options)
    except Exception as exc:  # trimesh raises many kinds on a damaged file
        raise InvalidInput(f"{source}: not a readable {fmt.upper()} file ({type(exc).__name__}: {exc})") from None
    out = _from_trimesh(mesh, source, fmt, max_vertices)
    if out.vertices.shape[0] == 0:
        raise InvalidInput(f"{source}: no vertices could be read as {fmt.upper()}")
    if out.vertices.shape[0] > max_vertices:
        raise PayloadTooLarge(f"{source}: {out.vertices.shape[0]:,} vertices; a mesh has at most {max_vertices:,}")
    return out
