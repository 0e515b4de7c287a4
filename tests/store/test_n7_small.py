"""n = 7 served end to end on a few orbits (CI has no full n = 7 store): the compact layout
written to SQLite and, when ``CLOTHSTRATA_TEST_POSTGRES_URL`` is set, to PostgreSQL, re-read
exactly, then loaded as the server loads it; motion plans (each re-checked with
:func:`~service.core.motion.planverify.verify_plan`), shortest transitions to strata and states, the
states and state graphs of every kind, and lookups, all at n = 7."""

from __future__ import annotations

import numpy as np
import pytest

from service.core.geometry.orientation import orientation_signs
from service.core.motion.planverify import verify_plan
from service.core.geometry.signs import encode, to_string
from service.store.read import open_store
from service.store.verify import first_difference

from postgres_db import empty_postgres


@pytest.fixture(scope="module", params=["sqlite", "postgresql"])
def url(request, store_path_small_n7, strata_small_n7, tmp_path_factory):
    if request.param == "sqlite":
        return str(store_path_small_n7)
    from service.store.build import write_store

    pg = empty_postgres()
    write_store(pg, strata_small_n7, missed_dir=tmp_path_factory.mktemp("pg_small_n7"))
    return pg


@pytest.fixture(scope="module")
def svc(url):
    from service.ops import Service

    return Service.from_store(url)


def test_the_store_holds_the_few_orbits_exactly(url, small_n7):
    s = small_n7
    with open_store(url) as store:  # verified: counts, content sha256 (and quick_check on SQLite)
        assert store.n_values() == [3, 4, 5, 6, 7] and store.is_compact(7) and not store.is_compact(6)
        c = store.build_info()["counts"]["7"]
        assert (c["strata"], c["adjacencies"], c["rows"]["orbit_witnesses"]) == (len(s.codes), len(s.edge_a), 4)
        assert c["states"] == {k: len(np.unique(v)) for k, v in s.states.items()}
        loaded = store.load(7)
        assert first_difference(s, loaded) is None
        for i in (0, 1, len(s.codes) // 2, len(s.codes) - 1):
            row = store.stratum(7, int(s.codes[i]))
            assert row["signs"] == to_string(orientation_signs(np.asarray(row["witness"], dtype=np.float64)))
            nb = store.neighbours(7, int(s.codes[i]))
            assert row["degree"] == len(nb) and [x["code"] for x in nb] == sorted(x["code"] for x in nb)
        for kind in s.states:
            states = store.states(7, kind)
            assert sum(x["size"] for x in states) == len(s.codes)
            pairs = store.state_adjacencies(7, kind)
            assert sum(x["count"] for x in pairs) == len(s.edge_a)


def _walk(svc, start: int, steps: int, rng) -> int:
    """A stratum index a random walk of ``steps`` crossings away from ``start``."""
    atlas = svc.atlas(7)
    i = start
    for _ in range(steps):
        i = int(rng.choice([v for v, _ in atlas._adj[i]]))
    return i


def test_motion_plans_at_n7_verify_exactly(svc):
    atlas = svc.atlas(7)
    rng = np.random.default_rng(7)
    done = 0
    for trial in range(8):
        a = int(rng.integers(atlas.n_strata))
        X = np.asarray(atlas.strat.witnesses[a], dtype=np.float64) / 64
        b = _walk(svc, a, 3 + trial % 3, rng)
        target = {"signs": svc._signs(atlas.codes[b], 7)}
        movable = None if trial % 2 == 0 else [1, 2, 3, 4, 5, 6]
        body = svc.plan(X.tolist(), target, movable)
        crossings = [None if st["crosses"] is None else tuple(p - 1 for p in st["crosses"]["triple"])
                     for st in body["steps"]]
        fixed = () if movable is None else (6,)
        verify_plan(X, body["waypoints"], crossings, fixed, [int(atlas.codes[b])], body["clearance"] * (1 - 1e-9))
        assert body["n"] == 7 and body["target"] == target["signs"] and body["length"] >= body["shortest"] >= 1
        done += 1
    assert done == 8
    # to a state: another S_7 orbit of the few
    X = np.asarray(atlas.strat.witnesses[0], dtype=np.float64)
    labels = sorted(set(atlas.strat.states["sn"].tolist()))
    here = int(atlas.strat.states["sn"][0])
    other = next(lab for lab in labels if lab != here)
    body = svc.plan(X.tolist(), {"state": svc._signs(other, 7), "kind": "sn"})
    end = atlas.index_of(encode(orientation_signs(np.asarray(body["waypoints"][-1]))))
    assert int(atlas.strat.states["sn"][end]) == other and body["target_state"]["kind"] == "sn"


def test_shortest_transitions_at_n7(svc):
    atlas = svc.atlas(7)
    rng = np.random.default_rng(3)
    for _ in range(5):
        a = int(rng.integers(atlas.n_strata))
        b = _walk(svc, a, 4, rng)
        src, dst = svc._signs(atlas.codes[a], 7), svc._signs(atlas.codes[b], 7)
        body = svc.shortest({"signs": src}, {"signs": dst})
        path = [p["signs"] for p in body["path"]]
        assert path[0] == src and path[-1] == dst and body["length"] == len(path) - 1 <= 4
        for u, v in zip(path, path[1:]):
            assert sum(x != y for x, y in zip(u, v)) == 1
    for kind in atlas.strat.states:
        lab = int(atlas.strat.states[kind][_walk(svc, 0, 3, rng)])
        body = svc.shortest({"signs": svc._signs(atlas.codes[0], 7)},
                                       {"state": svc._signs(lab, 7), "kind": kind})
        end = atlas.index_of(int(body["path"][-1]["signs"].replace("+", "0").replace("-", "1"), 2))
        assert int(atlas.strat.states[kind][end]) == lab and body["length"] <= 3


def test_states_and_pages_of_state_graphs_at_n7(svc, small_n7):
    for kind, lab in small_n7.states.items():
        count = len(np.unique(lab))
        listed = svc.states(7, kind)
        assert listed["count"] == len(listed["states"]) == count
        assert sum(x["size"] for x in listed["states"]) == len(small_n7.codes)
        whole = svc.state_graph(7, kind)
        assert whole["total_nodes"] == count and sum(x["weight"] for x in whole["links"]) == len(small_n7.edge_a)
        links, offset = [], 0
        while offset is not None:
            page = svc.state_graph(7, kind, offset, 500)
            links += page["links"]
            offset = page["next_offset"]
        assert links == whole["links"]
