"""Validation messages say how to fix the request: exact bodies, one per kind of mistake."""

from __future__ import annotations

import pytest

SQUARE = [[0, 0], [4, 0], [4, 3], [0, 3]]


def _problem(path: str, detail: str, errors: list | None = None, slug: str = "invalid-request", status: int = 422):
    titles = {
        "invalid-request": "Request does not match the schema",
        "unsupported-media-type": "Body is not JSON",
        "malformed-json": "Malformed JSON",
        "duplicate-key": "Duplicated key",
    }
    body = {"type": f"/problems/{slug}", "title": titles[slug], "status": status, "detail": detail, "instance": path}
    if errors is not None:
        body["errors"] = errors
    return body


def _check(r, expected: dict):
    assert r.status_code == expected["status"]
    assert r.headers["content-type"] == "application/problem+json"
    assert r.json() == expected


def test_unknown_field_names_the_closest(client):
    msg = "unknown field `pts`; did you mean `points`?"
    r = client.post("/v1/classify", json={"pts": SQUARE})
    _check(r, _problem("/v1/classify", f"body.pts: {msg}", [{"loc": ["body", "pts"], "msg": msg, "type": "extra_forbidden"}]))


def test_unknown_nested_field_names_the_closest(client):
    msg = "unknown field `knd`; did you mean `kind`?"
    body = {"source": {"signs": "++++"}, "target": {"signs": "+++-"}, "avoid_states": [{"label": "++++", "knd": "sn"}]}
    r = client.post("/v1/transitions/shortest", json=body)
    loc = ["body", "avoid_states", 0, "knd"]
    _check(r, _problem("/v1/transitions/shortest", f"body.avoid_states.0.knd: {msg}",
                       [{"loc": loc, "msg": msg, "type": "extra_forbidden"}]))


def test_unknown_field_without_a_close_one_lists_the_fields(client):
    msg = "unknown field `zzz`; the fields here are `label`, `kind`"
    body = {"source": {"signs": "++++"}, "target": {"signs": "+++-"}, "avoid_states": [{"label": "++++", "zzz": 1}]}
    r = client.post("/v1/transitions/shortest", json=body)
    assert r.json()["detail"] == f"body.avoid_states.0.zzz: {msg}"


def test_points_as_objects_get_one_error_with_the_shape(client):
    msg = 'a point is [x, y] or [x, y, z], not an object: write {"x": 1, "y": 2} as [1, 2]'
    r = client.post("/v1/classify", json={"points": [{"x": x, "y": y} for x, y in SQUARE]})
    _check(r, _problem("/v1/classify", f"body.points.0: {msg} (4 rows alike, the first shown)",
                       [{"loc": ["body", "points", 0], "msg": msg, "type": "value_error", "count": 4}]))


def test_rows_of_four_get_one_error_naming_row_format(client):
    msg = ('points: rows of 4 numbers: pass "row_format": "xyzw" for x, y, z, w rows (SoftGym / PyFleX particles: '
           "x, y, z, inverse mass; the 4th column is ignored), or send [x, y] or [x, y, z] rows")
    r = client.post("/v1/classify", json={"points": [[i, i * i, 0.0, 1.0] for i in range(72)]})
    _check(r, _problem("/v1/classify", f"body: {msg}", [{"loc": ["body"], "msg": msg, "type": "value_error"}]))
    assert len(r.content) < 800


def test_distinct_errors_stay_distinct_and_counted(client):
    body = {"points": [{"x": 0, "y": 0}] * 10 + [[1, True]] * 3, "tolerance": -1}
    obj = 'a point is [x, y] or [x, y, z], not an object: write {"x": 1, "y": 2} as [1, 2]'
    r = client.post("/v1/classify", json=body)
    _check(r, _problem(
        "/v1/classify",
        f"body.points.0: {obj} (10 rows alike, the first shown; and 2 more errors)",
        [
            {"loc": ["body", "points", 0], "msg": obj, "type": "value_error", "count": 10},
            {"loc": ["body", "points", 10, 1], "msg": "a coordinate is a number (not a boolean or a string)",
             "type": "value_error", "count": 3},
            {"loc": ["body", "tolerance"], "msg": "Input should be greater than or equal to 0", "type": "greater_than_equal"},
        ],
    ))


def test_mesh_rows_of_four_get_one_error_naming_row_format(client):
    r = client.post("/v1/mesh/distribution", json={"vertices": [[i, i * i, 0, 1] for i in range(30)], "corners": [0, 1, 2, 3]})
    body = r.json()
    assert r.status_code == 422 and "errors" not in body and len(r.content) < 800
    assert 'pass "row_format": "xyzw"' in body["detail"]


def test_mesh_unknown_field_names_the_closest(client):
    r = client.post("/v1/mesh/distribution", json={"vertices": [[0, 0], [1, 0], [1, 1], [0, 1]], "corner": [0, 1, 2, 3]})
    assert r.json()["errors"][0] == {"loc": ["body", "corner"], "msg": "unknown field `corner`; did you mean `corners`?",
                                     "type": "extra_forbidden"}


@pytest.mark.parametrize(
    "field, value, loc, msg",
    [
        ("tolerance", "a", ["body", "tolerance"], "`tolerance` is a number (not a boolean or a string)"),
        ("tolerance", True, ["body", "tolerance"], "`tolerance` is a number (not a boolean or a string)"),
        ("normal", [0, "1", 0], ["body", "normal", 1], "a component of `normal` is a number (not a boolean or a string)"),
    ],
)
def test_each_numeric_field_has_its_own_message(client, field, value, loc, msg):
    r = client.post("/v1/classify", json={"points": SQUARE, field: value})
    where = ".".join(map(str, loc))
    _check(r, _problem("/v1/classify", f"{where}: {msg}", [{"loc": loc, "msg": msg, "type": "value_error"}]))


