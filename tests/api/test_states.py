"""GET /v1/states and /v1/states/graph: the paper's Table 2 and Figs 9-10 shapes."""

from __future__ import annotations

import networkx as nx
import pytest


def test_sn_states_of_five_points(client):
    r = client.get("/v1/states", params={"n": 5, "kind": "sn"})
    assert r.status_code == 200
    assert r.json() == {
        "n": 5,
        "kind": "sn",
        "description": "S_n-states: strata equal after relabelling the points (section 4)",
        "count": 3,
        "offset": 0,
        "next_offset": None,
        "states": [
            {"label": "++++++++++", "size": 24, "internal": False, "self_loop": False, "degree": 1},
            {"label": "+++++++++-", "size": 120, "internal": True, "self_loop": True, "degree": 2},
            {"label": "+++++++---", "size": 120, "internal": True, "self_loop": True, "degree": 1},
        ],
    }


@pytest.mark.parametrize("n, sn, sigma", [(3, 1, 2), (4, 2, 5), (5, 3, 23), (6, 20, 150)])
def test_table_2(client, n, sn, sigma):
    assert client.get("/v1/states", params={"n": n, "kind": "sn"}).json()["count"] == sn
    body = client.get("/v1/states", params={"n": n, "kind": "sigma"}).json()
    assert body["count"] == sigma
    labels = [s["label"] for s in body["states"]]
    assert labels == sorted(labels) and not any(s["self_loop"] for s in body["states"])


def test_gamma_descriptions(client):
    body = client.get("/v1/states", params={"n": 6, "kind": "gamma_nm_5"}).json()
    assert body["description"] == (
        "Gamma(n,5)-states: same sigma*-state and p1..p5 in the same S_m-state (Definition 4)"
    )
    assert sum(s["size"] for s in body["states"]) == 11904


def test_graph_node_link(client):
    r = client.get("/v1/states/graph", params={"n": 4})
    assert r.json() == {
        "directed": False,
        "multigraph": False,
        "graph": {"n": 4, "kind": "sn"},
        "total_nodes": 2,
        "total_links": 1,
        "offset": 0,
        "next_offset": None,
        "nodes": [
            {"size": 6, "self_loop": False, "id": "++++"},
            {"size": 8, "self_loop": False, "id": "+++-"},
        ],
        "links": [{"weight": 24, "source": "++++", "target": "+++-"}],
    }


def test_graph_loads_in_networkx(client):
    data = client.get("/v1/states/graph", params={"n": 5, "kind": "sn"}).json()
    g = nx.node_link_graph(data, edges="links")
    assert sorted(g.nodes) == ["++++++++++", "+++++++++-", "+++++++---"]
    assert g.has_edge("+++++++++-", "+++++++++-")  # section 4: B holds two adjacent strata
    assert sum(d["weight"] for _, _, d in g.edges(data=True)) == 600
    states = client.get("/v1/states", params={"n": 5, "kind": "sn"}).json()["states"]
    assert {s["label"]: s["degree"] for s in states} == {
        v: sum(1 for u in g.neighbors(v) if u != v) for v in g.nodes
    }


@pytest.mark.parametrize(
    "params, status, slug, detail",
    [
        ({"n": 7}, 404, "not-found", "no stored stratification for n=7; the store holds n = 3..6 (build n = 7 with `clothstrata build --n-max 7`)"),
        ({"n": 4, "kind": "gamma_mn_4"}, 422, "invalid-input", "unknown state kind 'gamma_mn_4' for n=4; kinds: sn, sigma, cyclic"),
        ({"n": 2}, 422, "invalid-request", None),
        ({"n": "five"}, 422, "invalid-request", None),
        ({}, 422, "invalid-request", "query.n: the query parameter `n` is required"),
    ],
)
def test_errors(client, params, status, slug, detail):
    for path in ("/v1/states", "/v1/states/graph"):
        r = client.get(path, params=params)
        assert r.status_code == status and r.json()["type"] == f"/problems/{slug}"
        if detail:
            assert r.json()["detail"] == detail


def test_state_graph_answers_are_served_from_one_serialisation(client, svc):
    first = client.get("/v1/states/graph?n=6&kind=cyclic")
    second = client.get("/v1/states/graph?n=6&kind=cyclic")
    assert first.status_code == 200 and first.content == second.content
    assert first.json() == svc.state_graph(6, "cyclic")
    assert client.get("/v1/states?n=6&kind=sigma").json() == svc.states(6, "sigma")
    assert client.get("/v1/states/graph?n=6&kind=nope").status_code == 422


def test_pages_of_states_and_of_the_graph_cover_it_once(client):
    """n = 7's largest kinds come in pages; on n = 6 cyclic (2000 states) in pages of 300."""
    whole = client.get("/v1/states/graph", params={"n": 6, "kind": "cyclic"}).json()
    listed = client.get("/v1/states", params={"n": 6, "kind": "cyclic"}).json()
    assert whole["total_nodes"] == len(whole["nodes"]) == listed["count"] == len(listed["states"]) == 2000
    assert whole["next_offset"] is None and whole["total_links"] == len(whole["links"])
    nodes, links, states, offset, offsets = [], [], [], 0, []
    while offset is not None:
        offsets.append(offset)
        page = client.get("/v1/states/graph", params={"n": 6, "kind": "cyclic", "offset": offset, "limit": 300}).json()
        part = client.get("/v1/states", params={"n": 6, "kind": "cyclic", "offset": offset, "limit": 300}).json()
        assert page["offset"] == part["offset"] == offset and page["next_offset"] == part["next_offset"]
        assert page["total_nodes"] == part["count"] == 2000 and page["total_links"] == whole["total_links"]
        ids = {x["id"] for x in page["nodes"]}
        assert all(link["source"] in ids for link in page["links"])
        nodes += page["nodes"]
        links += page["links"]
        states += part["states"]
        offset = page["next_offset"]
    assert offsets == list(range(0, 2000, 300))
    assert nodes == whole["nodes"] and links == whole["links"] and states == listed["states"]
    past = client.get("/v1/states/graph", params={"n": 6, "kind": "cyclic", "offset": 5000}).json()
    assert (past["nodes"], past["links"], past["offset"], past["next_offset"]) == ([], [], 2000, None)
    r = client.get("/v1/states", params={"n": 6, "kind": "cyclic", "limit": 50_001})
    assert r.status_code == 422 and "limit" in r.text
