"""Health, readiness (every way the store can be unavailable), /v1/meta and problem types."""

from __future__ import annotations

import hashlib
import shutil
import sqlite3
import time

import pytest
from fastapi.testclient import TestClient

from service import __version__
from service.api import Settings, create_app


def test_livez_and_readyz(client):
    assert client.get("/livez").json() == {"status": "ok"}
    assert client.get("/readyz").json() == {"status": "ready", "n_values": [3, 4, 5, 6]}


def test_meta_tables(client, api_store_n6):
    body = client.get("/v1/meta").json()
    assert body["version"] == __version__ and body["n_values"] == [3, 4, 5, 6]
    assert body["store"]["complete"] is True and len(body["store"]["content_sha256"]) == 64
    assert body["limits"] == {
        "max_points": 64,
        "max_configurations": 10_000,
        "max_vertices": 200_000,
        "max_meshes": 64,
        "max_consistent": 1_000,
        "max_samples": 100_000,
        "max_frames": 100_000,
        "max_signs": 4_000_000,
        "max_label_work": 50_000_000,
        "max_orbit_expanded": 200_000,
        "max_body_bytes": 16 * 1024 * 1024,
        "deadline_ms": 30_000,
    }
    t = body["tables"]
    assert {n: (t[n]["strata"], t[n]["states"]["sn"], t[n]["states"]["sigma"]) for n in t} == {
        "3": (2, 1, 2),
        "4": (14, 2, 5),
        "5": (264, 3, 23),
        "6": (11904, 20, 150),
    }
    assert t["5"]["adjacencies"] == 600 and t["5"]["degrees"] == [4, 5]
    assert t["6"]["paper"] == {
        "strata": 11904,
        "adjacencies": 30240,
        "degrees": [2, 3, 4, 5, 6, 7, 9, 10],
        "sn": 20,
        "sigma": 150,
    }
    # exact mode: every certified adjacency, more than the paper's test finds at n = 6
    assert t["6"]["mode"] == "exact" and t["6"]["adjacencies"] > 30240


def test_problem_types(client):
    types = client.get("/problems").json()
    assert {p["type"] for p in types} >= {"/problems/no-path", "/problems/not-realisable", "/problems/store-unavailable"}
    assert client.get("/problems/no-path").json()["status"] == 422
    r = client.get("/problems/nope")
    assert r.status_code == 404 and r.json()["detail"] == "no problem type 'nope'"


def test_method_not_allowed_is_a_problem(client):
    r = client.get("/v1/classify")
    assert r.status_code == 405 and r.headers["content-type"] == "application/problem+json"
    assert r.json()["type"] == "/problems/method-not-allowed"


def _app(path, **kw):
    return create_app(Settings(database_url=str(path), store_retry_seconds=0, **kw))


def _until_ready(c, seconds: float = 10.0):
    """/readyz polled until 200 (the store is retried in the background)."""
    deadline = time.monotonic() + seconds
    while (r := c.get("/readyz")).status_code != 200:
        assert time.monotonic() < deadline, r.json()
        time.sleep(0.05)
    return r


def test_missing_store_then_built(tmp_path, api_store_n5):
    target = tmp_path / "later.sqlite"
    with TestClient(_app(target)) as c:
        assert c.get("/livez").status_code == 200
        r = c.get("/readyz")
        assert r.status_code == 503 and r.headers["content-type"] == "application/problem+json"
        assert r.json()["kind"] == "missing"
        assert r.json()["reason"] == "no store has been built yet"
        assert str(tmp_path) not in r.text and r.json()["request_id"] == r.headers["x-request-id"]
        r = c.post("/v1/classify", json={"points": [[0, 0], [1, 0], [0, 1]]})
        assert r.status_code == 503 and r.json()["type"] == "/problems/store-unavailable"
        shutil.copyfile(api_store_n5, target)
        assert _until_ready(c).json() == {"status": "ready", "n_values": [3, 4, 5]}
        assert c.post("/v1/classify", json={"points": [[0, 0], [1, 0], [0, 1]]}).json()["signs"] == "+"


def _tamper(path, sql):
    con = sqlite3.connect(path)
    con.execute(sql)
    con.commit()
    con.close()


