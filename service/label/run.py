"""``clothstrata label INPUT... --out labels.parquet``: one Parquet row per frame, kind and m.

Inputs:
- a mesh file (OBJ, PLY, STL, OFF, GLB) or an ``.npz``/``.npy`` of one mesh: one frame;
- a trajectory: an ``.npz`` whose ``vertices`` (or ``frames``, ``positions``, ``trajectory``)
  array is (T, V, 3) (optional ``faces``, ``corners``, ``rest_vertices``), or an HDF5 file
  (``.h5``/``.hdf5``, needs h5py) with such a dataset (the same names, else the only 3-D one).

Columns (:data:`COLUMNS`): ``source`` (the input path as given), ``frame`` (0-based), ``kind``,
``m``, ``corner_signs`` (the 4 corners' sign vector, ``0`` on a wall), ``labels`` (list of str),
``counts`` (list of int, in ``labels`` order), ``on_wall`` (vertices, or for m > 5 subsets, on a
wall), plus ``binned``, ``method`` and ``corners``.

The work is cut into units (one source, a block of frames); each finished unit is written as its
own Parquet file in ``<out>.parts/``, and the parts are merged into ``<out>`` in (source, frame,
kind, m) order at the end. So a run that stops can be re-run and skips what is done (units in
the parts directory, rows already in ``<out>``), and the output is the same whatever the number
of workers or the order they finish in. Sampled m = 7 uses a fixed seed per frame.
"""

from __future__ import annotations

import os
import shutil
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np

from ..core.errors import InvalidInput
from ..core.mesh.distribution import project
from ..core.geometry.orientation import orientation_signs
from ..core.geometry.signs import to_string
from ..io.meshes import MeshData
from .parent import die_with_parent

__all__ = ["COLUMNS", "Frames", "read_frames", "label", "label_unit", "frame_rows", "run_units", "units", "worker_pool"]

COLUMNS = ["source", "frame", "kind", "m", "corner_signs", "labels", "counts", "on_wall", "binned", "method", "corners"]
_TRAJECTORY_KEYS = ("vertices", "frames", "positions", "trajectory")
_FRAMES_PER_UNIT = 16


@dataclass
class Frames:
    """The frames of one input: ``positions`` (T, V, d), and the mesh's faces/corners/rest layout."""

    source: str
    positions: np.ndarray
    faces: np.ndarray | None = None
    corners: np.ndarray | None = None
    rest_vertices: np.ndarray | None = None


