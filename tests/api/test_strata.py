"""GET /v1/strata/{signs} and /neighbors: exact bodies and every error."""

from __future__ import annotations

import pytest
from api_helpers import check_wall, pop_witness


def test_stratum_body(client):
    r = client.get("/v1/strata/++++++++++")
    assert r.status_code == 200
    body = r.json()
    pop_witness(body, "++++++++++")
    assert body == {
        "n": 5,
        "signs": "++++++++++",
        "minus_count": 0,
        "degree": 5,
        "internal": False,
        "states": {
            "sn": "++++++++++",
            "sigma": "++++++++++",
            "cyclic": "++++++++++",
            "gamma_mn_4": "++++++++++",
            "gamma_nm_4": "++++++++++",
        },
    }


def test_neighbors_of_sigma_star_4(client):
    body = client.get("/v1/strata/++++/neighbors").json()
    for nb in body["neighbors"]:
        check_wall(nb.pop("witness"), "++++", nb["signs"])
    # appendix A: (++++) -> (-+++) crosses 1-2-3; the others follow by relabelling
    assert body == {
        "signs": "++++",
        "neighbors": [
            {"signs": "+++-", "triple": [2, 3, 4], "alignment": "2-3-4"},
            {"signs": "++-+", "triple": [1, 3, 4], "alignment": "1-4-3"},
            {"signs": "+-++", "triple": [1, 2, 4], "alignment": "2-1-4"},
            {"signs": "-+++", "triple": [1, 2, 3], "alignment": "1-2-3"},
        ],
    }


def test_neighbors_degree_matches(client, svc):
    for signs in ("+++++++++-", "++++++++++++++++++++"):
        stratum = client.get(f"/v1/strata/{signs}").json()
        nbs = client.get(f"/v1/strata/{signs}/neighbors").json()["neighbors"]
        assert len(nbs) == stratum["degree"]
        for nb in nbs:
            check_wall(nb["witness"], signs, nb["signs"])
            i, j, k = nb["triple"]
            a, mid, b = (int(x) for x in nb["alignment"].split("-"))
            assert {a, mid, b} == {i, j, k} and a < b


def test_percent_encoded_plus(client):
    assert client.get("/v1/strata/%2B%2B%2B%2B").json()["signs"] == "++++"


@pytest.mark.parametrize(
    "signs, status, slug, detail",
    [
        ("++x+", 422, "invalid-signs", "a sign vector is a string of '+' and '-'; found 'x'"),
        (
            "+++++",
            422,
            "invalid-signs",
            "a sign vector has C(n,3) signs for some n >= 3 (1, 4, 10, 20, 35, ...); got 5",
        ),
        (
            "++++++++++++++++++++++++++++++++++++",
            422,
            "invalid-signs",
            "a sign vector has C(n,3) signs for some n >= 3 (1, 4, 10, 20, 35, ...); got 36",
        ),
        (
            "+" * 35,
            404,
            "not-found",
            "no stored stratum for n=7: the store holds n = 3..6 (build n = 7 with `clothstrata build --n-max 7`); the signs pass every 4- and 5-point relation",
        ),
    ],
)
def test_stratum_errors(client, signs, status, slug, detail):
    for path in (f"/v1/strata/{signs}", f"/v1/strata/{signs}/neighbors"):
        r = client.get(path)
        assert r.status_code == status
        assert r.headers["content-type"] == "application/problem+json"
        body = r.json()
        assert body["type"] == f"/problems/{slug}" and body["status"] == status
        assert body["detail"] == detail and body["instance"] == path


def test_not_realisable_names_the_four_points(client):
    r = client.get("/v1/strata/+-+-")
    assert r.status_code == 404
    assert r.json() == {
        "type": "/problems/not-realisable",
        "title": "No configuration has these signs",
        "status": 404,
        "detail": "+-+- is no configuration of 4 points: points 1,2,3,4: signs (123,124,134,234) = +-+- "
        "break d123 + d134 = d124 + d234: no 4 points in the plane have them",
        "instance": "/v1/strata/+-+-",
        "subset": [1, 2, 3, 4],
        "relation": "4-point",
    }


def test_not_realisable_names_a_subset_of_six(client):
    # points 2,3,5,6 carry the impossible pattern +-+-; every 4-point subset is checked first
    from service.core.geometry.signs import from_string, to_string, triple_index

    s = from_string("+" * 20)
    pos = triple_index(6)
    for t, v in zip([(1, 2, 4), (1, 2, 5), (1, 4, 5), (2, 4, 5)], [1, -1, 1, -1]):
        s[pos[t]] = v
    r = client.get(f"/v1/strata/{to_string(s)}")
    assert r.status_code == 404
    assert r.json()["subset"] == [2, 3, 5, 6] and r.json()["relation"] == "4-point"


def test_five_point_violation(client, svc):
    """A vector whose every 4-point subset is fine but a 5-point relation fails."""
    import numpy as np

    from service.core.geometry.chirotope import find_violation, valid_mask
    from service.core.geometry.signs import decode_many, to_string

    codes = np.arange(1 << 10, dtype=np.int64)
    signs = decode_many(codes, 5)
    ok4 = np.array([find_violation(s) is None or find_violation(s).relation != "4-point" for s in signs])
    bad = signs[ok4 & ~valid_mask(signs, 5)]
    assert len(bad)
    r = client.get(f"/v1/strata/{to_string(bad[0])}")
    assert r.status_code == 404
    assert r.json()["subset"] == [1, 2, 3, 4, 5] and r.json()["relation"] == "Grassmann-Pluecker"
