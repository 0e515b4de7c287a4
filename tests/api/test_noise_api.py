"""POST /v1/classify with noise: probabilities of strata and states, and bad noise as 4xx."""

from __future__ import annotations

import pytest

PTS = [[0, 0], [4, 0], [4, 3], [0, 3], [1, 2], [3, 1]]


def test_noise_over_http_is_the_in_process_answer(client, svc):
    body = {"points": PTS, "noise": {"sigma": 0.3, "samples": 4000, "seed": 7}}
    r = client.post("/v1/classify", json=body)
    assert r.status_code == 200
    out = r.json()
    assert out == svc.classify(PTS, noise=body["noise"])
    p = out["probabilities"]
    assert p["method"] == "sampled" and p["samples"] == 4000 and p["seed"] == 7
    assert p["interval"] == pytest.approx(1.959963984540054 * 0.5 / 4000**0.5, rel=1e-15)
    assert abs(sum(x["p"] for x in p["strata"]) + p["wall"] - 1.0) < 1e-12
    assert [x["p"] for x in p["strata"]] == sorted((x["p"] for x in p["strata"]), reverse=True)
    assert p["strata_count"] == len(p["strata"]) and p["most_likely"] == p["strata"][0]["signs"]
    assert p["reported"] == out["signs"] and p["p_wrong"] == pytest.approx(1 - p["p_reported"], abs=1e-15)
    assert p["p_reported"] == next(x["p"] for x in p["strata"] if x["signs"] == out["signs"])
    for kind, states in p["states"].items():
        assert abs(sum(x["p"] for x in states) + p["wall"] - 1.0) < 1e-12, kind
    # reproducible: the same seed, the same answer; another seed, another sample
    assert client.post("/v1/classify", json=body).json() == out
    other = client.post("/v1/classify", json={**body, "noise": {**body["noise"], "seed": 8}}).json()
    assert other["probabilities"]["strata"] != p["strata"]


def test_per_point_sigma_and_covariances(client):
    per_point = client.post("/v1/classify", json={"points": PTS, "noise": {"sigma": [0, 0, 0, 0, 0, 0.5]}}).json()
    p = per_point["probabilities"]
    # only p6 moves: every stratum reached keeps the signs of p1..p5
    assert {x["signs"][:10] for x in p["strata"]} == {per_point["signs"][:10]}
    cov = [[[1e-6, 0.0], [0.0, 1e-6]]] * 6  # sigma 0.001: far from every wall
    q = client.post("/v1/classify", json={"points": PTS, "noise": {"sigma": cov, "samples": 1000}}).json()
    assert q["probabilities"]["strata"] == [{"signs": q["signs"], "p": 1.0}] and q["probabilities"]["p_wrong"] == 0.0


def test_no_noise_is_exact(client):
    out = client.post("/v1/classify", json={"points": PTS, "noise": {"sigma": 0}}).json()
    assert out["probabilities"]["method"] == "exact" and out["probabilities"]["interval"] == 0.0
    assert out["probabilities"]["strata"] == [{"signs": out["signs"], "p": 1.0}]
    wall = client.post("/v1/classify", json={"points": [[0, 0], [1, 0], [2, 0]], "noise": {"sigma": 0}}).json()
    assert wall["probabilities"]["wall"] == 1.0 and wall["probabilities"]["strata"] == []
    assert wall["probabilities"]["reported"] is None and wall["probabilities"]["p_wrong"] is None


@pytest.mark.parametrize(
    "body, status, detail",
    [
        ({"points": PTS, "noise": {"sigma": -0.1}}, 422,
         "body.noise.sigma: sigma must be >= 0 (a standard deviation in the input's units); got -0.1"),
        ({"points": PTS, "noise": {"sigma": [0.1, 0.1, -1, 0.1, 0.1, 0.1]}}, 422,
         "body.noise.sigma: sigma must be >= 0 (standard deviations); p3 has -1"),
        ({"points": PTS, "noise": {"sigma": [0.1, 0.1]}}, 422, "noise.sigma has 2 entries; the configuration has 6 points"),
        ({"points": PTS, "noise": {"sigma": [[[1, 2], [2, 1]]] * 6}}, 422,
         "the covariance of p1 must be positive semi-definite (a >= 0, d >= 0, ad - b^2 >= 0); got [[1.0, 2.0], [2.0, 1.0]]"),
        ({"points": PTS, "noise": {"sigma": "big"}}, 422,
         "body.noise.sigma: sigma is a number, a list of one number per point, or a list of one 2x2 covariance [[a, b], [b, d]] per point"),
        ({"points": PTS, "noise": {"sigma": 0.1, "samples": 0}}, 422, "body.noise.samples: Input should be greater than or equal to 1"),
        ({"points": PTS, "noise": {"sigma": 0.1, "samples": 10**6}}, 413, "noise.samples is at most 100000; got 1000000"),
        ({"points": PTS[:5] + [None], "noise": {"sigma": 0.1}}, 422,
         "noise with occluded (null) points is not supported: give every point, or leave out noise"),
        ({"configurations": [PTS], "noise": {"sigma": 0.1}}, 422,
         "body: noise applies to one configuration ('points'), not to a batch"),
        ({"points": PTS + [[5, 5]], "noise": {"sigma": 0.1}}, 404,
         "noise needs the stored strata of n=7: the store holds n = 3..6 (build n = 7 with `clothstrata build --n-max 7`)"),
    ],
)
def test_bad_noise(client, body, status, detail):
    r = client.post("/v1/classify", json=body)
    assert r.status_code == status and r.headers["content-type"] == "application/problem+json"
    assert r.json()["detail"] == detail
