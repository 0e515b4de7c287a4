"""A classify answer stays within a few MB whatever its body: at most 32 degenerate triples are
listed per configuration (all are `0` in `signs`, `degenerate_count` counts them), so a batch of
collinear configurations does not answer tens of MB."""

from __future__ import annotations

from math import comb

from service.ops.base import DEGENERATE_LISTED

TINY = 5e-324  # subnormal: every product underflows, the exact path decides


def _collinear(n: int, shift: int) -> list[list[float]]:
    return [[(i + shift) * TINY, 2 * (i + shift) * TINY] for i in range(n)]


def test_a_batch_of_collinear_configurations_answers_a_bounded_body(client):
    k, n = 12, 64
    r = client.post("/v1/classify", json={"configurations": [_collinear(n, s) for s in range(k)]})
    assert r.status_code == 200, r.text[:300]
    results = r.json()["results"]
    for res in results:
        assert res["signs"] == "0" * comb(n, 3)
        assert res["degenerate_count"] == comb(n, 3) and len(res["degenerate"]) == DEGENERATE_LISTED
        assert res["degenerate"][0] == [1, 2, 3]
    assert len(r.content) < k * (comb(n, 3) + 2_000)  # the signs and a little: 0.5 MB, not 6 MB


def test_trajectory_frames_list_a_bounded_number_of_walls(client):
    frames = [_collinear(12, s) for s in range(3)]
    r = client.post("/v1/trajectories/label", json={"frames": frames})
    assert r.status_code == 200, r.text[:300]
    for f in r.json()["frames"]:
        assert f["degenerate_count"] == comb(12, 3) and len(f["degenerate"]) == DEGENERATE_LISTED


def test_a_few_degenerate_triples_are_all_listed(svc):
    a = svc.classify([[0, 0], [1, 1], [2, 2], [0, 1]])
    assert a["degenerate"] == [[1, 2, 3]] and a["degenerate_count"] == 1


def test_a_batch_lists_a_bounded_number_of_consistent_strata(svc):
    from dataclasses import replace

    from service.ops import Service
    from service.ops.batch import LISTED_PER_BATCH

    small = Service({n: a.strat for n, a in svc.atlases.items()}, limits=replace(svc.limits, max_consistent=3))
    k = LISTED_PER_BATCH + 5
    answers = small.classify_many([[[i, 2 * i + s] for i in range(5)] for s in range(k)])  # each on every wall
    listed = [len(a["consistent"]) for a in answers]
    assert all(a["consistent_count"] == answers[0]["consistent_count"] > 3 for a in answers)
    assert sum(listed) == LISTED_PER_BATCH * 3 and listed[0] == 3
    assert listed[-1] == 0 and "(the first 0 listed)" in answers[-1]["note"]
    assert len(small.classify([[i, 2 * i] for i in range(5)])["consistent"]) == 3  # alone
