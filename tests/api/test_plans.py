"""POST /v1/plans/motion: plans over HTTP, judged by the exact verifier; every error named."""

from __future__ import annotations

import numpy as np
import pytest

from service.core.geometry.orientation import orientation_signs
from service.core.motion.planverify import verify_plan
from service.core.geometry.signs import encode, from_string, to_string

URL = "/v1/plans/motion"
CLOTH = [[0, 0], [4, 0], [4, 3], [0, 3], [2, 1]]


def _verify(body, points, movable=None, target_codes=None, clearance=None, plane=lambda P: P):
    """Re-check an answer exactly; ``plane`` maps the input's rows to table coordinates."""
    n = len(points)
    start = plane(np.asarray(points, dtype=np.float64))
    waypoints = [plane(np.asarray(w, dtype=np.float64)) for w in body["waypoints"]]
    crossings = [None if s["crosses"] is None else tuple(i - 1 for i in s["crosses"]["triple"]) for s in body["steps"]]
    fixed = [] if movable is None else [i for i in range(n) if i + 1 not in movable]
    verify_plan(start, waypoints, crossings, fixed=fixed, targets=target_codes, clearance=clearance)
    prev = np.asarray(points, dtype=np.float64)
    for step, w in zip(body["steps"], body["waypoints"]):
        w = np.asarray(w, dtype=np.float64)
        m = step["move"] - 1
        assert step["from"] == prev[m].tolist() and step["to"] == w[m].tolist()
        assert step["signs"] == to_string(orientation_signs(plane(w)))
        assert step["reposition"] == (step["crosses"] is None)
        prev = w
    assert body["length"] == sum(c is not None for c in crossings)
    assert body["minimal"] == (body["length"] == body["shortest"])


def test_fold_one_corner(client):
    target = "+++-+--+++"
    r = client.post(URL, json={"points": CLOTH, "target": {"signs": target}, "movable": [3]})
    assert r.status_code == 200
    body = r.json()
    _verify(body, CLOTH, [3], [encode(from_string(target))])
    assert {k: body[k] for k in ("n", "source", "target", "target_state", "length", "minimal", "shortest", "warnings")} == {
        "n": 5, "source": "+++++--+++", "target": target, "target_state": None,
        "length": 1, "minimal": True, "shortest": 1, "warnings": [],
    }
    (step,) = body["steps"]
    assert step["move"] == 3 and step["from"] == [4.0, 3.0]
    assert step["crosses"] == {"triple": [2, 3, 4], "alignment": "2-3-4"}
    assert body["start_clearance"] == pytest.approx(0.08)


@pytest.mark.parametrize("n", [4, 5, 6])
def test_random_plans_over_http(client, svc, n):
    atlas = svc.atlas(n)
    rng = np.random.default_rng(900 + n)
    for _ in range(6):
        pts = rng.normal(size=(n, 2)).round(6).tolist()
        t = int(rng.integers(atlas.n_strata))
        signs = to_string(from_string(svc._signs(atlas.codes[t], n)))
        body = client.post(URL, json={"points": pts, "target": {"signs": signs}}).json()
        _verify(body, pts, None, [int(atlas.codes[t])])
        src = atlas.index_of(encode(orientation_signs(np.array(pts))))
        assert body["shortest"] == atlas.shortest_path(src, [t]).length
        assert body["minimal"] and body["target"] == signs


def test_state_target_with_grasped_corners_clearance_and_bounds(client, svc):
    req = {"points": CLOTH, "target": {"state": "+++++++---", "kind": "sn"}, "movable": [1, 2],
           "clearance": 0.02, "bounds": [[-1, -1], [5, 4]]}
    body = client.post(URL, json=req).json()
    members = svc.atlas(5).members("sn", encode(from_string("+++++++---")))
    _verify(body, CLOTH, [1, 2], svc.atlas(5).codes[members], clearance=0.02)
    assert body["target_state"] == {"kind": "sn", "label": "+++++++---"}
    # the one-crossing way (p2 above the line p3 p4 yet below p1 p5: x > 6) leaves the table
    assert body["shortest"] == 1 and body["length"] > 1 and not body["minimal"]
    assert body["clearance"] >= 0.02
    free = client.post(URL, json={k: v for k, v in req.items() if k != "bounds"}).json()
    assert free["length"] == 1 and free["minimal"] and free["steps"][0]["to"][0] > 6
    for w in body["waypoints"]:
        assert all(-1 <= x <= 5 and -1 <= y <= 4 for x, y in w)


