"""The docs work offline, and every operation is documented with an example that runs."""

from __future__ import annotations

import re
from itertools import product

from service.api.docs import ASSETS, STATIC_URL


def test_docs_pages_use_local_assets_only(client):
    for page in ("/docs", "/redoc"):
        r = client.get(page)
        assert r.status_code == 200 and r.headers["content-type"].startswith("text/html")
        urls = re.findall(r'(?:src|href)="([^"]+)"', r.text)
        assert urls and all(u.startswith("/") for u in urls), urls
        assert "cdn" not in r.text and "fonts.googleapis" not in r.text
        for u in urls:
            assert client.get(u).status_code == 200
    assert "url: '/openapi.json'" in client.get("/docs").text


def test_assets_are_served(client):
    sizes = {a: len(client.get(f"{STATIC_URL}/{a}").content) for a in ASSETS}
    assert all(s > 1000 for s in sizes.values()), sizes
    assert client.get("/docs/oauth2-redirect").status_code == 200


def _operations(schema):
    for path, item in schema["paths"].items():
        for method, op in item.items():
            yield path, method, op


def test_every_operation_is_documented(client):
    schema = client.get("/openapi.json").json()
    ops = list(_operations(schema))
    assert len(ops) == 26  # the 11 of DESIGN.md, the mesh file upload, 3 pictures, 2 problem-type documents, plans/motion, pictures/plan, 2 trajectory routes, recognize, mesh/apply (and its file upload), mesh/plans, pictures/mesh-plan
    for path, method, op in ops:
        assert op.get("summary"), (path, method)
        assert op.get("description"), (path, method)
        for status, resp in op["responses"].items():
            if int(status) >= 400:
                assert list(resp["content"]) == ["application/problem+json"], (path, status)
        params = op.get("parameters", [])
        for p in params:
            if p.get("required"):
                assert p.get("examples"), (path, p["name"])
        if "requestBody" in op:
            content = op["requestBody"]["content"]
            if "multipart/form-data" in content:  # a file upload: its form documents each field
                assert content["multipart/form-data"]["schema"]["properties"]["file"]["format"] == "binary", path
            elif "application/json" not in content:  # a binary body (a depth image): each type described
                assert all(c["schema"]["format"] == "binary" and c["description"] for c in content.values()), path
            else:
                assert content["application/json"].get("examples"), path
    assert "HTTPValidationError" not in schema["components"]["schemas"]


def _cases(schema):
    """(method, url, query, json) for every combination of examples of every operation: in
    "Try it out" each parameter's example is picked independently."""
    for path, method, op in _operations(schema):
        content = op.get("requestBody", {}).get("content", {})
        if "multipart/form-data" in content:
            continue  # file uploads: tests/api/test_mesh_files.py
        if content and "application/json" not in content:
            continue  # binary bodies only (a depth image): tests/api/test_recognize.py
        params = [p for p in op.get("parameters", []) if p.get("examples")]
        body_examples = op.get("requestBody", {}).get("content", {}).get("application/json", {}).get("examples")
        choices = [[(p, ex["value"]) for ex in p["examples"].values()] for p in params]
        bodies = [ex["value"] for ex in body_examples.values()] if body_examples else [None]
        for combo in product(*choices):
            url, query = path, {}
            for p, value in combo:
                if p["in"] == "path":
                    url = url.replace("{" + p["name"] + "}", str(value))
                else:
                    query[p["name"]] = value
            for body in bodies:
                yield method, url, query, body


def test_every_example_runs(client):
    schema = client.get("/openapi.json").json()
    ran = 0
    for method, url, query, body in _cases(schema):
        r = client.request(method, url, params=query, json=body)
        assert 200 <= r.status_code < 300, (method, url, query, body, r.text)
        ran += 1
    assert ran >= 25


def test_operation_ids_are_clean(client):
    schema = client.get("/openapi.json").json()
    ids = {(method, path): op["operationId"] for path, method, op in _operations(schema)}
    assert {
        ("post", "/v1/classify"): "classify",
        ("get", "/v1/strata/{signs}"): "get_stratum",
        ("get", "/v1/strata/{signs}/neighbors"): "get_neighbors",
        ("post", "/v1/transitions/shortest"): "shortest_transition",
        ("get", "/v1/states"): "list_states",
        ("get", "/v1/states/graph"): "state_graph",
        ("post", "/v1/mesh/distribution"): "mesh_distribution",
        ("post", "/v1/mesh/distance"): "mesh_distance",
        ("get", "/v1/meta"): "meta",
        ("get", "/livez"): "livez",
        ("get", "/readyz"): "readyz",
    }.items() <= ids.items()
    # every route, also those added later, gets a unique identifier-like id
    assert len(set(ids.values())) == len(ids)
    assert all(re.fullmatch(r"[a-z][a-z0-9_]*", i) for i in ids.values()), ids


def test_no_503_is_labelled_docs_unavailable(client):
    schema = client.get("/openapi.json").json()
    for path, method, op in _operations(schema):
        for status, resp in op["responses"].items():
            assert "Docs unavailable" not in resp["description"], (path, status)
        if "application/json" in op.get("requestBody", {}).get("content", {}):
            assert {"400", "415", "422"} <= set(op["responses"]), path
    assert schema["paths"]["/v1/meta"]["get"]["responses"]["503"]["description"] == (
        "Store unavailable (`store-unavailable`): `reason` says why, the server retries in the background; "
        "or busy (`overloaded`): retry after `Retry-After` seconds"
    )


def test_redoc_fetches_nothing_from_a_cdn(client):
    js = client.get(f"{STATIC_URL}/redoc.standalone.js")
    assert js.status_code == 200 and js.headers["content-type"].startswith("text/javascript")
    assert len(js.content) > 1_000_000
    assert b"cdn.redoc.ly" not in js.content and b"https://cdn" not in js.content
    assert b'src:"data:image/svg+xml,' in js.content
    assert '"validatorUrl": null' in client.get("/docs").text


def test_root_redirects_to_docs(client):
    r = client.get("/", follow_redirects=False)
    assert r.status_code == 307 and r.headers["location"] == "/docs"
    assert client.head("/", follow_redirects=False).status_code == 307
    assert client.get("/").url.path == "/docs"
