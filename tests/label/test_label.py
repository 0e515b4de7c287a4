"""clothstrata label: rows per frame, resumable, the same output whatever runs it (pool, Dask)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from service.cli import main
from service.label import COLUMNS, label

from example_meshes import MESHES  # noqa: E402  (examples/meshes of the repository)


def _grid(nx=9, ny=6):
    xs, ys = np.meshgrid(np.linspace(0, 0.6, nx), np.linspace(0, 0.4, ny))
    v = np.stack([xs.ravel(), ys.ravel(), np.zeros(xs.size)], axis=1)
    f = []
    for j in range(ny - 1):
        for i in range(nx - 1):
            a, b, c, d = j * nx + i, j * nx + i + 1, (j + 1) * nx + i + 1, (j + 1) * nx + i
            f += [[a, b, c], [a, c, d]]
    return v, np.asarray(f)


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    """A 20-frame .npz trajectory (a corner lifted and carried inwards), its HDF5 twin, one OBJ."""
    d = tmp_path_factory.mktemp("label_inputs")
    v, f = _grid()
    frames = np.repeat(v[None], 20, axis=0)
    for t in range(20):
        frames[t, -1, :2] -= t * np.array([0.02, 0.012])  # the last corner moves towards the middle
        frames[t, -1, 2] = 0.01 * t
    np.savez(d / "traj.npz", vertices=frames, faces=f, rest_vertices=v)
    h5py = pytest.importorskip("h5py")
    with h5py.File(d / "traj.h5", "w") as h:
        h["positions"] = frames[::2]
        h["faces"] = f
        h["rest_vertices"] = v
    obj = d / "grid.obj"
    obj.write_text("".join(f"v {x} {y} {z}\n" for x, y, z in v) + "".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in f))
    return [str(d / "traj.npz"), str(d / "traj.h5"), str(obj)]


def _rows(path):
    return pq.read_table(path).to_pylist()


def test_rows_of_every_frame(inputs, store_path_n6, tmp_path):
    out = tmp_path / "labels.parquet"
    info = label(inputs, str(out), kinds=["sn", "sigma"], ms=[5, 6], workers=1, database_url=store_path_n6, progress=False)
    rows = _rows(out)
    assert info["rows"] == len(rows) == (20 + 10 + 1) * 4
    assert list(pq.read_table(out).column_names) == COLUMNS
    first = rows[0]
    assert (first["source"], first["frame"], first["kind"], first["m"]) == (inputs[2], 0, "sigma", 5)  # sorted by source
    assert first["corner_signs"] == "++++" and first["corners"] == [0, 8, 53, 45] and first["method"] == "exact"
    assert len(first["labels"]) == len(first["counts"]) == 23 and sum(first["counts"]) == first["binned"]
    traj = [r for r in rows if r["source"] == inputs[0] and r["kind"] == "sn" and r["m"] == 5]
    assert [r["frame"] for r in traj] == list(range(20))
    assert traj[0]["counts"] != traj[-1]["counts"]  # the fold moves vertices to other states
    h5 = {r["frame"]: r for r in rows if r["source"] == inputs[1] and r["kind"] == "sn" and r["m"] == 5}
    assert all(h5[t]["counts"] == traj[2 * t]["counts"] for t in range(10))
    assert not Path(str(out) + ".parts").exists()


def test_pool_and_dask_give_the_local_answer(inputs, store_path_n6, tmp_path):
    distributed = pytest.importorskip("distributed")
    local = tmp_path / "local.parquet"
    label(inputs, str(local), ms=[5, 7], samples=500, workers=1, database_url=store_path_n6, progress=False)
    pool = tmp_path / "pool.parquet"
    label(inputs, str(pool), ms=[5, 7], samples=500, workers=2, database_url=store_path_n6, progress=False)
    assert _rows(pool) == _rows(local)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        dask_out = tmp_path / "dask.parquet"
        label(inputs, str(dask_out), ms=[5, 7], samples=500, scheduler=cluster.scheduler_address,
              database_url=store_path_n6, progress=False)
    assert _rows(dask_out) == _rows(local)


def test_resumable(inputs, store_path_n6, tmp_path):
    out = tmp_path / "labels.parquet"
    full = tmp_path / "full.parquet"
    label(inputs, str(full), workers=1, database_url=store_path_n6, progress=False)
    first = label(inputs[:1], str(out), workers=1, database_url=store_path_n6, progress=False)
    assert first["units"] == 2  # 20 frames in units of 16
    again = label(inputs, str(out), workers=1, database_url=store_path_n6, progress=False)
    assert again["units"] == 2  # the HDF5 file (one unit) and the OBJ; the .npz is done
    assert _rows(out) == _rows(full)
    assert label(inputs, str(out), workers=1, database_url=store_path_n6, progress=False)["units"] == 0


def test_cli(inputs, store_path_n6, tmp_path, capsys):
    out = tmp_path / "cli.parquet"
    status = main(["label", inputs[2], "--out", str(out), "--kind", "sn", "--m", "5", "--m", "6", "--quiet",
                   "--database-url", str(store_path_n6), "--workers", "1"])
    assert status == 0 and [r["m"] for r in _rows(out)] == [5, 6]
    status = main(["label", str(tmp_path / "missing.obj"), "--out", str(out), "--quiet", "--database-url", str(store_path_n6)])
    err = capsys.readouterr().err
    assert status == 1 and err.startswith("clothstrata: error: no such mesh file")
    assert main(["label", inputs[2], "--out", str(out), "--m", "8"]) == 2
