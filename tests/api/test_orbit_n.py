"""An n held by its S_n orbits (n = 8 in a full store; n = 6 here, above a store of n <= 5)
answers the strata routes and classify by relabelling, exactly as the flat n = 6 store does."""

import numpy as np
import pytest
from fastapi.testclient import TestClient

from service.api import Settings, create_app
from service.core.geometry.orientation import integer_signs
from service.core.geometry.signs import from_string, to_string
from service.core.build.orbits import build_orbit_stratification
from service.ops import Service


@pytest.fixture(scope="module")
def orbit_store(tmp_path_factory, stratifications_n5):
    from service.store.build import write_store

    path = tmp_path_factory.mktemp("orbit_api") / "clothstrata.sqlite"
    write_store(path, stratifications_n5, orbit_strats={6: build_orbit_stratification(6)})
    return path


@pytest.fixture(scope="module")
def osvc(orbit_store):
    return Service.from_store(orbit_store)


def _sample(svc, k=25):
    codes = svc.atlas(6).codes
    rng = np.random.default_rng(4)
    return [svc._signs(int(c), 6) for c in codes[rng.choice(len(codes), k, replace=False)]]


def test_stratum_and_neighbours_match_the_flat_store(osvc, svc):
    for signs in _sample(svc):
        a, b = osvc.stratum(signs), svc.stratum(signs)
        for key in ("n", "signs", "minus_count", "degree", "internal"):
            assert a[key] == b[key], key
        assert a["states"]["sn"] == b["states"]["sn"] == a["orbit"]["label"]
        assert a["states"]["cyclic"] == b["states"]["cyclic"]
        assert to_string(integer_signs(np.asarray(a["witness"])[None])[0]) == signs
        assert a["orbit"]["size"] * a["orbit"]["stabiliser_order"] == 720
        na, nb = osvc.neighbors(signs)["neighbors"], svc.neighbors(signs)["neighbors"]
        assert sorted((x["signs"], x["triple"]) for x in na) == sorted((x["signs"], x["triple"]) for x in nb)
        for x in na:
            w = integer_signs(np.asarray(x["witness"])[None])[0]
            assert (w == 0).sum() == 1 and x["alignment"].count("-") == 2


def test_classify_through_the_orbit(osvc):
    pts = [[0, 0], [10, 0], [10, 10], [0, 10], [5, 3], [2, 7]]
    out = osvc.classify(pts)
    assert out["stored"] and out["stratum"]["signs"] == out["signs"] and out["stratum"]["orbit"]["size"] >= 1
    on = osvc.classify([[0, 0], [1, 0], [2, 0], [0, 5], [3, 3], [1, 7]])
    assert on["stratum"] is None and "S_n orbits" in on["note"]


def test_over_http(orbit_store, client):
    with TestClient(create_app(Settings(database_url=str(orbit_store)))) as c:
        signs = "+" * 20
        r = c.get(f"/v1/strata/{signs}")
        assert r.status_code == 200 and r.json()["orbit"]["label"] == signs
        r = c.get(f"/v1/strata/{signs}/neighbors")
        assert r.status_code == 200 and len(r.json()["neighbors"]) == osvc_degree(c, signs)
        r = c.get("/v1/strata/" + "+" * 20 + "-" * 15)
        assert r.status_code == 404 and "clothstrata build --n-max 7" in r.json()["detail"]
        bad = to_string(from_string("+-+-" + "+" * 16))
        r = c.get(f"/v1/strata/{bad}")
        assert r.status_code == 404 and r.json()["type"] == "/problems/not-realisable"
        assert r.json()["subset"] == [1, 2, 3, 4]
    # a store without n = 8 says how to build it
    r = client.get("/v1/strata/" + "+" * 56)
    assert r.status_code == 404 and "clothstrata build --n-max 8" in r.json()["detail"]


def osvc_degree(c, signs):
    return c.get(f"/v1/strata/{signs}").json()["degree"]


def test_shortest_transitions_by_astar_match_the_flat_store(osvc, svc):
    signs = _sample(svc, 12)
    for a, b in zip(signs[::2], signs[1::2]):
        got, want = osvc.shortest({"signs": a}, {"signs": b}), svc.shortest({"signs": a}, {"signs": b})
        assert got["length"] == want["length"] and got["source"] == a and got["target"] == b
        for prev, step in zip(got["path"], got["path"][1:]):
            w = integer_signs(np.asarray(step["crossed"]["witness"])[None])[0]
            assert (w == 0).sum() == 1 and step["crossed"]["from"] == prev["signs"]
    with pytest.raises(Exception, match="only a shortest transition between two strata"):
        osvc.shortest({"signs": signs[0]}, {"signs": signs[1]}, over="sn")


def test_shortest_over_http(orbit_store):
    with TestClient(create_app(Settings(database_url=str(orbit_store)))) as c:
        r = c.post("/v1/transitions/shortest", json={"source": {"signs": "+" * 20}, "target": {"signs": "-" * 20}})
        assert r.status_code == 200 and r.json()["length"] == len(r.json()["path"]) - 1 >= 20
