"""POST /v1/recognize: a configured model's prediction from a depth image; clear problems otherwise."""

from __future__ import annotations

import io
import json
import warnings

import numpy as np
import pytest

from service.api import Settings, create_app
from service.learn.model import MAGIC, load_model, train
from service.sim import load
from sim_fakes import fake_dataset

warnings.filterwarnings("ignore", message=".*httpx2.*")
from fastapi.testclient import TestClient  # noqa: E402


@pytest.fixture(scope="module")
def model_path(tmp_path_factory, api_store_n5):
    d = tmp_path_factory.mktemp("recognize")
    fake_dataset(d / "poses.parquet", api_store_n5, episodes=16, size=32)
    train(d / "poses.parquet", d / "states.model", estimators=20)
    return d / "states.model", d / "poses.parquet"


def _client(store, model=None):
    return TestClient(create_app(Settings(database_url=str(store), model=None if model is None else str(model))))


def _npy(a) -> bytes:
    buf = io.BytesIO()
    np.save(buf, np.asarray(a))
    return buf.getvalue()


def _png16(a) -> bytes:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(np.asarray(a, dtype=np.uint16)).save(buf, format="PNG")
    return buf.getvalue()


def test_recognize_npy_and_png(model_path, api_store_n5):
    path, data = model_path
    row = next(iter(load(data)))
    want = load_model(path).predict(row["depth"])
    with _client(api_store_n5, path) as c:
        r = c.post("/v1/recognize", content=_npy(row["depth"]), headers={"content-type": "application/x-npy"})
        assert r.status_code == 200, r.text
        body = r.json()
        assert body["approximate"] is True and body["warnings"] == []
        assert body["state"] == want["state"] and body["distribution"]["sn"]["histogram"] == want["distribution"]["sn"]["histogram"]
        assert body["model"]["version"] == 1 and body["model"]["image_shape"] == [32, 32]
        assert set(body["distribution"]) == {"sn", "sigma"}
        # the same image in millimetres as a 16-bit PNG
        png = c.post("/v1/recognize", content=_png16(np.round(row["depth"] * 1000)), headers={"content-type": "image/png"})
        assert png.status_code == 200, png.text
        assert png.json()["state"] == body["state"]
        # unlike the training data: a warning, still an answer
        odd = row["depth"].copy()
        odd[odd < 1.0] -= 0.4
        r = c.post("/v1/recognize", content=_npy(odd))
        assert r.status_code == 200 and any("unlike the training data" in w for w in r.json()["warnings"])


def test_wrong_size_and_bad_bodies(model_path, api_store_n5):
    with _client(api_store_n5, model_path[0]) as c:
        r = c.post("/v1/recognize", content=_npy(np.ones((64, 64))))
        assert r.status_code == 422 and r.headers["content-type"] == "application/problem+json"
        assert "must be 32 x 32 pixels (the size the model was trained on); got shape [64, 64]" in r.json()["detail"]
        r = c.post("/v1/recognize", content=b"hello")
        assert r.status_code == 422 and "a .npy file (metres) or a 16-bit grayscale PNG" in r.json()["detail"]
        from PIL import Image

        buf = io.BytesIO()
        Image.fromarray(np.zeros((32, 32), dtype=np.uint8)).save(buf, format="PNG")
        r = c.post("/v1/recognize", content=buf.getvalue())
        assert r.status_code == 422 and "must be 16-bit grayscale; this one has mode L" in r.json()["detail"]
        r = c.post("/v1/recognize", content=_npy(np.ones((32, 32, 3))))
        assert r.status_code == 422 and "2-D array" in r.json()["detail"]
        r = c.post("/v1/recognize?scale=0", content=_png16(np.ones((32, 32))))
        assert r.status_code == 422


def test_without_a_model(api_store_n5):
    with _client(api_store_n5) as c:
        r = c.post("/v1/recognize", content=_npy(np.ones((32, 32))))
    assert r.status_code == 503 and r.headers["content-type"] == "application/problem+json"
    p = r.json()
    assert p["type"] == "/problems/model-unavailable"
    assert "no state model is configured" in p["detail"] and "CLOTHSTRATA_MODEL=MODEL" in p["detail"]
    assert "clothstrata learn --data DATA.parquet --out MODEL" in p["detail"]


def test_a_model_of_another_version(model_path, api_store_n5, tmp_path):
    data = model_path[0].read_bytes()
    end = data.index(b"\n", len(MAGIC))
    header = json.loads(data[len(MAGIC):end])
    header["version"] = 7
    other = tmp_path / "v7.model"
    other.write_bytes(MAGIC + json.dumps(header).encode() + data[end:])
    with _client(api_store_n5, other) as c:
        r = c.post("/v1/recognize", content=_npy(np.ones((32, 32))))
    assert r.status_code == 503 and r.json()["type"] == "/problems/model-unavailable"
    assert "format version 7; this clothstrata reads version 1 only" in r.json()["detail"]