@pytest.mark.parametrize(
    "sql, kind, words, logged",
    [
        ("UPDATE alembic_version SET version_num = '9999'", "schema",
         "the store has another schema version than this code (rebuild it)", "has schema version 9999"),
        ("DELETE FROM adjacencies WHERE rowid = (SELECT MIN(rowid) FROM adjacencies WHERE n = 5)", "counts",
         "the store failed its integrity check (rebuild it)", "adjacencies for n=5 has 599 rows, build_info says 600"),
        ("UPDATE strata SET witness = replace(witness, '1', '2') WHERE rowid = (SELECT MIN(rowid) FROM strata WHERE n = 4)",
         "sha256", "the store failed its integrity check (rebuild it)", "content sha256"),
    ],
)
def test_invalid_store_is_not_ready(api_store_n5, copy_store, caplog, sql, kind, words, logged):
    path = copy_store(api_store_n5)
    _tamper(path, sql)
    with TestClient(_app(path)) as c:
        r = c.get("/readyz")
        assert r.status_code == 503 and r.json()["kind"] == kind and r.json()["reason"] == words
        # the details (and the path) are in the log under the request id, not in the answer
        assert str(path.parent) not in r.text and logged not in r.text
        rid = r.json()["request_id"]
        assert rid == r.headers["x-request-id"]
        assert [rec.kind for rec in caplog.records if logged in rec.getMessage() and getattr(rec, "rid", None) == rid] == [kind]
        assert c.get("/v1/meta").status_code == 503


def test_corrupt_file_is_not_ready(tmp_path):
    path = tmp_path / "junk.sqlite"
    path.write_bytes(b"not a database" * 100)
    with TestClient(_app(path)) as c:
        r = c.get("/readyz")
        assert r.status_code == 503 and r.json()["type"] == "/problems/store-unavailable"


def test_server_never_writes_the_store(api_store_n5, copy_store):
    path = copy_store(api_store_n5)
    path.chmod(0o444)
    before = hashlib.sha256(path.read_bytes()).hexdigest()
    with TestClient(_app(path)) as c:
        assert c.get("/readyz").status_code == 200
        c.post("/v1/classify", json={"points": [[0, 0], [1, 0], [0, 1], [1, 1], [3, 2]]})
        c.get("/v1/strata/++++/neighbors")
        c.post("/v1/transitions/shortest", json={"source": {"signs": "++++"}, "target": {"signs": "----"}})
    assert hashlib.sha256(path.read_bytes()).hexdigest() == before
    assert sorted(p.name for p in path.parent.iterdir() if p.name.startswith(path.name)) == [path.name]


def test_settings_from_environment(monkeypatch, svc):
    monkeypatch.setenv("CLOTHSTRATA_MAX_POINTS", "5")
    monkeypatch.setenv("CLOTHSTRATA_PORT", "9123")
    settings = Settings()
    assert settings.max_points == 5 and settings.port == 9123
    from service.ops import Service

    app = create_app(settings, service=Service({n: a.strat for n, a in svc.atlases.items()}, limits=settings.limits()))
    with TestClient(app) as c:
        r = c.post("/v1/classify", json={"points": [[0, 0], [1, 0], [0, 1], [1, 1], [2, 3], [5, 1]]})
        assert r.status_code == 413 and r.json()["detail"] == "a configuration has at most 5 points; got 6"


def test_sample_and_frame_limits_from_environment(monkeypatch, svc):
    monkeypatch.setenv("CLOTHSTRATA_MAX_SAMPLES", "50")
    monkeypatch.setenv("CLOTHSTRATA_MAX_FRAMES", "3")
    settings = Settings()
    assert (settings.max_samples, settings.max_frames) == (50, 3)
    from service.ops import Service

    app = create_app(settings, service=Service({n: a.strat for n, a in svc.atlases.items()}, limits=settings.limits()))
    points = [[0, 0], [4, 0], [4.5, 3], [0.5, 3.2], [2, 1]]
    with TestClient(app) as c:
        limits = c.get("/v1/meta").json()["limits"]
        assert (limits["max_samples"], limits["max_frames"]) == (50, 3)
        ok = c.post("/v1/classify", json={"points": points, "noise": {"sigma": 0.01, "samples": 50, "seed": 1}})
        assert ok.status_code == 200 and ok.json()["probabilities"]["samples"] == 50
        r = c.post("/v1/classify", json={"points": points, "noise": {"sigma": 0.01, "samples": 51, "seed": 1}})
        assert r.status_code == 413 and r.json()["detail"] == "noise.samples is at most 50; got 51"
        assert c.post("/v1/trajectories/label", json={"frames": [points] * 3}).status_code == 200
        r = c.post("/v1/trajectories/label", json={"frames": [points] * 4})
        assert r.status_code == 413 and r.json()["detail"] == "a trajectory has at most 3 frames; got 4"
