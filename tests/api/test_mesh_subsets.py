"""m = 6 and 7 distribution vectors, in process and over HTTP, against brute force."""

from __future__ import annotations


import numpy as np
import pytest

from service.core.geometry.orientation import orientation_signs
from service.core.geometry.signs import encode_many
from service.core.strata.symmetry import sn_label_codes

from example_meshes import MESHES  # noqa: E402  (examples/meshes of the repository)


def _mesh(seed=0, n=14):
    rng = np.random.default_rng(seed)
    v = np.concatenate([[[0, 0], [1, 0], [1, 0.7], [0, 0.7]], rng.uniform(-0.2, 1.2, size=(n - 4, 2))])
    return v, [0, 1, 2, 3]


def _oracle(svc, v, corners, k, kind):
    from itertools import combinations

    free = [i for i in range(len(v)) if i not in corners]
    configs = np.array([[v[c] for c in corners] + [v[i] for i in sub] for sub in combinations(free, k)])
    s = orientation_signs(configs)
    ok = ~(s == 0).any(axis=1)
    if k == 2:
        strat = svc.atlas(6).strat
        labels = np.asarray(strat.states[kind])[np.searchsorted(strat.codes, encode_many(s[ok]))]
    else:
        labels = sn_label_codes(s[ok], 7)
    uniq, counts = np.unique(labels, return_counts=True)
    return dict(zip(uniq.tolist(), counts.tolist())), int((~ok).sum())


@pytest.mark.parametrize("kind", ["sn", "sigma", "gamma_nm_5"])
def test_m6_exact_matches_brute_force(svc, kind):
    v, corners = _mesh(1)
    d = svc.mesh_distribution(v, corners, kind=kind, m=6, tolerance=0)
    want, wall = _oracle(svc, v, corners, 2, kind)
    got = {int(lab.replace("+", "0").replace("-", "1"), 2): c for lab, c in zip(d["labels"], d["counts"]) if c}
    assert got == want and d["on_wall_count"] == wall
    assert d["method"] == "exact" and d["subsets"] == d["evaluated"] == 45 and d["binned"] + wall == 45
    assert d["labels"] == sorted(d["labels"]) and len(d["labels"]) == len(set(svc.atlas(6).strat.states[kind].tolist()))


def test_m7_exact_and_sampled(svc):
    v, corners = _mesh(2, 13)
    d = svc.mesh_distribution(v, corners, m=7, tolerance=0)
    want, wall = _oracle(svc, v, corners, 3, "sn")
    got = {int(lab.replace("+", "0").replace("-", "1"), 2): c for lab, c in zip(d["labels"], d["counts"])}
    assert got == want and d["on_wall_count"] == wall and d["subsets"] == 84
    assert d["note"].startswith("no n=7 store: S_7 labels are computed directly (from the n=6 store")
    a = svc.mesh_distribution(v, corners, m=7, method="sampled", samples=3000, seed=5)
    b = svc.mesh_distribution(v, corners, m=7, method="sampled", samples=3000, seed=5)
    assert a == b and a["method"] == "sampled" and a["evaluated"] == a["samples"] == 3000 and a["seed"] == 5
    assert set(a["labels"]) <= set(d["labels"])
    for (lo, hi), h in zip(a["intervals"], a["histogram"]):
        assert lo <= h <= hi
    exact = dict(zip(d["labels"], d["histogram"]))
    inside = sum(lo <= exact[lab] <= hi for lab, (lo, hi) in zip(a["labels"], a["intervals"]))
    assert inside >= 0.8 * len(a["labels"])  # 95 % intervals: most cover the exact value (26 of 29 here)


def test_m6_over_http_on_a_shared_mesh(client):
    data = np.load(MESHES / "corner_fold_1.npz")
    body = {"vertices": data["vertices"].tolist(), "corners": data["corners"].tolist(), "m": 6}
    r = client.post("/v1/mesh/distribution", json=body)
    assert r.status_code == 200, r.text
    d = r.json()
    assert d["subsets"] == d["evaluated"] == 195_000 and d["method"] == "exact" and d["zones"] is None
    assert d["binned"] + d["on_wall_count"] == 195_000 and sum(d["counts"]) == d["binned"]
    assert len(d["labels"]) == 20 and d["on_wall"] == sorted(d["on_wall"])
    r = client.post("/v1/mesh/distribution", json={**body, "m": 7, "method": "exact"})
    assert r.status_code == 422 and r.json()["detail"] == (
        "m=7 exactly means 40495000 subsets of 3 of the 625 free vertices, over the exact budget of 2000000; "
        "use method 'sampled' (with samples, seed)"
    )
    r = client.post("/v1/mesh/distribution", json={**body, "m": 7, "kind": "sigma", "samples": 100})
    assert r.status_code == 404 and r.json()["detail"].startswith("kind 'sigma' for m=7 needs the n=7 store")
    r = client.post("/v1/mesh/distribution", json={**body, "m": 7, "samples": 2000, "seed": 3})
    assert r.status_code == 200 and r.json()["method"] == "sampled" and r.json()["evaluated"] == 2000
    mesh = {"vertices": body["vertices"], "corners": body["corners"]}
    flat = {**mesh, "vertices": np.load(MESHES / "flat.npz")["vertices"].tolist()}
    d = client.post("/v1/mesh/distance", json={"meshes": [mesh, flat], "m": 6}).json()
    assert len(d["labels"]) == 20 and d["distances"][0][1] > 0 and d["methods"] == ["exact", "exact"]


@pytest.mark.parametrize("extra, detail", [
    ({"m": 4}, "m must be one of 5, 6, 7 (the 4 corners and m - 4 vertices); got m=4"),
    ({"m": 6, "method": "sampled", "samples": 0}, "samples must be an integer in 1..2000000; got 0"),
])
def test_m_errors(client, extra, detail):
    v, corners = _mesh(0)
    r = client.post("/v1/mesh/distribution", json={"vertices": v.tolist(), "corners": corners, **extra})
    assert r.status_code == 422 and r.json()["detail"] == detail
