"""The vertices of a JSON mesh body read straight into numpy (service.api.vertices): the same
request and the same errors as parsing the whole body, and the shortcut taken when it applies."""

from __future__ import annotations

import json
import threading
import time

import numpy as np
import pytest
from fastapi.exceptions import RequestValidationError
from hypothesis import given, settings, strategies as st

from fastapi.testclient import TestClient

from service.api import Settings, create_app
from service.api.examples import _CORNERS, _GRID
from service.api.routers.mesh import parse_json, parse_mesh_json, vertex_array
from service.api.schemas import MeshRequest
from service.api.vertices import split_vertices
from service.ops import Service
from service.ops.deadline import checkpoint


def _slow(body: bytes):
    req = parse_json(MeshRequest, body)
    return req, vertex_array(req.vertices, req.dim)


def _outcome(parse, body: bytes):
    try:
        req, v = parse(body)
    except RequestValidationError as exc:
        return "error", exc.errors()
    return req.model_dump(exclude={"vertices"}), v.tolist()


@pytest.mark.parametrize(
    "text, rows",
    [
        (json.dumps({"vertices": _GRID, "corners": _CORNERS}), _GRID),
        (json.dumps({"corners": _CORNERS, "vertices": _GRID, "kind": "sn"}, separators=(",", ":")), _GRID),
        (json.dumps({"vertices": _GRID, "corners": _CORNERS}, indent=2), _GRID),
        ('{"vertices":[[1,2],[3,4.5],[-5e-3,6E2]],"corners":[0,1,2,3]}', [[1, 2], [3, 4.5], [-5e-3, 6e2]]),
        ('{"vertices": [ [1 , 2, 0] ,[3,4, 0]\n], "corners": [0,1,2,3]}', [[1, 2, 0], [3, 4, 0]]),
        ('{"vertices": [[1, 2, 3, 0.5], [4, 5, 6, 1]], "row_format": "xyzw", "corners": [0,1,2,3]}', [[1, 2, 3, 0.5], [4, 5, 6, 1]]),
    ],
)
def test_rows_are_read_as_sent(text, rows):
    rest, v = split_vertices(text.encode())
    assert v.dtype == np.float64 and v.tolist() == rows
    assert json.loads(rest)["vertices"] == [] and {k: x for k, x in json.loads(rest).items() if k != "vertices"} == {
        k: x for k, x in json.loads(text).items() if k != "vertices"
    }


def test_flat_list_is_read_as_sent():
    flat = [x for row in _GRID for x in row]
    rest, v = split_vertices(json.dumps({"vertices": flat, "dim": 3, "corners": _CORNERS}).encode())
    assert v.shape == (36,) and v.tolist() == flat and json.loads(rest)["dim"] == 3


