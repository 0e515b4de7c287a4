"""The vectorised batch classify: the same answers and errors as classifying one by one."""

from __future__ import annotations

import numpy as np
import pytest

from service.api.routers import reply
from service.api.routers.classify import _batch_reply
from service.api.schemas import ClassifyBatch
from service.core.errors import CoincidentPoints, InvalidInput
from service.core.geometry.orientation import near_walls
from service.ops import PayloadTooLarge


def _mixed_batch() -> list:
    rng = np.random.default_rng(11)
    out: list = []
    out += rng.random((40, 6, 2)).tolist()  # generic n = 6
    grid = np.stack(np.meshgrid(range(-3, 4), range(-3, 4)), -1).reshape(-1, 2).astype(float)
    out += [grid[rng.choice(49, 5, replace=False)].tolist() for _ in range(40)]  # many exact walls
    out += rng.random((20, 4, 3)).tolist()  # 3D, projected
    out.append([[0, 0], [4, 0], [4, 3], [0, 3], [2, 0]])  # on a wall
    out.append([[0, 0], [6, 0], [7, 4], [3, 7], [-1, 4], [2, 2], [4, 3]])  # n = 7, beyond the store
    out.append([[0.1, 0.1], [0.2, 0.2], [0.3, 0.30000000000000004], [1, 0]])  # near-degenerate, exact
    out.append([[0, 0], [1e-310, 0], [0, 3e-320]])  # subnormal
    return out


def test_same_answers_as_one_by_one(svc):
    batch = _mixed_batch()
    kinds = [type(k) for k in svc.classify_keys(batch)]
    assert kinds.count(tuple) > 60 and kinds.count(dict) > 10  # both paths are exercised
    assert svc.classify_many(batch) == [svc.classify(c) for c in batch]
    for tol in (0.01, 0.3):
        assert svc.classify_many(batch, tol) == [svc.classify(c, tol) for c in batch]


def test_same_answers_with_a_normal(svc):
    rng = np.random.default_rng(3)
    batch = rng.random((30, 5, 3)).tolist()
    for normal in ([0, 0, 2], [1, 2, 3], [0, 0, -1]):
        assert svc.classify_many(batch, 0.0, normal) == [svc.classify(c, 0.0, normal) for c in batch]


def test_keys_name_stored_strata(svc):
    keys = svc.classify_keys([[[0, 0], [4, 0], [4, 3], [0, 3]], [[0, 0], [4, 0], [4, 3], [0, 3], [2, 0]]])
    atlas = svc.atlas(4)
    assert keys[0] == (4, atlas.strat.index_of(0))  # the all-`+` stratum has code 0
    assert isinstance(keys[1], dict) and keys[1]["degenerate"] == [[1, 2, 5]]


def test_answers_are_fresh_dicts(svc):
    a, b = svc.classify_many([[[0, 0], [1, 0], [0, 1]]] * 2)
    a["stratum"]["states"]["sn"] = "changed"
    a["stratum"]["witness"][0][0] = 99
    assert b == svc.classify([[0, 0], [1, 0], [0, 1]])


@pytest.mark.parametrize(
    "bad, exc, message",
    [
        ([[0, 0], [0, 0], [1, 0]], CoincidentPoints, "configurations[2]: coincident points: p1 = p2"),
        ([[0, 0], [1, 0]], InvalidInput, "configurations[2]: a configuration needs at least 3 points; got 2"),
        ([[0, 0, 1], [3, 3, 1], [0, 0, 2]], CoincidentPoints, "configurations[2]: coincident points: p1 = p3 (after projection onto the table plane)"),
        ([[i, i * i] for i in range(65)], PayloadTooLarge, "configurations[2]: a configuration has at most 64 points; got 65"),
    ],
)
def test_first_error_names_its_index(svc, bad, exc, message):
    good = [[0, 0], [1, 0], [0, 1]]
    with pytest.raises(exc) as info:
        svc.classify_many([good, good, bad, good, [[0, 0], [0, 0], [0, 0]]])
    assert str(info.value.args[0]) == message


def test_integer_arrays_stay_exact(svc):
    big = 2**60
    conf = np.asarray([[[0, 0], [big, 1], [2 * big, 2 + 1], [0, 1]]], dtype=np.int64)  # float would make 0s
    assert svc.classify_many(conf) == [svc.classify(conf[0])]
    assert svc.classify_many(conf)[0]["degenerate"] == []


def test_batched_near_walls_equal_one_by_one():
    rng = np.random.default_rng(7)
    pts = rng.random((200, 6, 2))
    pts[:, 5] = pts[:, 0] + rng.random((200, 1)) * (pts[:, 1] - pts[:, 0]) + rng.normal(size=(200, 2)) * 1e-3
    batched = near_walls(pts, 1e-3)
    assert batched.shape == (200, 20)
    assert (batched == np.stack([near_walls(p, 1e-3) for p in pts])).all()
    assert 0 < batched.sum() < batched.size


def test_route_bytes_equal_the_plain_reply(svc):
    batch = _mixed_batch()
    assert _batch_reply(svc, svc.classify_keys(batch)).body == reply(ClassifyBatch, {"results": svc.classify_many(batch)}).body
    assert _batch_reply(svc, []).body == b'{"results":[]}'


def test_http_batch_of_1000(client, svc):
    batch = np.random.default_rng(5).random((1000, 6, 2)).tolist()
    r = client.post("/v1/classify", json={"configurations": batch})
    assert r.status_code == 200
    assert r.json() == {"results": [svc.classify(c) for c in batch]}
