"""clothstrata simulate: rows per pose, labels as the mesh route gives them, the same data for a seed.

The episodes come from ``tests/sim_fakes.py`` (poses made by geometry) here, so that these tests
check the pipeline (render, label, encode, order, Dask) on their own; tests/sim/test_dataset_mujoco.py
runs the real simulator.
"""

from __future__ import annotations

import sys
import warnings

import numpy as np
import pyarrow.parquet as pq
import pytest

from service.cli import main
from service.core.errors import InvalidInput
from service.label.simulate import SCENARIOS, episode_plan, simulate
from service.sim import load
from service.sim.dataset import COLUMNS
from service.sim.render import CAMERA_HEIGHT, TABLE

FAKE = "sim_fakes:run_episode"


@pytest.fixture(scope="module")
def dataset(tmp_path_factory, store_path_n5):
    out = tmp_path_factory.mktemp("sim") / "poses.parquet"
    info = simulate(list(SCENARIOS), 8, str(out), seed=3, size=32, workers=1, database_url=store_path_n5,
                    runner=FAKE, progress=False)
    return out, info


def test_rows_and_columns(dataset):
    out, info = dataset
    t = pq.read_table(out)
    want = COLUMNS[:COLUMNS.index("counts") + 1] + ["labels_sigma", "counts_sigma"] + COLUMNS[COLUMNS.index("counts") + 1:]
    assert t.column_names == want and t.num_rows == info["rows"] == 8
    rows = list(load(out))
    assert [r["episode"] for r in rows] == list(range(8))
    assert [r["scenario"] for r in rows] == [SCENARIOS[e % 6] for e in range(8)]
    r = rows[0]
    assert r["depth"].shape == (32, 32) and r["depth"].dtype == np.float32
    assert r["zones"].shape == (32, 32) and r["zones"].dtype == np.int16
    assert r["vertices"].shape == (629, 3) and r["faces"].shape == (1152, 3) and r["corners"].tolist() == [0, 36, 628, 592]
    assert r["keypoints"].shape == (4, 2) and r["visible"].dtype == np.bool_
    assert r["kind"] == "sn" and r["m"] == 5 and r["method"] == "exact" and r["camera_height"] == CAMERA_HEIGHT
    assert len(r["labels"]) == len(r["counts"]) and int(r["counts"].sum()) == r["binned"]
    # the episode seeds of the plan; the fake reports seeds divisible by 7 unsettled
    seeds = [s for _, _, s in episode_plan(list(SCENARIOS), 8, 3)]
    assert [r["seed"] for r in rows] == seeds
    assert [r["settled"] for r in rows] == [s % 7 != 0 for s in seeds]
    assert info["unsettled"] == sum(s % 7 == 0 for s in seeds)


def test_labels_equal_the_mesh_route(dataset, store_path_n5):
    from fastapi.testclient import TestClient

    from service.api import Settings, create_app

    warnings.filterwarnings("ignore", message=".*httpx2.*")
    with TestClient(create_app(Settings(database_url=str(store_path_n5)))) as client:
        for r in load(dataset[0]):
            body = {"vertices": r["vertices"].tolist(), "corners": r["corners"].tolist(), "kind": r["kind"], "m": 5}
            got = client.post("/v1/mesh/distribution", json=body)
            assert got.status_code == 200, got.text
            d = got.json()
            assert d["labels"] == r["labels"].tolist() and d["counts"] == r["counts"].tolist()
            sigma = client.post("/v1/mesh/distribution", json={**body, "kind": "sigma"}).json()
            assert sigma["labels"] == r["labels_sigma"].tolist() and sigma["counts"] == r["counts_sigma"].tolist()
            assert d["on_wall_count"] == r["on_wall"] if "on_wall_count" in d else len(d["on_wall"]) == r["on_wall"]
            # the zone image shows the zones of the route, at each pixel's vertex
            zone_of = np.array([-1 if z is None else d["labels"].index(z) for z in d["zones"]])
            from service.sim.render import render

            rr = render(r["vertices"], r["faces"], r["corners"], 32, tuple(r["origin"]), r["pixel"] * 32)
            assert np.array_equal(rr.depth, r["depth"])
            cloth = rr.vertex >= 0
            assert (r["zones"][~cloth] == TABLE).all()
            want = np.where(zone_of[rr.vertex[cloth]] >= 0, zone_of[rr.vertex[cloth]], -2)
            assert np.array_equal(r["zones"][cloth], want)
            assert set(np.unique(r["zones"][cloth])) - {-2} <= set(np.flatnonzero(np.asarray(d["counts"]) > 0))


