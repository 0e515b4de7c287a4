"""The Parquet datasets of ``clothstrata simulate``: their columns, encoding and loader.

One row per pose. Columns (:data:`COLUMNS`), in Arrow types that pandas, pyarrow and Hugging
Face ``datasets`` read as they are (nested lists; no extension types, no pickles):

============== ============================ ==============================================
column         Arrow type                   meaning
============== ============================ ==============================================
episode        int64                        0-based episode number
scenario       string                       drop, corner-fold, half-fold, ...
frame          int64                        0-based frame of the episode (its last: the pose)
settled        bool                         the simulation came to rest within its budget
vertices       list<list<float64>> (V x 3)  positions in metres, z up, table at z = 0
faces          list<list<int32>> (F x 3)    0-based triangles
corners        list<int64> (4)              the cloth's corner vertices
rest_vertices  list<list<float64>> (V x 3)  the flat rest positions
depth          list<list<float32>> (H x W)  metres from the camera (see service.sim.render)
keypoints      list<list<float32>> (4 x 2)  the corners' (col, row) in pixel units
visible        list<bool> (4)               the corner is the top layer where it lies
zones          list<list<int16>> (H x W)    index into ``labels`` of the m = 5 zone seen at
                                            each pixel; -1 table, -2 cloth with no zone
kind           string                       the state kind of ``labels`` (sn, sigma, ...)
labels         list<string>                 every state of the kind for n = 5, stable order
counts         list<int64>                  vertices per state, in ``labels`` order
============== ============================ ==============================================

plus, for every further kind K asked for (``clothstrata simulate`` labels sn and sigma by
default), ``labels_K`` and ``counts_K``; ``m`` (5), ``corner_signs``, ``on_wall``, ``binned`` and ``method`` as ``clothstrata
label`` writes them, ``seed`` (the episode's own seed), ``params`` (JSON: what the simulator drew for the
episode and its settings, without run-dependent timings), and the camera: ``origin`` ([x0, y0] of the window, metres), ``pixel`` (metres per
pixel), ``camera_height`` (the table's depth). Images are row-major: ``depth[r][c]`` is pixel
(row r, column c), row 0 the far edge of the table (largest y).

:func:`load` yields one dict of numpy arrays per row (``depth`` (H, W) float32, ``zones``
(H, W) int16, ``vertices`` (V, 3) float64, ...; strings and numbers as Python values).

    >>> import pandas as pd; df = pd.read_parquet("poses.parquet")       # doctest: +SKIP
    >>> import numpy as np; np.stack(df.depth.iloc[0])                    # doctest: +SKIP
    >>> import datasets; datasets.Dataset.from_parquet("poses.parquet").with_format("numpy")  # doctest: +SKIP
"""

from __future__ import annotations

from pathlib import Path
from typing import Iterator

import numpy as np

from ..core.errors import InvalidInput

__all__ = ["COLUMNS", "schema", "table", "load", "load_arrays", "extra_kinds"]

COLUMNS = [
    "episode", "scenario", "frame", "settled", "vertices", "faces", "corners", "rest_vertices", "depth", "keypoints",
    "visible", "zones", "kind", "labels", "counts", "m", "corner_signs", "on_wall", "binned", "method", "seed",
    "params", "origin", "pixel", "camera_height",
]

#: nested-list columns: their numpy dtype and number of dimensions
_ARRAYS = {
    "vertices": (np.float64, 2), "faces": (np.int32, 2), "corners": (np.int64, 1), "rest_vertices": (np.float64, 2),
    "depth": (np.float32, 2), "keypoints": (np.float32, 2), "visible": (np.bool_, 1), "zones": (np.int16, 2),
    "labels": (np.str_, 1), "counts": (np.int64, 1), "origin": (np.float64, 1),
}


def _spec(name: str):
    """(numpy dtype, dimensions) of a nested-list column, or None for a scalar column."""
    if name.startswith("labels_"):
        return _ARRAYS["labels"]
    if name.startswith("counts_"):
        return _ARRAYS["counts"]
    return _ARRAYS.get(name)


def extra_kinds(names) -> list[str]:
    """The further kinds of a dataset's column names (``labels_K``)."""
    return [n[len("labels_"):] for n in names if n.startswith("labels_")]


def schema(more_kinds=()):
    """The Arrow schema; ``more_kinds`` adds ``labels_K`` and ``counts_K`` columns after ``counts``."""
    import pyarrow as pa

    lst = pa.list_
    fields = [
        ("episode", pa.int64()), ("scenario", pa.string()), ("frame", pa.int64()), ("settled", pa.bool_()),
        ("vertices", lst(lst(pa.float64()))), ("faces", lst(lst(pa.int32()))), ("corners", lst(pa.int64())),
        ("rest_vertices", lst(lst(pa.float64()))), ("depth", lst(lst(pa.float32()))),
        ("keypoints", lst(lst(pa.float32()))), ("visible", lst(pa.bool_())), ("zones", lst(lst(pa.int16()))),
        ("kind", pa.string()), ("labels", lst(pa.string())), ("counts", lst(pa.int64())), ("m", pa.int64()),
        ("corner_signs", pa.string()), ("on_wall", pa.int64()), ("binned", pa.int64()), ("method", pa.string()),
        ("seed", pa.int64()), ("params", pa.string()), ("origin", lst(pa.float64())), ("pixel", pa.float64()),
        ("camera_height", pa.float64()),
    ]
    at = [f[0] for f in fields].index("counts") + 1
    for k in more_kinds:
        fields[at:at] = [(f"labels_{k}", lst(pa.string())), (f"counts_{k}", lst(pa.int64()))]
        at += 2
    return pa.schema(fields)