def test_transitions_link_to_an_executable_plan(client, svc):
    req = {"source": {"points": CLOTH}, "target": {"state": "+++++++---", "kind": "sn"}, "movable": [2, 1]}
    t = client.post("/v1/transitions/shortest", json=req).json()
    assert t["plan"] == {"href": "/v1/plans/motion", "method": "POST", "body": {
        "points": [[float(x) for x in p] for p in CLOTH], "target": {"state": "+++++++---", "kind": "sn"},
        "movable": [1, 2]}}
    p = client.post(t["plan"]["href"], json=t["plan"]["body"]).json()
    members = svc.atlas(5).members("sn", encode(from_string("+++++++---")))
    _verify(p, CLOTH, [1, 2], svc.atlas(5).codes[members])
    assert p["shortest"] == t["length"] and p["minimal"]
    t = client.post("/v1/transitions/shortest", json={"source": {"points": CLOTH}, "target": {"signs": "----------"}}).json()
    assert t["plan"]["body"]["target"] == {"signs": "----------"} and "movable" not in t["plan"]["body"]
    assert client.post(t["plan"]["href"], json=t["plan"]["body"]).json()["length"] == t["length"]


def test_3d_points_keep_their_height(client):
    pts = [[0, 0, 0.1], [4, 0, 0.0], [4, 3, 0.05], [0, 3, 0.0], [2, 1, 0.02]]
    body = client.post(URL, json={"points": pts, "target": {"signs": "+++-+--+++"}, "movable": [3]}).json()
    _verify(body, pts, [3], [encode(from_string("+++-+--+++"))], plane=lambda P: P[:, :2])
    assert body["steps"][0]["to"][2] == 0.05 and body["waypoints"][0][2][2] == 0.05
    assert body["waypoints"][0][:2] == pts[:2] and body["waypoints"][0][3:] == pts[3:]


def test_softgym_rows_come_back_in_their_frame(client):
    pts = [[0, 0.01, 0, 1], [0.4, 0.01, 0, 1], [0.4, 0.01, -0.3, 1], [0, 0.01, -0.3, 1]]
    body = client.post(URL, json={"points": pts, "up": "y", "row_format": "xyzw", "target": {"signs": "----"}}).json()
    _verify(body, pts, None, [encode(from_string("----"))], plane=lambda P: np.stack([P[:, 0], -P[:, 2]], axis=1))
    assert body["length"] == 4 and body["minimal"]
    for w in body["waypoints"]:
        assert [len(r) for r in w] == [4] * 4 and all(r[1] == 0.01 and r[3] == 1 for r in w)


def test_already_in_the_target(client):
    body = client.post(URL, json={"points": CLOTH, "target": {"signs": "+++++--+++"}}).json()
    assert (body["length"], body["steps"], body["waypoints"], body["minimal"]) == (0, [], [], True)
    assert body["clearance"] == body["start_clearance"]


def _problem(client, req, status=422):
    r = client.post(URL, json=req)
    assert r.status_code == status and r.headers["content-type"] == "application/problem+json"
    return r.json()


def test_no_plan_reasons(client):
    clockwise = to_string(orientation_signs(np.array([[0.0, 0], [0, 3], [4, 3], [4, 0], [2, 1]])))
    p = _problem(client, {"points": CLOTH, "target": {"signs": clockwise}, "movable": [5]})
    assert (p["type"], p["reason"]) == ("/problems/no-plan", "fixed-wall")
    assert p["detail"] == ("the sign of d123 differs between the source and the target, but none of points "
                           "1, 2, 3 may move")
    rect = [[0, 0], [4, 0], [4, 3], [0, 3], [2, 1]]
    trapezoid = to_string(orientation_signs(np.array([[0.0, 0], [4, 0], [3, 3], [1, 3], [2, 10]])))
    p = _problem(client, {"points": rect, "target": {"signs": trapezoid}, "movable": [5]})
    assert (p["reason"], p["detail"]) == ("no-cell", (
        "with p1, p2, p3, p4 fixed where they are, the target needs p5 in a cell that the lines through "
        "pairs of the fixed points do not bound: d145 > 0, d235 < 0 cannot hold together"))
    p = _problem(client, {"points": CLOTH, "target": {"signs": "+++-+--+++"}, "max_steps": 0})
    assert (p["reason"], p["detail"]) == ("max-steps", "the target needs at least 1 wall crossing with these "
                                          "movable points; max_steps is 0")