# bodies where the shortcut must step aside (None): the whole body is then parsed as usual
DECLINED = [
    '{"vertices": [[1, 2], [3, 4, 5]], "corners": [0,1,2,3]}',      # rows of two lengths
    '{"vertices": [[1, 2, 3], [4, 5]], "corners": [0,1,2,3]}',
    '{"vertices": [[1, 2], [3, 4, 5], [6]], "corners": [0,1,2,3]}',  # as many numbers as 3 rows of 2
    '{"vertices": [[1, 2]3, [4, 5]], "corners": [0,1,2,3]}',        # a number after a row
    '{"vertices": [[1, ]2, [4, 5]], "corners": [0,1,2,3]}',         # a number outside its row
    '{"vertices": [[1, 2] [3, 4]], "corners": [0,1,2,3]}',          # a missing comma
    '{"vertices": [[1 2, 3], [4, 5]], "corners": [0,1,2,3]}',       # two numbers in one slot
    '{"vertices": [[1,, 2], [4, 5, 6]], "corners": [0,1,2,3]}',     # an empty slot
    '{"vertices": [[1, 2], [3, 4]]], "corners": [0,1,2,3]}',        # one bracket too many
    '{"vertices": [[1, "2"], [3, 4]], "corners": [0,1,2,3]}',       # a string
    '{"vertices": [[1, true], [3, 4]], "corners": [0,1,2,3]}',      # a boolean
    '{"vertices": [[1, null], [3, 4]], "corners": [0,1,2,3]}',
    '{"vertices": [[1, NaN], [3, 4]], "corners": [0,1,2,3]}',
    '{"vertices": [[1, 1e999], [3, 4]], "corners": [0,1,2,3]}',     # infinite
    '{"vertices": [[1, +2], [3, 4]], "corners": [0,1,2,3]}',        # not JSON numbers
    '{"vertices": [[1, .5], [3, 4]], "corners": [0,1,2,3]}',
    '{"vertices": [[1, 2.], [3, 4]], "corners": [0,1,2,3]}',
    '{"vertices": [[1, 2], [3, 4]], "vertices": [[1, 2]], "corners": [0,1,2,3]}',  # the key twice
    '{"vert\\u0069ces": [[1, 2], [3, 4]], "corners": [0,1,2,3]}',  # an escaped key
    '{"vertices": [[1], [3]], "corners": [0,1,2,3]}',               # rows of 1 and of 5
    '{"vertices": [[1, 2, 3, 4, 5]], "corners": [0,1,2,3]}',
    '{"vertices": [[[1, 2]], [[3, 4]]], "corners": [0,1,2,3]}',     # three levels
    '{"vertices": [], "corners": [0,1,2,3]}',
    '{"vertices": [[]], "corners": [0,1,2,3]}',
    '{"vertices": [1, [2, 3]], "dim": 2, "corners": [0,1,2,3]}',
    '{"vertices": {"x": [1, 2]}, "corners": [0,1,2,3]}',
    '{"vertices": [[1, 2], [3, 4]]',                                # truncated
]


@pytest.mark.parametrize("text", DECLINED)
def test_shortcut_steps_aside(text):
    assert split_vertices(text.encode()) is None


@pytest.mark.parametrize(
    "text",
    DECLINED + [
        '{"vertices": [[1, 2], [3, 4]], "corners": [0,1,2,3], "kind": 5}',   # the rest is invalid
        '{"vertices": [[1, 2], [3, 4]], "corners": [0,1,2,3], "colour": "red"}',
        '{"vertices": [[1, 2], [3, 4]],, "corners": [0,1,2,3]}',
        '{"vertices": [[1, 2], [3, 4]], "corners": [0,1,2,3]} x',
        '{"vertices": [[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.2]], "dim": 3, "corners": [0,1,2,3]}',
        '{"vertices": [0, 0, 1, 0, 1, 1, 0, 1, 0.5], "corners": [0,1,2,3]}',
        '{"vertices": [0, 0, 1, 0, 1, 1, 0, 1, 0.5], "dim": 2, "corners": [0,1,2,3]}',
        '{"vertices": [0, 0, 1, 0, 1, 1, 0, 1, 0.5, 0.2], "dim": 2, "corners": [0,1,2,3]}',
        '{"kind": "vertices", "vertices": [[1, 2], [3, 4]], "corners": [0,1,2,3]}',
        '{"vertices": [[1, 12345678901234567890123], [3, -0]], "corners": [0,1,2,3]}',  # big, but a float
        '{"vertices": [[1, 1' + "9" * 400 + '], [3, 4]], "corners": [0,1,2,3]}',   # beyond the float range
        '{"vertices": [[1, 2e308], [3, 4]], "corners": [0,1,2,3]}',
        '{"kind": "x\\"vertices\\"", "vertices": [[1, 2], [3, 4]], "corners": [0,1,2,3]}',
    ],
)
def test_same_outcome_as_the_whole_parse(text):
    body = text.encode()
    assert _outcome(parse_mesh_json, body) == _outcome(_slow, body)


