"""POST /v1/trajectories/label and /v1/trajectories/mesh: the same answers as in-process; bad input."""

from __future__ import annotations

import numpy as np
import pytest

from service.api.examples import MESH, MESH_TRAJECTORY

OVER_EDGE = {"frames": [[[0, 0], [4, 0], [4, 3], [1, 2]], [[0, 0], [4, 0], [4, 3], [3, -2]]], "times": [0.0, 2.0]}


def test_corner_over_an_edge(client, svc):
    r = client.post("/v1/trajectories/label", json=OVER_EDGE)
    assert r.status_code == 200
    body = r.json()
    assert body == svc.label_trajectory(OVER_EDGE["frames"], OVER_EDGE["times"])
    assert [f["signs"] for f in body["frames"]] == ["++++", "+--+"]
    assert body["frames"][0]["states"] == {"sn": "++++", "sigma": "++++", "cyclic": "++++"}
    assert body["events"] == [
        {
            "t": 5 / 11, "frame": 0, "triple": [1, 3, 4], "alignment": "1-4-3", "kind": "cross",
            "before": "++++", "after": "++-+", "simultaneous": False, "adjacent": True, "codimension2": False,
            "states_changed": {k: {"before": "++++", "after": "+++-"} for k in ("sn", "sigma", "cyclic")},
        },
        {
            "t": 1.0, "frame": 0, "triple": [1, 2, 4], "alignment": "1-4-2", "kind": "cross",
            "before": "++-+", "after": "+--+", "simultaneous": False, "adjacent": True, "codimension2": False,
            "states_changed": {
                "sn": {"before": "+++-", "after": "++++"},
                "sigma": {"before": "+++-", "after": "++--"},
                "cyclic": {"before": "+++-", "after": "++--"},
            },
        },
    ]
    assert body["summary"] == {"frames": 2, "events": 2, "simultaneous": 0, "codimension2": 0, "touches": 0}
    assert body["warnings"] == []


def test_every_event_of_a_random_walk_is_a_stored_adjacency_or_flagged(svc):
    rng = np.random.default_rng(4)
    walk = np.cumsum(rng.normal(0, 0.15, (300, 6, 2)), axis=0) + rng.random((1, 6, 2)) * 3
    out = svc.label_trajectory(walk)
    assert out["summary"]["events"] > 50
    for e, f in zip(out["events"], out["events"][1:]):
        assert (e["frame"], e["t"]) <= (f["frame"], f["t"])
    for e in out["events"]:
        if not e["simultaneous"]:
            assert e["adjacent"] is True and e["codimension2"] is False
            diff = [i for i, (a, b) in enumerate(zip(e["before"], e["after"])) if a != b]
            assert len(diff) == 1
    # the signs after the last event are those of the last frame
    assert out["events"][-1]["after"] == out["frames"][-1]["signs"]


def test_simultaneous_crossings_are_flagged_as_codimension_2(client):
    body = {"frames": [[[0, 1], [1, 1], [5, 0], [6, 0]], [[0, -1], [1, -1], [5, 0], [6, 0]]]}
    out = client.post("/v1/trajectories/label", json=body).json()
    assert [(e["t"], e["simultaneous"], e["codimension2"], e["adjacent"]) for e in out["events"]] == [(0.5, True, True, False)] * 4
    assert {e["after"] for e in out["events"]} == {out["frames"][1]["signs"]}


def test_softgym_frames_with_y_up(client):
    frames = [[[0, 0.01, 0, 1], [0, 0.01, 0.5, 1], [0.7, 0.01, 0.5, 1], [0.3, 0.01, 0.2, 1]],
              [[0, 0.01, 0, 1], [0, 0.01, 0.5, 1], [0.7, 0.01, 0.5, 1], [0.3, 0.01, 0.7, 1]]]
    out = client.post("/v1/trajectories/label", json={"frames": frames, "up": "y", "row_format": "xyzw"}).json()
    # seen from above (down y), p4 moves from beside the diagonal p1 p3 across it and then across p2 p3
    assert [f["signs"] for f in out["frames"]] == ["++++", "++--"]
    assert [(e["triple"], e["alignment"]) for e in out["events"]] == [([1, 3, 4], "1-4-3"), ([2, 3, 4], "2-4-3")]
    assert out["warnings"] == []


