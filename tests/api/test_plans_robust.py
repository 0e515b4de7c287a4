"""POST /v1/plans/motion under uncertainty: probabilities over HTTP, robust plans, refusals, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from service.core.geometry.signs import encode, from_string
from service.core.motion.planverify import verify_plan

URL = "/v1/plans/motion"
CLOTH = [[0, 0], [4, 0], [4, 3], [0, 3], [2, 1]]
FAR = "+++-+--+++"


def _verify(body, points, target):
    crossings = [None if s["crosses"] is None else tuple(i - 1 for i in s["crosses"]["triple"]) for s in body["steps"]]
    verify_plan(np.asarray(points, float), [np.asarray(w, float) for w in body["waypoints"]], crossings,
                targets=[encode(from_string(target))])


def test_deterministic_plans_carry_certain_probabilities(client):
    body = client.post(URL, json={"points": CLOTH, "target": {"signs": FAR}, "movable": [3]}).json()
    assert {k: body[k] for k in ("objective", "p_success", "p_start", "method", "bound")} == {
        "objective": "shortest", "p_success": 1.0, "p_start": 1.0, "method": "deterministic", "bound": 0.0}
    assert [s["p_success"] for s in body["steps"]] == [1.0]


def test_actuation_and_noise(client):
    req = {"points": CLOTH, "target": {"signs": FAR}, "movable": [3], "actuation": {"sigma": 0.2},
           "noise": {"sigma": 0.05, "samples": 4000, "seed": 3}}
    plain = client.post(URL, json=req).json()
    robust = client.post(URL, json={**req, "objective": "robust"}).json()
    for body in (plain, robust):
        _verify(body, CLOTH, FAR)
        assert 0 < body["p_success"] < 1 and body["p_success"] == pytest.approx(np.prod([s["p_success"] for s in body["steps"]]))
        assert 0 < body["p_start"] <= 1 and body["p_start_method"] == "sampled" and body["p_start_interval"] > 0
        assert "first-order" in body["method"] and body["bound"] < 1e-9 and "first order" in body["model"]
    # one movable point, one crossing: the same cell, and the robust `to` is the better one
    assert robust["objective"] == "robust" and robust["p_success"] >= plain["p_success"]
    assert robust["steps"][0]["to"] != plain["steps"][0]["to"]
    cov = client.post(URL, json={**req, "actuation": {"covariance": [[0.04, 0.01], [0.01, 0.02]]}}).json()
    assert 0 < cov["p_success"] < 1


def test_min_success_refuses_with_the_best_found(client):
    req = {"points": CLOTH, "target": {"signs": FAR}, "movable": [3], "actuation": {"sigma": 0.5},
           "objective": "robust"}
    best = client.post(URL, json=req).json()["p_success"]
    r = client.post(URL, json={**req, "min_success": 0.999})
    assert r.status_code == 422 and r.headers["content-type"] == "application/problem+json"
    p = r.json()
    assert (p["type"], p["reason"], p["step"]) == ("/problems/no-plan", "success", 1)
    assert p["best"] == pytest.approx(best) and p["p_step"] == pytest.approx(best)
    assert "min_success 0.999" in p["detail"] and "step 1 (p3)" in p["detail"]
    assert client.post(URL, json={**req, "min_success": best * 0.9}).status_code == 200


@pytest.mark.parametrize(
    "change, slug, detail",
    [
        ({"actuation": {"sigma": -0.1}}, "invalid-input", "actuation.sigma must be >= 0 (a standard deviation); got -0.1"),
        ({"actuation": {"covariance": [[1, 2], [2, 1]]}}, "invalid-input", "actuation.covariance must be positive definite"),
        ({"actuation": {"covariance": [[1, 0.2], [0.3, 1]]}}, "invalid-input", "actuation.covariance must be symmetric"),
        ({"actuation": {"sigma": 1, "covariance": [[1, 0], [0, 1]]}}, "invalid-request", "exactly one of 'sigma' and 'covariance'"),
        ({"noise": {"sigma": -1}}, "invalid-request", "sigma must be >= 0"),
        ({"min_success": 0}, "invalid-input", "min_success is a probability in (0, 1]; got 0"),
        ({"min_success": 1.5}, "invalid-input", "min_success is a probability in (0, 1]; got 1.5"),
        ({"objective": "fastest"}, "invalid-request", "'shortest' or 'robust'"),
        ({"objective": "robust"}, "invalid-input", "needs something to be robust against"),
    ],
)
def test_bad_input(client, change, slug, detail):
    r = client.post(URL, json={"points": CLOTH, "target": {"signs": FAR}, **change})
    assert r.status_code == 422 and r.headers["content-type"] == "application/problem+json"
    p = r.json()
    assert p["type"] == f"/problems/{slug}"
    text = p["detail"] + " ".join(e.get("msg", "") for e in p.get("errors", []))
    assert detail in text, p


def test_non_finite_sigma_and_actuation_without_a_target(client, svc):
    r = client.post(URL, content=b'{"points": [[0,0],[4,0],[4,3],[0,3],[2,1]], "target": {"signs": "+++-+--+++"},'
                    b' "actuation": {"sigma": NaN}}', headers={"content-type": "application/json"})
    assert r.status_code in (400, 422) and r.headers["content-type"] == "application/problem+json"
    r = client.post(URL, json={"points": CLOTH, "actuation": {"sigma": 0.1}})
    assert r.status_code == 422 and "actuation describes where a placed point of a plan lands: it needs a plan `target`" \
        in r.json()["detail"]
    from service.core.errors import InvalidInput

    with pytest.raises(InvalidInput, match="actuation describes where a placed point of a plan lands: it needs a plan target"):
        svc.plan(CLOTH, {}, actuation={"sigma": 0.1})
    with pytest.raises(InvalidInput, match="actuation.sigma must be finite"):
        svc.plan(CLOTH, {"signs": FAR}, actuation={"sigma": float("inf")})