@pytest.mark.parametrize(
    "change, slug, detail",
    [
        ({"target": {"signs": "++++"}}, "invalid-input",
         "the target has 4 signs; the configuration has n=5 points (10 signs)"),
        ({"target": {"signs": "+-+-+-+-+-"}}, "not-realisable", None),
        ({"target": {"state": "----------", "kind": "sn"}}, "invalid-input",
         "target: ---------- is not the label of a sn state of n=5"),
        ({"target": {"state": "+++++++---", "kind": "nope"}}, "invalid-input", None),
        ({"movable": [0, 6]}, "invalid-input", "movable points are labels 1..5; got [0, 6]"),
        ({"clearance": -0.1}, "invalid-request", None),
        ({"bounds": [[0, 0], [3, 3]]}, "invalid-input",
         "the box does not contain the points: p2 = (4, 0), p3 = (4, 3)"),
        ({"bounds": [[3, 3], [0, 0]]}, "invalid-input", None),
        ({"points": [[0, 0], [4, 0], [8, 0], [0, 3], [2, 1]]}, "invalid-input", None),
    ],
)
def test_bad_input(client, change, slug, detail):
    req = {"points": CLOTH, "target": {"signs": "+++-+--+++"}, **change}
    p = _problem(client, req)
    assert p["type"] == f"/problems/{slug}"
    if detail is not None:
        assert p["detail"] == detail


# ---- the picture ----------------------------------------------------------------------------
PICTURE = "/v1/pictures/plan"


def _ids(svg: bytes) -> dict[str, list[str]]:
    import xml.etree.ElementTree as ET

    root = ET.fromstring(svg)
    out: dict[str, list[str]] = {}
    for el in root.iter():
        gid = el.get("id", "")
        head, _, tail = gid.partition("-")
        if head in ("point", "start", "move", "wall") and tail.isdigit():
            out.setdefault(head, []).append(tail)
    return out


def test_plan_picture_svg_has_one_arrow_per_step(client):
    req = {"points": CLOTH, "target": {"state": "+++++++---", "kind": "sn"}, "movable": [1, 2],
           "clearance": 0.02, "bounds": [[-1, -1], [5, 4]]}
    plan = client.post(URL, json=req).json()
    r = client.post(PICTURE, json=req)
    assert r.status_code == 200 and r.headers["content-type"] == "image/svg+xml"
    ids = _ids(r.content)
    k = len(plan["steps"])
    assert sorted(ids["move"], key=int) == [str(i) for i in range(1, k + 1)]
    assert sorted(ids["wall"], key=int) == [str(i + 1) for i, s in enumerate(plan["steps"]) if s["crosses"]]
    assert sorted(ids["point"]) == ["1", "2", "3", "4", "5"]
    assert sorted(ids["start"]) == sorted({str(s["move"]) for s in plan["steps"]})


def test_plan_picture_png_and_errors(client):
    req = {"points": CLOTH, "target": {"signs": "+++-+--+++"}, "movable": [3]}
    r = client.post(PICTURE + "?format=png", json=req)
    assert r.status_code == 200 and r.headers["content-type"] == "image/png"
    assert r.content[:8] == b"\x89PNG\r\n\x1a\n"
    r = client.post(PICTURE + "?format=gif", json=req)
    assert r.status_code == 422 and r.json()["type"] == "/problems/invalid-request"
    r = client.post(PICTURE, json={**req, "movable": [5]})
    assert r.status_code == 422 and r.json()["reason"] == "fixed-wall"
