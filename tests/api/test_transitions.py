"""POST /v1/transitions/shortest: exact paths, options, every no-path reason."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
from api_helpers import check_wall

URL = "/v1/transitions/shortest"


def _strip(body):
    for step in body["path"]:
        if step["crossed"]:
            check_wall(step["crossed"].pop("witness"), step["crossed"]["from"], step["crossed"]["to"])
    return body


def test_flip_over_four_points(client):
    r = client.post(URL, json={"source": {"signs": "++++"}, "target": {"signs": "----"}})
    assert r.status_code == 200
    assert _strip(r.json()) == {
        "n": 4,
        "over": "strata",
        "source": "++++",
        "target": "----",
        "target_state": None,
        "plan": None,
        "length": 4,
        "path": [
            {"signs": "++++", "crossed": None},
            {"signs": "+++-", "crossed": {"triple": [2, 3, 4], "alignment": "2-3-4", "movers": [2, 3, 4], "from": "++++", "to": "+++-"}},
            {"signs": "++--", "crossed": {"triple": [1, 3, 4], "alignment": "1-3-4", "movers": [1, 3, 4], "from": "+++-", "to": "++--"}},
            {"signs": "+---", "crossed": {"triple": [1, 2, 4], "alignment": "1-2-4", "movers": [1, 2, 4], "from": "++--", "to": "+---"}},
            {"signs": "----", "crossed": {"triple": [1, 2, 3], "alignment": "1-2-3", "movers": [1, 2, 3], "from": "+---", "to": "----"}},
        ],
    }


def test_same_source_and_target(client):
    r = client.post(URL, json={"source": {"signs": "++++"}, "target": {"points": [[0, 0], [4, 0], [4, 3], [0, 3]]}})
    assert r.json()["length"] == 0 and r.json()["path"] == [{"signs": "++++", "crossed": None}]


def test_lengths_match_networkx_on_six_points(client, svc):
    atlas = svc.atlas(6)
    g = nx.Graph(zip(atlas.strat.edge_a.tolist(), atlas.strat.edge_b.tolist()))
    rng = np.random.default_rng(7)
    from service.core.geometry.signs import decode, to_string

    for u, v in rng.integers(0, atlas.n_strata, size=(15, 2)).tolist():
        a, b = (to_string(decode(int(atlas.codes[x]), 6)) for x in (u, v))
        body = client.post(URL, json={"source": {"signs": a}, "target": {"signs": b}}).json()
        assert body["length"] == nx.shortest_path_length(g, u, v)
        assert body["path"][0]["signs"] == a and body["path"][-1]["signs"] == b
        for prev, step in zip(body["path"], body["path"][1:]):
            assert step["crossed"]["from"] == prev["signs"] and step["crossed"]["to"] == step["signs"]
            check_wall(step["crossed"]["witness"], prev["signs"], step["signs"])


def test_grasped_corners_to_a_state(client):
    body = client.post(
        URL,
        json={
            "source": {"points": [[0, 0], [4, 0], [4, 3], [0, 3], [2, 1]]},
            "target": {"state": "+++++++---", "kind": "sn"},
            "movable": [1, 2],
        },
    ).json()
    assert body["source"] == "+++++--+++" and body["length"] == 1
    assert body["target_state"] == {"kind": "sn", "label": "+++++++---"}
    assert body["target"] == body["path"][-1]["signs"] != "+++++++---"  # the nearest member, not the label
    last = client.get(f"/v1/strata/{body['target']}").json()
    assert last["states"]["sn"] == "+++++++---"
    for step in body["path"][1:]:
        assert set(step["crossed"]["movers"]) <= {1, 2} and step["crossed"]["movers"]
        assert set(step["crossed"]["movers"]) <= set(step["crossed"]["triple"])


def test_over_a_state_kind(client):
    body = client.post(
        URL, json={"source": {"signs": "++++"}, "target": {"signs": "----"}, "over": "sigma"}
    ).json()
    labels = [s["signs"] for s in body["path"]]
    assert body["over"] == "sigma" and labels[0] == "++++" and labels[-1] == "----"
    graph = client.get("/v1/states/graph", params={"n": 4, "kind": "sigma"}).json()
    q = nx.node_link_graph(graph, edges="links")
    assert body["length"] == nx.shortest_path_length(q, "++++", "----")
    for prev, step in zip(labels, body["path"][1:]):
        c = step["crossed"]
        assert client.get(f"/v1/strata/{c['from']}").json()["states"]["sigma"] == prev
        assert client.get(f"/v1/strata/{c['to']}").json()["states"]["sigma"] == step["signs"]


def test_avoid_states(client):
    plain = client.post(URL, json={"source": {"signs": "++++++++++"}, "target": {"signs": "----------"}}).json()
    assert plain["length"] == 10 and any(
        client.get(f"/v1/strata/{s['signs']}").json()["states"]["sn"] == "+++++++---" for s in plain["path"]
    )
    body = client.post(
        URL,
        json={
            "source": {"signs": "++++++++++"},
            "target": {"signs": "----------"},
            "avoid_states": [{"kind": "sn", "label": "+++++++---"}],
        },
    ).json()
    assert body["length"] == 10
    for step in body["path"]:
        assert client.get(f"/v1/strata/{step['signs']}").json()["states"]["sn"] != "+++++++---"
    # every stratum next to sigma* is in S_n-state +++++++++-: avoiding it leaves nothing
    r = client.post(
        URL,
        json={"source": {"signs": "++++++++++"}, "target": {"signs": "----------"},
              "avoid_states": [{"label": "+++++++++-"}]},
    )
    assert r.status_code == 422 and r.json()["reason"] == "unreachable"


@pytest.mark.parametrize(
    "extra, reason, detail",
    [
        (
            {"movable": [1]},
            "fixed-wall",
            "the sign of d234 differs between the source and the target, but none of points 2, 3, 4 may move",
        ),
        ({"avoid": ["++++"]}, "source-avoided", "the source stratum is itself avoided"),
        ({"avoid": ["----"]}, "target-avoided", "the target stratum is avoided"),
        (
            {"avoid": ["+++-", "++-+", "+-++", "-+++"]},
            "unreachable",
            "no sequence of allowed wall crossings reaches the target: the 1 stratum reachable from the source is not in it",
        ),
    ],
)
def test_no_path(client, extra, reason, detail):
    r = client.post(URL, json={"source": {"signs": "++++"}, "target": {"signs": "----"}, **extra})
    assert r.status_code == 422 and r.headers["content-type"] == "application/problem+json"
    body = r.json()
    assert body["type"] == "/problems/no-path" and body["reason"] == reason and body["detail"] == detail


@pytest.mark.parametrize(
    "body, status, slug, detail",
    [
        ({"source": {"signs": "++++"}, "target": {"signs": "++++++++++"}}, 422, "invalid-input",
         "source and target have different n (4 and 5)"),
        ({"source": {"signs": "+-+-"}, "target": {"signs": "++++"}}, 422, "not-realisable", None),
        ({"source": {"signs": "++++"}, "target": {"state": "++-+", "kind": "sn"}}, 404, "not-found",
         "++-+ is not the label of a sn state of n=4"),
        ({"source": {"signs": "++++"}, "target": {"state": "+++-", "kind": "gamma"}}, 422, "invalid-input", None),
        ({"source": {"signs": "++++"}, "target": {"signs": "----"}, "over": "nope"}, 422, "invalid-input",
         "'over' is 'strata' or a state kind of n=4: sn, sigma, cyclic"),
        ({"source": {"signs": "++++"}, "target": {"signs": "----"}, "movable": [5]}, 422, "invalid-input",
         "movable points are labels 1..4; got [5]"),
        ({"source": {"points": [[0, 0], [1, 0], [2, 0], [0, 1]]}, "target": {"signs": "----"}}, 422, "invalid-input",
         "the source configuration lies on a wall (collinear: 123)"),
        ({"source": {"signs": "+" * 35}, "target": {"signs": "-" * 35}}, 404, "not-found", None),
        ({"source": {"signs": "++++", "points": [[0, 0]]}, "target": {"signs": "----"}}, 422, "invalid-request", None),
        ({"source": {"signs": "++++"}, "target": {"signs": "----", "kind": "sn"}}, 422, "invalid-request", None),
        ({"source": {"signs": "++++"}, "target": {"signs": "----"}, "avoid": ["+-+-"]}, 422, "invalid-input",
         "avoid[0]: +-+- is not a stratum of n=4"),
        ({"source": {"signs": "++++"}, "target": {"signs": "----"}, "avoid": ["+"]}, 422, "invalid-input",
         "avoid[0]: '+' has 1 signs; the source has n=4 (4 signs)"),
        ({"source": {"signs": "++++"}, "target": {"signs": "----"}, "over": "sn",
          "avoid_states": [{"kind": "sigma", "label": "+++-"}]}, 422, "invalid-input",
         "avoid_states[0] is of kind 'sigma' but the search is over 'sn'"),
        ({"source": {"signs": "++++"}, "target": {"signs": "----"}, "avoid_internal": True}, 422, "invalid-request", None),
        ({"source": {"signs": "++++"}, "target": {"signs": "----"}, "movable": [True]}, 422, "invalid-request", None),
    ],
)
def test_errors(client, body, status, slug, detail):
    r = client.post(URL, json=body)
    assert r.status_code == status, r.text
    assert r.json()["type"] == f"/problems/{slug}"
    if detail is not None:
        assert r.json()["detail"] == detail