def _nested(values: list[np.ndarray], dtype):
    """A list<list<dtype>> (or list<dtype>) Arrow array from numpy arrays, built from their flat
    buffers (no Python lists of floats)."""
    import pyarrow as pa

    arrays = [np.asarray(v) for v in values]
    if arrays and arrays[0].dtype.kind == "U" or dtype == pa.string():
        return pa.array([a.tolist() for a in arrays], type=pa.list_(dtype))
    flat = np.concatenate([a.reshape(-1) for a in arrays]) if arrays else np.zeros(0)
    inner = pa.array(flat.astype(dtype.to_pandas_dtype(), copy=False), type=dtype)
    if arrays and arrays[0].ndim == 2:
        widths = np.concatenate([[a.shape[1]] * a.shape[0] for a in arrays]).astype(np.int32) if flat.size else np.zeros(0, np.int32)
        inner = pa.ListArray.from_arrays(np.concatenate([[0], np.cumsum(widths)]).astype(np.int32), inner)
        lengths = [a.shape[0] for a in arrays]
    else:
        lengths = [a.size for a in arrays]
    return pa.ListArray.from_arrays(np.concatenate([[0], np.cumsum(lengths)]).astype(np.int32), inner)


def table(rows: list[dict], more_kinds=()):
    """The Arrow table of ``rows`` (dicts with every column of :data:`COLUMNS`, and
    ``labels_K``/``counts_K`` for each of ``more_kinds``)."""
    import pyarrow as pa

    sch = schema(more_kinds)
    cols = []
    for field in sch:
        values = [r[field.name] for r in rows]
        if pa.types.is_list(field.type):
            inner = field.type.value_type
            dtype = inner.value_type if pa.types.is_list(inner) else inner
            cols.append(_nested(values, dtype) if rows else pa.array([], type=field.type))
        else:
            cols.append(pa.array(values, type=field.type))
    return pa.Table.from_arrays(cols, schema=sch)


def _column(col, name: str) -> list:
    """The numpy arrays of one nested-list column of a record batch."""
    import pyarrow as pa

    dtype, ndim = _spec(name)
    if dtype is np.str_:
        return [np.asarray(x, dtype=str) for x in col.to_pylist()]
    offsets = col.offsets.to_numpy()
    values = col.values
    if ndim == 2:
        inner_off = values.offsets.to_numpy()
        flat = values.values.to_numpy(zero_copy_only=False)
        out = []
        for i in range(len(col)):
            lo, hi = offsets[i], offsets[i + 1]
            a, b = inner_off[lo], inner_off[hi]
            width = (b - a) // (hi - lo) if hi > lo else 0
            if hi > lo and (np.diff(inner_off[lo:hi + 1]) != width).any():
                raise InvalidInput(f"column {name}: row {i} is ragged")
            out.append(np.asarray(flat[a:b], dtype=dtype).reshape(hi - lo, width))
        return out
    flat = values.to_numpy(zero_copy_only=False) if not pa.types.is_boolean(values.type) else np.asarray(values.to_pylist())
    return [np.asarray(flat[offsets[i]:offsets[i + 1]], dtype=dtype) for i in range(len(col))]


def load(path, columns: list[str] | None = None, batch_size: int = 64) -> Iterator[dict]:
    """One dict per row of a ``clothstrata simulate`` file: numpy arrays for the array columns,
    Python values for the others. ``columns`` reads only those."""
    import pyarrow.parquet as pq

    p = Path(path)
    if not p.is_file():
        raise InvalidInput(f"no such dataset file: {path}")
    try:
        f = pq.ParquetFile(p)
    except Exception as exc:  # noqa: BLE001 - a foreign or truncated file: say so
        raise InvalidInput(f"{path} is not a readable Parquet file: {exc}") from None
    names = f.schema_arrow.names
    want = columns or names
    missing = [c for c in want if c not in names]
    if missing:
        raise InvalidInput(f"{path} has no column {', '.join(missing)}: is it a `clothstrata simulate` dataset?")
    for batch in f.iter_batches(batch_size=batch_size, columns=want):
        cols = {}
        for name in want:
            col = batch.column(name)
            cols[name] = _column(col, name) if _spec(name) else col.to_pylist()
        for i in range(batch.num_rows):
            yield {name: cols[name][i] for name in want}


def load_arrays(path, columns: list[str]) -> dict[str, np.ndarray | list]:
    """``columns`` of every row stacked: (rows, ...) arrays where every row has the same shape,
    else lists (for training: ``load_arrays(p, ["depth", "counts"])``)."""
    out: dict[str, list] = {c: [] for c in columns}
    for row in load(path, columns):
        for c in columns:
            out[c].append(row[c])
    stacked = {}
    for c, values in out.items():
        shapes = {np.shape(v) for v in values}
        stacked[c] = np.stack(values) if values and len(shapes) == 1 and isinstance(values[0], np.ndarray) else values
    return stacked
