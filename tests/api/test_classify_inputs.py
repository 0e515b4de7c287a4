"""Real inputs: up axes, N x 4 SoftGym rows, warnings; the same over HTTP and in-process."""

from __future__ import annotations

import numpy as np
import pytest

from service.core.errors import InvalidInput


def _softgym_cloth(size: int = 8) -> np.ndarray:
    """A PyFleX particle array (N, 4): x, y, z, inverse mass; y up; lightly folded along x = 0.6."""
    xs = np.linspace(0.0, 0.7, size)
    zs = np.linspace(0.0, 0.5, size)
    rows = []
    for z in zs:  # particle index = row * size + column, as SoftGym lays out its grid
        for x in xs:
            y = 0.005 + (0.04 * (x - 0.6) if x > 0.6 else 0.0)
            rows.append([x, y, z, 1.0])
    return np.array(rows)


# seen from above (looking down y), counter-clockwise: (x, z) = (0, 0), (0, 0.5), (0.7, 0.5), (0.7, 0)
CORNERS = [0, 56, 63, 7]


def test_softgym_y_up_rows_of_four_end_to_end(client, svc):
    cloth = _softgym_cloth()
    body = {"points": cloth[CORNERS].tolist(), "up": "y", "row_format": "xyzw"}
    r = client.post("/v1/classify", json=body)
    assert r.status_code == 200
    out = r.json()
    assert out["signs"] == "++++" and out["warnings"] == [] and out["stratum"]["signs"] == "++++"
    # in-process, straight from the numpy array
    assert svc.classify(cloth[CORNERS], up="y", row_format="xyzw") == out
    # the same cloth rotated into a z-up frame gives the same signs
    zup = cloth[CORNERS][:, [0, 2, 1]] * np.array([1.0, -1.0, 1.0])
    assert svc.classify(zup)["signs"] == "++++"


def test_rows_of_four_without_row_format_is_one_clear_error(client):
    cloth = _softgym_cloth(20)  # 400 particles: still one error
    r = client.post("/v1/classify", json={"points": cloth[:40].tolist(), "up": "y"})
    assert r.status_code == 422 and r.headers["content-type"] == "application/problem+json"
    body = r.json()
    assert len(body["errors"]) == 1
    assert body["detail"] == (
        'body: points: rows of 4 numbers: pass "row_format": "xyzw" for x, y, z, w rows (SoftGym / PyFleX '
        "particles: x, y, z, inverse mass; the 4th column is ignored), or send [x, y] or [x, y, z] rows"
    )


def test_y_up_data_sent_as_z_up_warns(client):
    cloth = _softgym_cloth()
    r = client.post("/v1/classify", json={"points": cloth[[0, 9, 18, 27, 63]].tolist(), "row_format": "xyzw"})
    assert r.status_code == 200
    assert r.json()["warnings"] == [
        "the points spread 0.5 along the up axis z but only 0.004 along y: they do not lie roughly in the "
        "table plane; did you mean up: y (or -y)?"
    ]
    # the corners coincide seen along z: the 422 says so and carries the same hint
    r = client.post("/v1/classify", json={"points": cloth[CORNERS].tolist(), "row_format": "xyzw"})
    assert r.status_code == 422 and r.json()["pairs"] == [[1, 2], [3, 4]]
    assert r.json()["detail"].endswith("did you mean up: y (or -y)?")


@pytest.mark.parametrize(
    "extra, detail",
    [
        ({"up": "w"}, "body.up: Input should be 'z', 'y', 'x', '-z', '-y' or '-x'"),
        ({"up": "y", "normal": [0, 1, 0]}, "body: give 'up' or 'normal', not both"),
        ({"row_format": "xy"}, "body: points: row_format xy means rows of 2 numbers; got rows of 3"),
    ],
)
def test_bad_frames_are_422(client, extra, detail):
    r = client.post("/v1/classify", json={"points": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], **extra})
    assert r.status_code == 422 and r.json()["detail"] == detail


def test_2d_points_refuse_another_up(client):
    r = client.post("/v1/classify", json={"points": [[0, 0], [1, 0], [0, 1]], "up": "y"})
    assert r.status_code == 422
    assert r.json()["detail"] == "'up' and 'normal' apply to 3D points; 2D points are already in the table plane"
    assert client.post("/v1/classify", json={"points": [[0, 0], [1, 0], [0, 1]], "up": "z"}).json()["signs"] == "+"


def test_transitions_take_up_and_row_format(client):
    cloth = _softgym_cloth()
    body = {
        "source": {"points": cloth[CORNERS].tolist(), "up": "y", "row_format": "xyzw"},
        "target": {"signs": "----"},
    }
    r = client.post("/v1/transitions/shortest", json=body)
    assert r.status_code == 200 and r.json()["path"][0]["signs"] == "++++"


def test_classify_array_3d_and_strings(svc):
    cloth = _softgym_cloth()
    batch = np.stack([cloth[CORNERS], cloth[CORNERS[::-1]]])
    out = svc.classify_array(batch, up="y", row_format="xyzw", strings=True)
    assert out["strings"] == ["++++", "----"]
    assert out["state_strings"]["sigma"] == ["++++", "----"]
    assert out["index"].tolist() == [svc.atlas(4).index_of(0), svc.atlas(4).index_of(15)]
    with pytest.raises(InvalidInput, match='pass "row_format": "xyzw"'):
        svc.classify_array(batch)
    assert (svc.classify_array(batch[..., :3], up="y")["signs"] == out["signs"]).all()


def test_batches_with_up_and_row_format_answer_as_one_by_one(svc, client):
    rng = np.random.default_rng(5)
    flat = rng.random((30, 5, 4)) * np.array([1.0, 0.02, 1.0, 1.0])  # y up: small spread along y
    steep = rng.random((10, 5, 4))  # no plane: warnings
    batch = np.concatenate([flat, steep]).tolist()
    for up in ("y", "-y", "z", None):
        one = [svc.classify(c, up=up, row_format="xyzw") for c in batch]
        assert svc.classify_many(batch, up=up, row_format="xyzw") == one
    assert sum(bool(a["warnings"]) for a in one) >= 30  # the y-up cloths seen along z all warn
    r = client.post("/v1/classify", json={"configurations": batch, "up": "y", "row_format": "xyzw"})
    assert r.json()["results"] == [svc.classify(c, up="y", row_format="xyzw") for c in batch]