def test_same_seed_same_dataset_whatever_runs_it(dataset, store_path_n5, tmp_path):
    out, _ = dataset
    again = tmp_path / "again.parquet"
    simulate(list(SCENARIOS), 8, str(again), seed=3, size=32, workers=2, database_url=store_path_n5, runner=FAKE,
             progress=False)
    assert pq.read_table(again).equals(pq.read_table(out))
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        dask_out = tmp_path / "dask.parquet"
        simulate(list(SCENARIOS), 8, str(dask_out), seed=3, size=32, scheduler=cluster.scheduler_address,
                 database_url=store_path_n5, runner=FAKE, progress=False)
    assert pq.read_table(dask_out).equals(pq.read_table(out))
    other = tmp_path / "other.parquet"
    simulate(list(SCENARIOS), 8, str(other), seed=4, size=32, workers=1, database_url=store_path_n5, runner=FAKE,
             progress=False)
    assert not pq.read_table(other).equals(pq.read_table(out))


def test_frames(store_path_n5, tmp_path):
    out = tmp_path / "frames.parquet"
    info = simulate("half-fold", 2, str(out), seed=1, size=16, frames=5, workers=1, database_url=store_path_n5,
                    runner=FAKE, progress=False)
    rows = list(load(out, columns=["episode", "frame", "settled", "params"]))
    assert info["rows"] == 6 and [(r["episode"], r["frame"]) for r in rows] == [(e, k) for e in (0, 1) for k in (5, 10, 15)]
    assert [r["settled"] for r in rows][:2] == [False, False]  # on the way: not at rest
    assert rows[0]["params"] == '{"frames": 5}'


def test_cli(dataset, store_path_n5, tmp_path, capsys, monkeypatch):
    out = tmp_path / "cli.parquet"
    monkeypatch.setattr("service.label.simulate.RUNNER", FAKE)
    status = main(["simulate", "--scenario", ",".join(SCENARIOS), "--episodes", "8", "--seed", "3", "--size", "32",
                   "--out", str(out), "--database-url", str(store_path_n5), "--workers", "1"])
    printed = capsys.readouterr().out
    assert status == 0 and pq.read_table(out).equals(pq.read_table(dataset[0]))
    assert printed.startswith(f"wrote 8 poses of 8 episodes to {out}") and "(marked settled = false)" in printed


@pytest.mark.parametrize(
    "argv,message",
    [(["--scenario", "drop,fling"], "unknown scenario 'fling'; the scenarios are drop, corner-fold, half-fold"),
     (["--scenario", "drop", "--size", "0"], "size (pixels) must be from 1 to 1024; got 0"),
     (["--scenario", "drop", "--episodes", "0"], "episodes must be >= 1; got 0"),
     (["--scenario", "drop", "--frames", "x"], "frames must be an integer")],
)
def test_cli_bad_input(argv, message, tmp_path, capsys):
    base = ["simulate", "--episodes", "1", "--out", str(tmp_path / "x.parquet")]
    status = main(base + argv if "--episodes" not in argv else ["simulate", "--out", str(tmp_path / "x.parquet")] + argv)
    err = capsys.readouterr().err
    assert status == 2 and message in err, err


def test_bad_input(store_path_n5, tmp_path):
    out = str(tmp_path / "x.parquet")
    kw = dict(database_url=store_path_n5, runner=FAKE, progress=False, workers=1)
    with pytest.raises(InvalidInput, match="unknown scenario 'spin'"):
        simulate("drop,spin", 1, out, **kw)
    with pytest.raises(InvalidInput, match="size must be an integer number of pixels in 1..1024; got 0"):
        simulate("drop", 1, out, size=0, **kw)
    with pytest.raises(InvalidInput, match="episodes must be an integer >= 1"):
        simulate("drop", 0, out, **kw)
    with pytest.raises(InvalidInput, match="unknown state kind 'snn'"):
        simulate("drop", 1, out, kinds=["sn", "snn"], **kw)


def test_missing_simulator_says_how_to_install(store_path_n5, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco now raises ImportError
    monkeypatch.delitem(sys.modules, "service.sim.scenarios", raising=False)
    with pytest.raises(InvalidInput, match=r"needs the MuJoCo simulator .*pip install 'clothstrata\[sim\]'"):
        simulate("drop", 1, str(tmp_path / "x.parquet"), database_url=store_path_n5, progress=False)
    status = main(["simulate", "--scenario", "drop", "--episodes", "1", "--out", str(tmp_path / "x.parquet"),
                   "--database-url", str(store_path_n5), "--quiet"])
    assert status == 1


def test_load_errors(tmp_path):
    with pytest.raises(InvalidInput, match="no such dataset file"):
        list(load(tmp_path / "nope.parquet"))
    (tmp_path / "junk.parquet").write_bytes(b"not parquet")
    with pytest.raises(InvalidInput, match="not a readable Parquet file"):
        list(load(tmp_path / "junk.parquet"))