_number = st.one_of(
    st.integers(-10**6, 10**6).map(str),
    st.floats(allow_nan=False, allow_infinity=False, width=64).map(repr),
    st.sampled_from(["0", "-0", "1e5", "1E-5", "-2.5e+3", "1e400", "01", "1.", ".5", "+1", "-", "e5", "1e", "--1", ""]),
)
_sep = st.sampled_from(["", " ", "\n", "  ", "\t"])


@st.composite
def _mesh_texts(draw):
    # rows of numbers written in many ways, mostly valid, sometimes broken by one edit
    d = draw(st.integers(1, 5))
    n = draw(st.integers(1, 6))
    rows = [[draw(_number) for _ in range(draw(st.sampled_from([d, d, d, d - 1, d + 1])))] for _ in range(n)]
    s = draw(_sep)
    text = "[" + s + ("," + s).join("[" + s + (s + "," + s).join(r) + s + "]" for r in rows) + s + "]"
    if draw(st.booleans()):
        i = draw(st.integers(0, len(text)))
        text = text[:i] + draw(st.sampled_from(["", "[", "]", ",", " ", "1", "e", "-", '"'])) + text[i + draw(st.integers(0, 1)):]
    return '{"vertices": ' + text + ', "corners": [0, 1, 2, 3]}'


@settings(max_examples=500, deadline=None)
@given(_mesh_texts())
def test_random_bodies_same_outcome_as_the_whole_parse(text):
    body = text.encode()
    try:
        want = _outcome(_slow, body)
    except ValueError:  # the whole parse refuses it as malformed JSON: so must the shortcut path
        with pytest.raises(ValueError):
            _outcome(parse_mesh_json, body)
        return
    assert _outcome(parse_mesh_json, body) == want


def test_a_large_body_takes_the_shortcut(client):
    rng = np.random.default_rng(0)
    v = np.column_stack([rng.random((2000, 2)), np.zeros(2000)])
    v[:4, :2] = [[0, 0], [1, 0], [1, 1], [0, 1]]
    for text in (json.dumps({"vertices": v.tolist(), "corners": [0, 1, 2, 3]}),
                 json.dumps({"vertices": v.tolist(), "corners": [0, 1, 2, 3]}, separators=(",", ":"))):
        rest, got = split_vertices(text.encode())
        assert np.array_equal(got, v)
        r = client.post("/v1/mesh/distribution", content=text, headers={"content-type": "application/json"})
        assert r.status_code == 200 and r.json()["n_vertices"] == 2000
    flat = json.dumps({"vertices": v.ravel().tolist(), "dim": 3, "corners": [0, 1, 2, 3]})
    assert client.post("/v1/mesh/distribution", content=flat, headers={"content-type": "application/json"}).json() == r.json()


class _SlowMesh(Service):
    """mesh_distribution records its thread, then loops slowly, calling checkpoint() as the ops do."""

    def __init__(self, *a, **k):
        super().__init__(*a, **k)
        self.threads: list[str] = []
        self.stopped = threading.Event()

    def mesh_distribution(self, vertices, corners, *a, **k):
        self.threads.append(threading.current_thread().name)
        try:
            for _ in range(300):  # 3 s unless stopped
                checkpoint()
                time.sleep(0.01)
        except BaseException:
            self.stopped.set()
            raise
        return super().mesh_distribution(vertices, corners, *a, **k)


def test_mesh_work_runs_in_the_work_pool_under_its_deadline(svc):
    slow = _SlowMesh({n: a.strat for n, a in svc.atlases.items() if n <= 5}, limits=svc.limits)
    with TestClient(create_app(Settings(request_timeout=0.3), service=slow)) as c:
        r = c.post("/v1/mesh/distribution", json={"vertices": _GRID, "corners": _CORNERS})
        assert r.status_code == 504 and r.json()["type"] == "/problems/deadline-exceeded"
        assert slow.stopped.wait(2)
        # the route runs the work in the request's WorkPool worker itself: no second hop
        assert len(slow.threads) == 1 and slow.threads[0].startswith("clothstrata-work-")