def test_mesh_trajectory(client, svc):
    body = MESH_TRAJECTORY["fold_in_three_frames"]["value"]
    r = client.post("/v1/trajectories/mesh", json=body)
    assert r.status_code == 200
    out = r.json()
    per = [svc.mesh_distribution(np.asarray(f)[:, :2], body["corners"], "sn") for f in body["frames"]]
    assert out["labels"] == per[0]["labels"]
    assert [f["counts"] for f in out["frames"]] == [d["counts"] for d in per]
    assert out["changes"] == [f for f in (1, 2) if per[f]["counts"] != per[f - 1]["counts"]] and out["changes"]
    flat = MESH["flat_grid"]["value"]
    still = client.post("/v1/trajectories/mesh", json={"frames": [flat["vertices"]] * 3, "corners": flat["corners"]}).json()
    assert still["changes"] == []


@pytest.mark.parametrize(
    "body, detail",
    [
        ({"frames": [[[0, 0], [1, 0], [0, 1]], [[0, 0], [1, 0]]]},
         "body: frames[1] has 2 points; frames[0] has 3: every frame holds the same labelled points"),
        ({"frames": [[[0, 0], [1, 0], [0, 1]], [[0, 0], [1, 0], [0, 1]]], "times": [0, 0]},
         "body: times must be strictly increasing; times[1] = 0.0 <= times[0] = 0.0"),
        ({"frames": [[[0, 0], [1, 0], [0, 1]]], "times": [0, 1]}, "body: times has 2 entries; there are 1 frames"),
        ({"frames": [[[0, 0], [1, 0], None]]},
         "body: frames[0][2] is null: occluded points are accepted by /v1/classify only"),
        ({"frames": [[[0, 0, 0, 1], [1, 0, 0, 1], [0, 1, 0, 1]]]},
         'body: frames[0]: rows of 4 numbers: pass "row_format": "xyzw" for x, y, z, w rows (SoftGym / PyFleX '
         "particles: x, y, z, inverse mass; the 4th column is ignored), or send [x, y] or [x, y, z] rows"),
        ({"frames": [[[0, 0], [1, 0], [0, 1]], [[0, 0, 0], [1, 0, 0], [0, 1, 0]]]},
         "body: frames: every point must have the same number of coordinates; got [2, 3]"),
        ({"frames": [[[0, 0, 0], [1, 0, 0], [0, 1, 0]]], "up": "q"},
         "body.up: Input should be 'z', 'y', 'x', '-z', '-y' or '-x'"),
        ({"frames": [[[0, 0], [1, 0]]]}, "a configuration needs at least 3 points; got 2"),
        ({"frames": []}, "body.frames: expected at least 1 items; got 0"),
    ],
)
def test_bad_trajectories(client, body, detail):
    r = client.post("/v1/trajectories/label", json=body)
    assert r.status_code == 422 and r.headers["content-type"] == "application/problem+json"
    assert r.json()["detail"] == detail


def test_in_process_errors_say_what_to_change(svc):
    from service.core.errors import InvalidInput
    from service.ops import PayloadTooLarge

    with pytest.raises(InvalidInput, match=r"frames\[1\]\[0\] is null"):
        svc.label_trajectory([[[0, 0], [1, 0], [0, 1]], [None, [1, 0], [0, 1]]])
    with pytest.raises(InvalidInput, match=r"times must be strictly increasing; times\[2\] = 1.0 <= times\[1\] = 5.0"):
        svc.label_trajectory(np.zeros((3, 3, 2)) + np.eye(3, 2), [0, 5, 1])
    with pytest.raises(InvalidInput, match=r"frames\[1\] has 4 points; frames\[0\] has 3"):
        svc.label_trajectory([[[0, 0], [1, 0], [0, 1]], [[0, 0], [1, 0], [0, 1], [1, 1]]])
    with pytest.raises(PayloadTooLarge, match="a trajectory has at most 100000 frames"):
        svc.label_trajectory(np.zeros((100_001, 3, 2)))


def test_beyond_the_store_and_large_n(svc):
    from service.ops import PayloadTooLarge

    rng = np.random.default_rng(1)
    ten = np.cumsum(rng.normal(0, 0.2, (20, 10, 2)), axis=0)  # n = 10: 120 signs, beyond 63-bit codes
    out = svc.label_trajectory(ten)
    assert out["stored"] is False and len(out["frames"][0]["signs"]) == 120
    assert all(e["adjacent"] is None and e["states_changed"] == {} for e in out["events"]) and out["events"]
    assert out["events"][-1]["after"] == out["frames"][-1]["signs"]
    with pytest.raises(PayloadTooLarge, match="a trajectory of 64 points has at most 96 frames"):
        svc.label_trajectory(np.zeros((100, 64, 2)))
