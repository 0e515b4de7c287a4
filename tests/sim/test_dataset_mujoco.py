"""clothstrata simulate on the real MuJoCo episodes (a coarse cloth, so that it takes seconds):
labels as the mesh distribution gives them, depth images that agree with the mesh, one seed one file."""

from __future__ import annotations

import numpy as np
import pyarrow.parquet as pq
import pytest

from service.label.simulate import simulate
from service.ops import Service
from service.sim import load
from render_checks import vertex_pixels_hold_their_depth
from service.sim.render import CAMERA_HEIGHT, render

pytest.importorskip("mujoco")  # the [sim] extra is in the test extra: this never skips in CI

COARSE = {"grid": [9, 7]}


@pytest.fixture(scope="module")
def poses(tmp_path_factory, store_path_n5):
    out = tmp_path_factory.mktemp("mujoco") / "poses.parquet"
    info = simulate("crumple", 1, str(out), seed=11, size=32, params=COARSE, workers=1,
                    database_url=store_path_n5, progress=False)
    return out, info


def test_labels_and_depth_agree_with_the_mesh(poses, store_path_n5):
    out, info = poses
    svc = Service.from_store(store_path_n5)
    rows = list(load(out))
    assert info["rows"] == len(rows) == 1 and rows[0]["scenario"] == "crumple"
    for r in rows:
        assert r["vertices"].shape == (63, 3) and isinstance(r["settled"], bool)
        d = svc.mesh_distribution(r["vertices"], r["corners"].tolist(), kind="sn")
        assert d["labels"] == r["labels"].tolist() and d["counts"] == r["counts"].tolist()
        sigma = svc.mesh_distribution(r["vertices"], r["corners"].tolist(), kind="sigma")
        assert sigma["counts"] == r["counts_sigma"].tolist()
        # every vertex's pixel holds its depth or something above it
        again = render(r["vertices"], r["faces"], r["corners"], 32, tuple(r["origin"]), r["pixel"] * 32)
        assert np.array_equal(again.depth, r["depth"])
        checked = vertex_pixels_hold_their_depth(r["vertices"], r["faces"], r["depth"], tuple(r["origin"]), r["pixel"])
        assert checked > 20
        assert (r["depth"] < CAMERA_HEIGHT).mean() > 0.1  # the cloth is in view


def test_same_seed_same_dataset(poses, store_path_n5, tmp_path):
    again = tmp_path / "again.parquet"
    simulate("crumple", 1, str(again), seed=11, size=32, params=COARSE, workers=1,
             database_url=store_path_n5, progress=False)
    assert pq.read_table(again).equals(pq.read_table(poses[0]))
