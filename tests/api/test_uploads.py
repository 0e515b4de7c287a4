"""Hostile and unlucky mesh uploads over HTTP: decompression bombs (multipart and raw bodies)
answered 4xx fast and in little memory, and a full temporary directory (never touched by a
body within the limit; where it is, a 507 problem and no traceback)."""

from __future__ import annotations

import errno
import logging
import tempfile
import time
import tracemalloc
import zipfile

import pytest
from fastapi.testclient import TestClient

from bomb_files import MiB, bzip2_of, deflate_zeros, npy_header, npz
from service.api import Settings, create_app
from service.ops import Service

URL = "/v1/mesh/distribution/file"


@pytest.fixture(scope="module")
def bombs():
    junk = bzip2_of(npy_header((134217728, 2)), 4 * MiB)
    zeros = deflate_zeros(npy_header((64 * MiB, 2)), 256 * MiB)  # 1 GiB declared, 256 MiB inflated
    return {
        "junk": npz([("junk.npy", zipfile.ZIP_BZIP2, *junk)]),
        "zeros": npz([("vertices.npy", zipfile.ZIP_DEFLATED, *zeros)]),
    }


def _timed(fn):
    tracemalloc.start()
    t = time.monotonic()
    try:
        r = fn()
    finally:
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
    return r, time.monotonic() - t, peak / MiB


@pytest.mark.parametrize("how", ["multipart", "raw"])
def test_npz_bombs_are_refused_fast_in_little_memory(client, bombs, how):
    for name, status, words in (("junk", 422, "needs an array named 'vertices'"), ("zeros", 413, "67,108,864 rows")):
        body = bombs[name]
        if how == "multipart":
            send = lambda: client.post(URL, files={"file": (f"{name}.npz", body)}, data={"corners": "auto"})  # noqa: E731
        else:
            send = lambda: client.post(URL, content=body, headers={"content-type": "application/x-npz"})  # noqa: E731
        r, seconds, peak = _timed(send)
        assert r.status_code == status and r.headers["content-type"] == "application/problem+json", r.text
        assert words in r.json()["detail"]
        assert seconds < 10 and peak < 40, (seconds, peak)  # memory tells the fix apart; time only on a loaded machine


def test_a_ply_declaring_a_billion_vertices_is_413(client):
    ply = b"ply\nformat ascii 1.0\nelement vertex 1000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 0 0\n"
    r = client.post(URL, content=ply, headers={"content-type": "model/ply"})
    assert r.status_code == 413 and "1,000,000,000 vertices" in r.json()["detail"]


def _obj(rows: int) -> bytes:
    side = int(rows**0.5)
    lines = [f"v {i / side:.6f} {j / side:.6f} 0.000000" for j in range(side) for i in range(side)]
    return ("\n".join(lines) + "\n").encode()


@pytest.fixture
def full_tmp(monkeypatch):
    """Every temporary file the process opens is /dev/full: writes fail with ENOSPC."""

    def full(*a, **k):
        return open("/dev/full", "w+b")

    monkeypatch.setattr(tempfile, "TemporaryFile", full)
    monkeypatch.setattr(tempfile, "NamedTemporaryFile", full)


def test_an_upload_within_the_body_limit_never_touches_the_disk(client, full_tmp):
    obj = _obj(70_000)
    assert 1.5 * MiB < len(obj) < 3 * MiB  # beyond Starlette's 1 MiB spool
    r = client.post(URL, files={"file": ("cloth.obj", obj)}, data={"corners": "0,263,69695,69432"})
    assert r.status_code in (200, 422), r.text
    assert r.status_code == 200 or r.json()["type"] != "/problems/internal-error"


class FullDisk(Service):
    def mesh_distribution(self, *a, **k):
        raise OSError(errno.ENOSPC, "No space left on device")


def test_a_full_disk_is_507_without_a_traceback(svc, caplog):
    full = FullDisk({n: a.strat for n, a in svc.atlases.items()}, limits=svc.limits)
    with TestClient(create_app(Settings(), service=full)) as c, caplog.at_level(logging.INFO):
        r = c.post(URL, content=_obj(100), headers={"content-type": "model/obj"}, params={"corners": "0,9,99,90"})
    assert r.status_code == 507 and r.headers["content-type"] == "application/problem+json"
    body = r.json()
    assert body["type"] == "/problems/insufficient-storage" and body["request_id"] == r.headers["x-request-id"]
    assert "out of disk space" in body["detail"]
    assert not [rec for rec in caplog.records if rec.exc_info], "a full disk is no bug: no traceback"