def read_frames(path: str) -> Frames:
    """The frames of one input file (see the module docstring)."""
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix in (".h5", ".hdf5"):
        return _read_hdf5(path)
    if suffix == ".npz":
        with np.load(p, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
        key = next((k for k in _TRAJECTORY_KEYS if k in arrays), None)
        if key is None:
            raise InvalidInput(f"{path}: an .npz needs one of the arrays {', '.join(_TRAJECTORY_KEYS)}")
        pos = np.asarray(arrays[key], dtype=np.float64)
        return Frames(path, pos if pos.ndim == 3 else pos[None], arrays.get("faces"), arrays.get("corners"),
                      arrays.get("rest_vertices"))
    from ..io import read_mesh

    md = read_mesh(p)
    return Frames(path, md.vertices[None], md.faces, md.corners, md.rest_vertices)


def _read_hdf5(path: str) -> Frames:
    try:
        import h5py
    except ImportError:
        raise InvalidInput(f"{path}: reading HDF5 needs h5py (pip install h5py)") from None
    with h5py.File(path, "r") as f:
        found = {k: f[k] for k in f.keys() if isinstance(f[k], h5py.Dataset)}
        key = next((k for k in _TRAJECTORY_KEYS if k in found), None)
        if key is None:
            three = [k for k, d in found.items() if d.ndim == 3]
            if len(three) != 1:
                raise InvalidInput(f"{path}: name the (T, V, 3) dataset one of {', '.join(_TRAJECTORY_KEYS)}")
            key = three[0]
        pos = np.asarray(found[key][()], dtype=np.float64)
        get = lambda k: np.asarray(found[k][()]) if k in found else None  # noqa: E731
        return Frames(path, pos if pos.ndim == 3 else pos[None], get("faces"), get("corners"), get("rest_vertices"))


def units(sources: Sequence[str], frames_per_unit: int = _FRAMES_PER_UNIT) -> list[tuple[str, int, int]]:
    """(source, first frame, stop) work units, in input order."""
    out = []
    for src in sources:
        t = read_frames(src).positions.shape[0]
        out += [(src, lo, min(t, lo + frames_per_unit)) for lo in range(0, t, frames_per_unit)]
    return out


_SERVICE = {}


def _service(database_url):
    """The service of this process (each worker loads the store once)."""
    if database_url not in _SERVICE:
        from ..ops import Service

        _SERVICE[database_url] = Service.from_store(database_url)
    return _SERVICE[database_url]


def frame_rows(svc, md: MeshData, corners, kinds: Sequence[str], ms: Sequence[int], tolerance: float, up, row_format,
               samples: int, seed: int) -> tuple[list[dict], dict]:
    """The label rows of one mesh (one per kind and m, without ``source`` and ``frame``), and the
    first distribution answer (its ``zones`` are those of kinds[0] when ms[0] is 5)."""
    rows, first = [], None
    for kind in kinds:
        for m in ms:
            d = svc.mesh_distribution(md, corners, kind=kind, m=m, tolerance=tolerance, up=up, row_format=row_format,
                                      samples=samples if m == 7 else None, seed=seed)
            if first is None:
                plane = project(md.vertices, None, up, row_format)
                corner_signs = to_string(orientation_signs(plane[np.asarray(d["corners"])]))
                first = d
            rows.append({
                "kind": kind, "m": m, "corner_signs": corner_signs,
                "labels": d["labels"], "counts": d["counts"], "on_wall": int(d["on_wall_count"]),
                "binned": int(d["binned"]), "method": d["method"], "corners": d["corners"],
            })
    return rows, first


def label_unit(database_url, source: str, lo: int, hi: int, kinds: Sequence[str], ms: Sequence[int],
               corners, tolerance: float, up, row_format, samples: int) -> list[dict]:
    """The rows of frames lo..hi-1 of one source (what a worker runs)."""
    svc = _service(database_url)
    fr = read_frames(source)
    if corners is None and fr.corners is None:
        corners = "auto"  # the file names none: from the faces
    rows = []
    for t in range(lo, hi):
        md = MeshData(fr.positions[t], fr.faces, fr.corners, fr.rest_vertices, source)
        got, _ = frame_rows(svc, md, corners, kinds, ms, tolerance, up, row_format, samples, t)
        rows += [{"source": source, "frame": t, **r} for r in got]
    return rows


def _table(rows: list[dict]):
    import pyarrow as pa

    schema = pa.schema([
        ("source", pa.string()), ("frame", pa.int64()), ("kind", pa.string()), ("m", pa.int64()),
        ("corner_signs", pa.string()), ("labels", pa.list_(pa.string())), ("counts", pa.list_(pa.int64())),
        ("on_wall", pa.int64()), ("binned", pa.int64()), ("method", pa.string()), ("corners", pa.list_(pa.int64())),
    ])
    return pa.Table.from_pylist(rows, schema=schema)


def _part_name(source: str, lo: int, hi: int) -> str:
    import hashlib

    return f"{hashlib.sha256(source.encode()).hexdigest()[:16]}-{lo:08d}-{hi:08d}.parquet"


def label(
    inputs: Sequence[str],
    out: str,
    *,
    kinds: Sequence[str] = ("sn",),
    ms: Sequence[int] = (5,),
    corners=None,
    tolerance: float | None = None,
    up=None,
    row_format=None,
    samples: int = 10_000,
    workers: int | None = None,
    scheduler: str | None = None,
    database_url=None,
    progress: bool = True,
    frames_per_unit: int = _FRAMES_PER_UNIT,
) -> dict:
    """Label every frame of ``inputs`` into the Parquet file ``out`` (see the module docstring).

    ``scheduler``: None for a local process pool of ``workers`` processes (default: the CPU
    count; 1 runs in this process), ``"local"`` for a Dask ``LocalCluster`` of ``workers``, or
    the address of a running Dask scheduler. Returns counts of units and rows.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq
    from tqdm import tqdm

    from ..core.mesh.distribution import DEFAULT_TOLERANCE
    from ..store.paths import resolve_url

    if not inputs:
        raise InvalidInput("give at least one input file")
    url = str(resolve_url(database_url))
    tol = DEFAULT_TOLERANCE if tolerance is None else tolerance
    _service(url)  # fail early (and clearly) when the store is missing
    out_path = Path(out)
    parts = out_path.with_name(out_path.name + ".parts")
    parts.mkdir(parents=True, exist_ok=True)
    done_rows = set()
    if out_path.exists():
        old = pq.read_table(out_path, columns=["source", "frame", "kind", "m"]).to_pylist()
        done_rows = {(r["source"], r["frame"], r["kind"], r["m"]) for r in old}
    wanted = {(k, m) for k in kinds for m in ms}
    todo = []
    for src, lo, hi in units(list(inputs), frames_per_unit):
        if (parts / _part_name(src, lo, hi)).exists():
            continue
        if all((src, t, k, m) in done_rows for t in range(lo, hi) for k, m in wanted):
            continue
        todo.append((src, lo, hi))
    args = (list(kinds), list(ms), corners, tol, up, row_format, samples)
    bar = tqdm(total=len(todo), unit="unit", desc="label", disable=not progress)

    def save(unit, rows):
        tmp = parts / (_part_name(*unit) + ".tmp")
        pq.write_table(_table(rows), tmp)
        os.replace(tmp, parts / _part_name(*unit))
        bar.update(1)

    try:
        run_units(label_unit, [(url, *unit, *args) for unit in todo], workers, scheduler,
                  lambda i, rows: save(todo[i], rows))
    finally:
        bar.close()
    tables = [pq.read_table(p) for p in sorted(parts.glob("*.parquet"))]
    if out_path.exists():
        tables.append(pq.read_table(out_path))
    table = pa.concat_tables(tables) if tables else _table([])
    rows = table.to_pylist()
    uniq = {(r["source"], r["frame"], r["kind"], r["m"]): r for r in rows}
    order = sorted(uniq, key=lambda k: (k[0], k[1], k[2], k[3]))
    tmp = out_path.with_name(out_path.name + ".tmp")
    pq.write_table(_table([uniq[k] for k in order]), tmp)
    os.replace(tmp, out_path)
    shutil.rmtree(parts, ignore_errors=True)
    return {"units": len(todo), "rows": len(order), "out": str(out_path)}


def worker_pool(workers: int) -> ProcessPoolExecutor:
    """A process pool whose workers die with this process, even on ``kill -9``
    (:func:`~service.label.parent.die_with_parent`)."""
    return ProcessPoolExecutor(max_workers=workers, initializer=die_with_parent, initargs=(os.getpid(),))


def run_units(fn, calls: Sequence[tuple], workers: int | None, scheduler: str | None, done) -> None:
    """``fn(*calls[i])`` for every i, calling ``done(i, result)`` in this process as each finishes.

    ``scheduler``: None for a local process pool of ``workers`` processes (default: the CPU
    count; 1 runs in this process), ``"local"`` for a Dask ``LocalCluster`` of ``workers``, or
    the address of a running Dask scheduler. ``fn`` must be importable by the workers.
    """
    if scheduler is None and (workers or os.cpu_count() or 1) == 1:
        for i, call in enumerate(calls):
            done(i, fn(*call))
    elif scheduler is None:
        with worker_pool(min(workers or os.cpu_count() or 1, max(1, len(calls)))) as pool:
            futures = {pool.submit(fn, *call): i for i, call in enumerate(calls)}
            for f in as_completed(futures):
                done(futures[f], f.result())
    else:
        _run_dask(fn, calls, scheduler, workers, done)


def _run_dask(fn, calls, scheduler: str, workers, done) -> None:
    try:
        from dask.distributed import Client, LocalCluster, as_completed as dask_completed
    except ImportError:
        raise InvalidInput("--scheduler needs Dask distributed (pip install 'dask[distributed]')") from None
    cluster = None
    if scheduler == "local":
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    else:
        client = Client(scheduler)
    try:
        futures = {client.submit(fn, *call, pure=False): i for i, call in enumerate(calls)}
        for f in dask_completed(list(futures)):
            done(futures[f], f.result())
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def as_rows(path: str) -> Iterable[dict]:
    """The rows of a labels file (for tests and notebooks)."""
    import pyarrow.parquet as pq

    return pq.read_table(path).to_pylist()
