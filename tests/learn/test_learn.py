"""clothstrata learn: held-out metrics against a constant predictor, the model file and its version."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

from service.cli import main
from service.core.errors import InvalidInput
from service.learn.model import MAGIC, ModelFileError, load_model, train
from service.sim import load
from sim_fakes import fake_dataset


@pytest.fixture(scope="module")
def data(tmp_path_factory, store_path_n5):
    path = tmp_path_factory.mktemp("learn") / "poses.parquet"
    fake_dataset(path, store_path_n5, episodes=30, size=32)
    return path


@pytest.fixture(scope="module")
def trained(data, tmp_path_factory):
    out = tmp_path_factory.mktemp("model") / "states.model"
    metrics = train(data, out, estimators=40)
    return out, metrics


def test_metrics_against_the_constant(trained):
    out, m = trained
    saved = json.loads((out.parent / "states.model.metrics.json").read_text())
    assert saved == json.loads(json.dumps(m))
    for key in ("l1_model", "l1_constant", "accuracy_model", "accuracy_constant"):
        assert 0 <= m[key] <= 2
    assert set(m["kinds"]) == {"sn", "sigma"} and m["kind"] == "sn"
    # the stand-in poses differ plainly in depth (flat, folded, crumpled): the trees must beat the mean
    assert m["l1_model"] <= 0.5 * m["l1_constant"]
    assert m["kinds"]["sigma"]["l1_model"] < m["kinds"]["sigma"]["l1_constant"]
    assert m["accuracy_model"] >= m["accuracy_constant"]
    assert m["left_out"]["unsettled"] > 0 and m["n_train"] + m["n_test"] + m["left_out"]["unsettled"] == 30
    assert set(m["episodes_held_out"]).isdisjoint(set(range(30)) - set(m["episodes_held_out"]))


def test_predict(trained, data):
    model = load_model(trained[0])
    row = next(iter(load(data)))
    got = model.predict(row["depth"])
    assert got["approximate"] is True and got["warnings"] == []
    sn = got["distribution"]["sn"]
    assert sn["labels"] == row["labels"].tolist() and abs(sum(sn["histogram"]) - 1) < 1e-5
    assert got["state"] in sn["labels"] and 0 < got["state_probability"] <= 1
    assert got["model"]["version"] == 1 and "held-out mean L1 error" in got["model"]["error"]
    # unlike the training data: the cloth floating 30 cm up
    far = model.predict(row["depth"] - np.where(row["depth"] < 1.0, 0.3, 0.0).astype(np.float32))
    assert any("unlike the training data" in w for w in far["warnings"])
    with pytest.raises(InvalidInput, match=r"must be 32 x 32 pixels .*got shape \[64, 64\]"):
        model.predict(np.ones((64, 64)))
    with pytest.raises(InvalidInput, match="finite"):
        model.predict(np.full((32, 32), np.nan))


def test_model_of_another_version_is_refused(trained, tmp_path):
    data = trained[0].read_bytes()
    end = data.index(b"\n", len(MAGIC))
    header = json.loads(data[len(MAGIC):end])
    header["version"] = 2
    other = tmp_path / "v2.model"
    other.write_bytes(MAGIC + json.dumps(header).encode() + data[end:])
    with pytest.raises(ModelFileError, match="format version 2; this clothstrata reads version 1 only: train it again"):
        load_model(other)
    (tmp_path / "junk.model").write_bytes(b"\x80\x04junk")
    with pytest.raises(ModelFileError, match="is not a clothstrata model file"):
        load_model(tmp_path / "junk.model")
    with pytest.raises(ModelFileError, match="no model file at"):
        load_model(tmp_path / "missing.model")


def test_cli(data, tmp_path, capsys):
    out = tmp_path / "cli.model"
    assert main(["learn", "--data", str(data), "--out", str(out), "--estimators", "10"]) == 0
    printed = capsys.readouterr().out
    assert "sn distribution, mean L1 error: model" in printed and (tmp_path / "cli.model.metrics.json").is_file()
    assert main(["learn", "--data", str(tmp_path / "none.parquet"), "--out", str(out)]) == 1
    assert "no such dataset file" in capsys.readouterr().err


def test_bad_input(data, tmp_path, store_path_n5):
    with pytest.raises(InvalidInput, match="test_fraction must be"):
        train(data, tmp_path / "m", test_fraction=1.5)
    small = tmp_path / "small.parquet"
    fake_dataset(small, store_path_n5, episodes=3, size=16, seed=1)
    with pytest.raises(InvalidInput, match="usable episodes; a training and a held-out split need at least 4"):
        train(small, tmp_path / "m")


def test_missing_extra_says_how_to_install(data, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "sklearn", None)
    monkeypatch.setitem(sys.modules, "sklearn.ensemble", None)
    with pytest.raises(InvalidInput, match=r"need scikit-learn .*pip install 'clothstrata\[learn\]'"):
        train(data, tmp_path / "m")
