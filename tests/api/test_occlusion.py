"""Occluded points: `null` rows give every stored stratum consistent with the known points."""

from __future__ import annotations

from itertools import combinations

import numpy as np
import pytest

from service.core.geometry.orientation import orientation_signs
from service.core.geometry.signs import triples

HEX = [[0, 0], [4, 0], [6, 3], [4, 6], [0, 6], [-2, 3]]  # convex, counter-clockwise


def test_one_occluded_corner(client, svc):
    pts = [[0, 0], [4, 0], None, [0, 3]]
    r = client.post("/v1/classify", json={"points": pts})
    assert r.status_code == 200
    body = r.json()
    assert body["signs"] == "?+??" and body["occluded"] == [3] and body["degenerate"] == []
    # p1 p2 p4 counter-clockwise: the strata with d_124 = + are exactly those listed
    expect = sorted(s for s in (svc._signs(c, 4) for c in svc.atlas(4).codes) if s[1] == "+")
    assert body["consistent"] == expect and body["consistent_count"] == len(expect) == 7
    assert body["possible"] == {"strata": 7, "sn": 2, "sigma": 4, "cyclic": 4}
    assert body["states"] == {} and body["stratum"] is None and body["valid"] is True
    assert body["note"] == (
        "p3 occluded: 7 of 14 stored strata agree with the signs of the 3 known points; "
        "states listed are those all of them share"
    )
    assert svc.classify(pts) == body
    # in-process, a row of NaN is an occluded point too
    assert svc.classify(np.array([[0, 0], [4, 0], [np.nan, np.nan], [0, 3]], dtype=float)) == body



def test_occluded_interior_point_keeps_agreeing_states(client, svc):
    # five points in convex position and a sixth unknown: every consistent stratum's p1..p5 is sigma*
    body = client.post("/v1/classify", json={"points": HEX[:5] + [None]}).json()
    n = 6
    tri = triples(n)
    known = [t for t in range(len(tri)) if 5 not in tri[t]]
    assert all(body["signs"][t] == "+" for t in known)
    codes = svc.atlas(6).codes
    want = [svc._signs(c, 6) for c in codes if all(svc._signs(c, 6)[t] == "+" for t in known)]
    assert body["consistent"] == want and body["consistent_count"] == len(want)
    assert body["possible"]["strata"] == len(want)
    # the sixth point may lie anywhere: 51 strata, and no state of any kind is shared by all of them
    atlas = svc.atlas(6)
    idx = [atlas.index_of(c) for c in codes if svc._signs(c, 6) in set(want)]
    oracle = {kind: len({int(atlas.strat.states[kind][i]) for i in idx}) for kind in atlas.strat.states}
    assert body["possible"] == {"strata": 51, **oracle} and oracle["sn"] == 8
    assert body["states"] == {}


def test_nothing_can_be_said(client):
    body = client.post("/v1/classify", json={"points": [[0, 0], None, [1, 1], None]}).json()
    assert body["signs"] == "????" and body["consistent_count"] == 14 and body["states"] == {}
    assert body["note"] == "nothing can be said: p2, p4 occluded, and all 14 stored strata of n=4 agree with the 2 known point(s)"


def test_large_answers_are_summarised(client, svc):
    body = client.post("/v1/classify", json={"points": [[0, 0], [1, 0], None, None, None, [0, 1]]}).json()
    assert body["consistent_count"] > 1000 and len(body["consistent"]) == svc.limits.max_consistent
    assert "(the first 1000 listed)" in body["note"]


def test_occlusion_with_a_known_wall(client, svc):
    body = client.post("/v1/classify", json={"points": [[0, 0], [2, 0], [4, 0], [1, 3], None]}).json()
    assert body["signs"] == "0+++??????" and body["degenerate"] == [[1, 2, 3]]
    want = [s for s in (svc._signs(c, 5) for c in svc.atlas(5).codes) if s[1:4] == "+++"]
    assert body["consistent"] == want and len(want) == 38
    assert body["note"] == (
        "p5 occluded: 38 of 264 stored strata agree with the signs of the 4 known points; 1 known triple(s) "
        "on a wall or near one, resolved either way; states listed are those all of them share"
    )
    # three collinear known points and one unknown: nothing can be said
    body = client.post("/v1/classify", json={"points": [[0, 0], [2, 0], [4, 0], None]}).json()
    assert body["note"] == "nothing can be said: p4 occluded, and all 14 stored strata of n=4 agree with the 3 known point(s)"


def test_beyond_the_store_and_batches(client):
    body = client.post("/v1/classify", json={"points": HEX + [None]}).json()
    assert body["stored"] is False and body["possible"] == {} and body["occluded"] == [7]
    assert body["note"] == "p7 occluded, and no stored stratum exists for n=7: the store holds n = 3..6 (build n = 7 with `clothstrata build --n-max 7`)"
    batch = client.post("/v1/classify", json={"configurations": [HEX[:4], HEX[:3] + [None]]}).json()["results"]
    assert [b["signs"] for b in batch] == ["++++", "+???"]


def test_coincident_known_points_name_their_labels(client):
    r = client.post("/v1/classify", json={"points": [None, [0, 0], [1, 0], [0, 0]]})
    assert r.status_code == 422 and r.json()["pairs"] == [[2, 4]]


@pytest.mark.parametrize("hidden", [(0,), (2,), (1, 4)])
def test_consistent_contains_the_true_stratum(svc, hidden):
    rng = np.random.default_rng(sum(hidden))
    for _ in range(20):
        pts = rng.random((6, 2))
        truth = svc._signs(svc.atlas(6).codes[svc.classify_array(pts[None])["index"][0]], 6)
        masked = [None if i in hidden else p for i, p in enumerate(pts.tolist())]
        out = svc.classify(masked)
        assert truth in out["consistent"] or out["consistent_count"] > len(out["consistent"])
        known = [t for t, tr in enumerate(triples(6)) if not set(tr) & set(hidden)]
        assert all(out["signs"][t] == truth[t] for t in known)


def test_transitions_need_every_point(client):
    body = {"source": {"points": [[0, 0], [4, 0], None, [0, 3]]}, "target": {"signs": "----"}}
    r = client.post("/v1/transitions/shortest", json=body)
    assert r.status_code == 422
    assert r.json()["detail"] == "body.source: points[2] is null: occluded points are accepted by /v1/classify only"