@pytest.mark.parametrize(
    "headers, got",
    [
        ({}, "the request has no Content-Type"),
        ({"content-type": "application/x-www-form-urlencoded"}, "got `application/x-www-form-urlencoded`"),
        ({"content-type": "text/plain"}, "got `text/plain`"),
    ],
)
def test_a_body_not_sent_as_json_says_to_send_json(client, headers, got):
    r = client.post("/v1/classify", content=b'{"points": [[0, 0], [4, 0], [4, 3]]}', headers=headers)
    detail = f"the body must be JSON: send a JSON object with the header `Content-Type: application/json` ({got})"
    _check(r, _problem("/v1/classify", detail, slug="unsupported-media-type", status=415))


def test_no_body(client):
    msg = "the request has no body; send a JSON object with the header `Content-Type: application/json`"
    r = client.post("/v1/classify")
    _check(r, _problem("/v1/classify", f"body: {msg}", [{"loc": ["body"], "msg": msg, "type": "missing"}]))


def test_wrong_json_types_are_named_in_json_terms(client):
    r = client.post("/v1/transitions/shortest", json={"source": "++++", "target": {"signs": "+++-"}})
    msg = "expected a JSON object; got a string"
    _check(r, _problem("/v1/transitions/shortest", f"body.source: {msg}",
                       [{"loc": ["body", "source"], "msg": msg, "type": "model_attributes_type"}]))
    r = client.post("/v1/classify", json={"points": "0 0 1 0 0 1"})
    assert r.json()["detail"] == "body.points: expected a JSON array; got a string"


def test_malformed_json_gives_the_position(client):
    r = client.post("/v1/classify", content=b'{"points": [[0, 0], ', headers={"content-type": "application/json"})
    _check(r, _problem("/v1/classify", "the body is not valid JSON: Expecting value at character 20",
                       [{"loc": ["body", 20], "msg": "Expecting value", "type": "json_invalid"}],
                       slug="malformed-json", status=400))


def test_missing_query_parameter(client):
    r = client.get("/v1/states")
    msg = "the query parameter `n` is required"
    _check(r, _problem("/v1/states", f"query.n: {msg}", [{"loc": ["query", "n"], "msg": msg, "type": "missing"}]))


def _raw(client, path, text: str):
    return client.post(path, content=text.encode(), headers={"content-type": "application/json"})


def test_duplicated_json_key_is_refused(client):
    r = _raw(client, "/v1/classify", '{"points": [[0, 0], [1, 0], [0, 1]], "points": [[0, 0], [0, 1], [1, 0]]}')
    expected = _problem("/v1/classify", "the key `points` appears twice in one object of the body: give each key once",
                        slug="duplicate-key")
    _check(r, {**expected, "key": "points", "in": "body"})


def test_duplicated_nested_key_is_refused(client):
    r = _raw(client, "/v1/transitions/shortest", '{"source": {"signs": "++++", "signs": "+++-"}, "target": {"signs": "+++-"}}')
    assert r.status_code == 422 and r.json()["key"] == "signs" and r.json()["in"] == "body"


def test_same_key_in_sibling_objects_is_fine(client):
    mesh = {"vertices": SQUARE + [[1, 1]], "corners": [0, 1, 2, 3]}
    r = client.post("/v1/mesh/distance", json={"meshes": [mesh, mesh]})
    assert r.status_code == 200


def test_escaped_duplicate_key_is_refused(client):
    r = _raw(client, "/v1/classify", '{"points": [[0, 0], [1, 0], [0, 1]], "tolerance": 0, "tol\\u0065rance": 1}')
    assert r.status_code == 422 and r.json()["key"] == "tolerance"


def test_repeated_query_parameter_is_refused(client):
    r = client.get("/v1/states?n=4&n=6")
    expected = _problem("/v1/states", "the query parameter `n` is given 2 times (?n=4&n=6): give it once", slug="duplicate-key")
    _check(r, {**expected, "key": "n", "in": "query"})
    assert client.get("/v1/states/graph?n=4&kind=sn&kind=sigma").json()["key"] == "kind"


def test_duplicate_key_checked_before_the_schema(client):
    r = _raw(client, "/v1/classify", '{"pts": 1, "pts": 2}')
    assert r.json()["type"] == "/problems/duplicate-key"


def test_unread_repeated_query_parameter_is_ignored(client):
    assert client.get("/livez?x=1&x=2").status_code == 200


@pytest.mark.parametrize(
    "text, key",
    [
        (b'{"a": 1, "a": 2}', "a"),
        (b'{"a": 1, "b": {"a": 2}}', None),
        (b'{"a": 1, "\\u0061": 2}', "a"),
        (b'{"m": [{"v": 1, "c": 2}, {"v": 1, "c": 2, "v": 3}]}', "v"),
        (b'{"s": "x\\": y", "t": 1}', None),
        (b'{"s": "\\"a\\": 1, \\"a\\": 2"}', None),
        (b'[1, 2]', None),
        (b'{"a" : 1, "b": [{"a" :2}], "a" :3}', "a"),
        (b'{"s": "{", "a": 1, "b": "}", "a": 2}', "a"),
        (b'{"a": {"x": 1}, "b": {"x": 2}}', None),
        (b'{"a": {"x": 1}, "b": {"x": 2, "s": "}{", "x": 3}}', "x"),
    ],
)
def test_duplicate_key_scanner(text, key):
    from service.api.validation import duplicate_key

    assert duplicate_key(text) == key
