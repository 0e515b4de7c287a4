"""POST /v1/classify: exact bodies, tolerance, batches, n beyond the store, 3D input."""

from __future__ import annotations

from fractions import Fraction
from itertools import combinations

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from api_helpers import pop_witness

ALL_PLUS_4 = {"sn": "++++", "sigma": "++++", "cyclic": "++++"}


def test_square_is_sigma_star(client):
    r = client.post("/v1/classify", json={"points": [[0, 0], [4, 0], [4, 3], [0, 3]]})
    assert r.status_code == 200 and r.headers["content-type"] == "application/json"
    body = r.json()
    pop_witness(body["stratum"], "++++")
    assert body == {
        "n": 4,
        "signs": "++++",
        "degenerate": [],
        "degenerate_count": 0,
        "stored": True,
        "stratum": {"n": 4, "signs": "++++", "minus_count": 0, "degree": 4, "internal": False, "states": ALL_PLUS_4},
        "consistent": ["++++"],
        "consistent_count": 1,
        "states": ALL_PLUS_4,
        "possible": {"strata": 1, "sn": 1, "sigma": 1, "cyclic": 1},
        "valid": True,
        "note": None,
        "warnings": [],
        "occluded": [],
        "probabilities": None,
    }


def test_internal_point_and_states(client):
    r = client.post("/v1/classify", json={"points": [[0, 0], [4, 0], [0, 4], [1, 1]]})
    body = r.json()
    pop_witness(body["stratum"], "++-+")
    assert body["signs"] == "++-+"
    assert body["stratum"] == {
        "n": 4,
        "signs": "++-+",
        "minus_count": 1,
        "degree": 3,
        "internal": True,
        "states": {"sn": "+++-", "sigma": "+++-", "cyclic": "+++-"},
    }


def test_exact_zero_lists_both_resolutions(client):
    r = client.post("/v1/classify", json={"points": [[0, 0], [4, 0], [4, 3], [0, 3], [2, 0]]})
    assert r.json() == {
        "n": 5,
        "signs": "++++0--+++",
        "degenerate": [[1, 2, 5]],
        "degenerate_count": 1,
        "stored": True,
        "stratum": None,
        "consistent": ["+++++--+++", "++++---+++"],
        "consistent_count": 2,
        "states": {},
        "possible": {"strata": 2, "sn": 2, "sigma": 2, "cyclic": 2, "gamma_mn_4": 2, "gamma_nm_4": 2},
        "valid": True,
        "note": "1 triple(s) lie on a wall; 2 stored strata resolve them; states listed are those all of them share",
        "warnings": [],
        "occluded": [],
        "probabilities": None,
    }


def test_tolerance_marks_near_walls(client):
    pts = [[0, 0], [4, 0], [4, 3], [0, 3], [2, 0.001]]
    exact = client.post("/v1/classify", json={"points": pts}).json()
    assert exact["degenerate"] == [] and exact["signs"] == "+++++--+++"
    near = client.post("/v1/classify", json={"points": pts, "tolerance": 0.01}).json()
    assert near["signs"] == "+++++--+++"
    assert near["degenerate"] == [[1, 2, 5]]
    assert near["stratum"] is None
    assert near["consistent"] == ["+++++--+++", "++++---+++"]
    assert near["note"].startswith("1 triple(s) lie on a wall or within 0.01 x the points' diagonal of one; 2 stored strata")


def test_batch(client):
    r = client.post(
        "/v1/classify", json={"configurations": [[[0, 0], [1, 0], [0, 1]], [[0, 0], [0, 1], [1, 0]]]}
    )
    assert [x["signs"] for x in r.json()["results"]] == ["+", "-"]
    assert [x["states"] for x in r.json()["results"]] == [
        {"sn": "+", "sigma": "+", "cyclic": "+"},
        {"sn": "+", "sigma": "-", "cyclic": "-"},
    ]


def test_batch_error_names_the_configuration(client):
    r = client.post("/v1/classify", json={"configurations": [[[0, 0], [1, 0], [0, 1]], [[0, 0], [0, 0], [1, 0]]]})
    assert r.status_code == 422
    assert r.json()["detail"] == "configurations[1]: coincident points: p1 = p2"
    assert r.json()["pairs"] == [[1, 2]]


def test_beyond_the_store(client):
    pts = [[0, 0], [6, 0], [7, 4], [3, 7], [-1, 4], [2, 2], [4, 3]]
    body = client.post("/v1/classify", json={"points": pts}).json()
    assert body["n"] == 7 and body["stored"] is False and body["stratum"] is None
    assert len(body["signs"]) == 35 and body["valid"] is True
    assert body["note"] == "no stored stratum exists for n=7: the store holds n = 3..6 (build n = 7 with `clothstrata build --n-max 7`)"
    # the S_n label is the lowest relabelling: relabel the points and it must not change
    again = client.post("/v1/classify", json={"points": pts[::-1]}).json()
    assert again["states"] == body["states"] and again["signs"] != body["signs"]
    assert set(body["states"]) == {"sn"}
    nine = client.post("/v1/classify", json={"points": [[i, i * i] for i in range(9)]}).json()
    assert nine["states"] == {} and nine["valid"] is True and nine["signs"] == "+" * 84


def test_3d_projection_and_normal(client):
    flat = [[0, 0, 5], [4, 0, -1], [4, 3, 2], [0, 3, 0]]
    assert client.post("/v1/classify", json={"points": flat}).json()["signs"] == "++++"
    below = client.post("/v1/classify", json={"points": flat, "normal": [0, 0, -1]}).json()
    assert below["signs"] == "----"  # seen from below, the order is clockwise
    r = client.post("/v1/classify", json={"points": [[0, 0, 0], [1, 0, 0], [0, 0, 1]], "normal": [0, 1, 0]})
    assert r.status_code == 200 and r.json()["degenerate"] == []
    r = client.post("/v1/classify", json={"points": [[0, 0, 0], [1, 0, 0], [2, 0, 1]]})
    assert r.json()["signs"] == "0"  # all on the x axis when seen from above
    assert r.json()["degenerate"] == [[1, 2, 3]] and r.json()["consistent"] == ["+", "-"]


def test_coincident_after_projection(client):
    r = client.post("/v1/classify", json={"points": [[0, 0, 0], [1, 0, 0], [0, 0, 1]], "normal": [0, 0, 1]})
    assert r.status_code == 422 and r.json()["pairs"] == [[1, 3]]
    assert r.json()["detail"] == (
        "coincident points: p1 = p3 (after projection onto the table plane); the points spread 1 along the up "
        "axis z but only 0 along y: they do not lie roughly in the table plane; did you mean up: y (or -y)?"
    )


def _oracle_signs(pts):
    out = []
    n = len(pts)
    for k in range(2, n):
        for i, j in combinations(range(k), 2):
            (ax, ay), (bx, by), (cx, cy) = ([Fraction(v) for v in pts[x]] for x in (i, j, k))
            d = (ax - cx) * (by - cy) - (ay - cy) * (bx - cx)
            out.append("+" if d > 0 else "-" if d < 0 else "0")
    return "".join(out)


coord = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False) | st.integers(-(10**6), 10**6)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(st.tuples(coord, coord).map(list), min_size=3, max_size=6, unique_by=lambda p: (float(p[0]), float(p[1]))))
def test_signs_match_exact_oracle(client, pts):
    body = client.post("/v1/classify", json={"points": pts}).json()
    assert body["signs"] == _oracle_signs(pts)
    if "0" not in body["signs"]:
        assert body["stratum"]["signs"] == body["signs"]
        assert body["consistent"] == [body["signs"]]
