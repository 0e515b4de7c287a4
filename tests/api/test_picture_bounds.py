"""Every input that feeds a picture is bounded (names, their count and length, titles, vertices),
and a drawing past its deadline really stops: it runs in a renderer process that is killed."""

from __future__ import annotations

import multiprocessing
import time

import pytest

from service.ops.deadline import WorkCancelled, WorkToken, work_token
from service.ops.pictures import MAX_NAME, MAX_PICTURE_MESHES, MAX_PICTURE_VERTICES
from service.ops.render import render_figure, shutdown_renderers


def _grid(n: int, dx: float = 0.0) -> dict:
    v = [[i / (n - 1) + dx * ((i * j) % 3), j / (n - 1)] for j in range(n) for i in range(n)]
    return {"vertices": v, "corners": [0, n - 1, n * n - 1, n * (n - 1)]}


def test_names_are_bounded(client):
    meshes = [_grid(4, 0.01 * i) for i in range(3)]
    url = "/v1/pictures/distances"
    r = client.post(url, json={"meshes": meshes, "names": ["x" * (MAX_NAME + 1)] * 3})
    assert r.status_code == 422 and r.headers["content-type"] == "application/problem+json"
    r = client.post(url, json={"meshes": meshes, "names": ["a", "b\nc", "d"]})
    assert r.status_code == 422 and "control characters" in r.json()["detail"]
    many = [_grid(4, 0.001 * i) for i in range(MAX_PICTURE_MESHES + 1)]
    r = client.post(url, json={"meshes": many})
    assert r.status_code == 413 and f"at most {MAX_PICTURE_MESHES} meshes" in r.json()["detail"]
    r = client.post(url, json={"meshes": meshes, "names": ["x" * MAX_NAME] * 3})
    assert r.status_code == 200 and r.headers["content-type"] == "image/svg+xml"


def test_zone_maps_are_bounded(client):
    side = int(MAX_PICTURE_VERTICES**0.5) + 2
    r = client.post("/v1/pictures/zones", json=_grid(side))
    assert r.status_code == 413 and f"at most {MAX_PICTURE_VERTICES:,} vertices" in r.json()["detail"]
    r = client.post("/v1/pictures/zones", json={**_grid(6), "title": "t" * 201})
    assert r.status_code == 422


def _heavy_figure():
    import numpy as np
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6, 6))
    ax = fig.add_subplot()
    rng = np.random.default_rng(0)
    for i in range(40):  # many separate scatters: minutes of SVG writing
        ax.scatter(*rng.random((2, 20_000)), s=3, gid=f"g{i}")
    return fig


def _renderers() -> list:
    return [p for p in multiprocessing.active_children() if p.name == "clothstrata-render" and p.is_alive()]


def test_a_drawing_past_its_deadline_is_killed():
    shutdown_renderers()
    fig = _heavy_figure()
    t = time.monotonic()
    with pytest.raises(WorkCancelled), work_token(WorkToken(1.0)):
        render_figure(fig, "svg", {"svg.fonttype": "none"}, {})
    assert time.monotonic() - t < 8.0  # the deadline plus pickling, not the minutes of drawing
    assert _renderers() == []  # killed, not left drawing


def test_a_renderer_draws_and_is_reused():
    from matplotlib.figure import Figure

    shutdown_renderers()
    fig = Figure(figsize=(2, 2))
    fig.add_subplot().plot([0, 1], [1, 0])
    with work_token(WorkToken(60)):
        first = render_figure(fig, "png", {}, {"metadata": {"Software": None}})
        (proc,) = _renderers()
        second = render_figure(fig, "png", {}, {"metadata": {"Software": None}})
        assert _renderers() == [proc]
    assert first == second == render_figure(fig, "png", {}, {"metadata": {"Software": None}})  # in process
    assert first[:8] == b"\x89PNG\r\n\x1a\n"
    shutdown_renderers()
    assert _renderers() == []
