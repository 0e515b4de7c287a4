"""The reader: read-only, refuses stores it cannot vouch for, and answers lookups exactly."""

import sqlite3
import threading

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sqlalchemy import text
from sqlalchemy.exc import OperationalError

from service.store.errors import StoreUnavailable
from service.store.read import open_store

from .oracle import code_of, sign_string


def _sql(path, *statements):
    con = sqlite3.connect(path)
    try:
        for s in statements:
            con.execute(s)
        con.commit()
    finally:
        con.close()


def test_read_only_refuses_writes(store_path_n5):
    before = store_path_n5.read_bytes()
    with open_store(store_path_n5) as store:
        with store.engine.connect() as conn:
            with pytest.raises(OperationalError, match="attempt to write a readonly database"):
                conn.execute(text("DELETE FROM strata"))
            with pytest.raises(OperationalError, match="attempt to write a readonly database"):
                conn.execute(text("CREATE TABLE x (a INTEGER)"))
    assert store_path_n5.read_bytes() == before


def test_missing_file(tmp_path):
    with pytest.raises(StoreUnavailable) as e:
        open_store(tmp_path / "nope.sqlite")
    assert e.value.kind == "missing"
    assert e.value.reason == f"no store at {tmp_path / 'nope.sqlite'} (run `clothstrata build`)"
    assert not (tmp_path / "nope.sqlite").exists()  # opening did not create it


def test_empty_database(tmp_path):
    path = tmp_path / "empty.sqlite"
    sqlite3.connect(path).close()
    with pytest.raises(StoreUnavailable) as e:
        open_store(path)
    assert e.value.kind == "missing"
    assert "holds no clothstrata store" in e.value.reason


def test_tampered_witness_is_a_sha_mismatch(store_path_n5, copy_store):
    path = copy_store(store_path_n5)
    _sql(path, "UPDATE strata SET witness = '[[0,0],[1,0],[0,1],[5,5]]' WHERE n = 4 AND code = 0")
    with pytest.raises(StoreUnavailable) as e:
        open_store(path)
    assert e.value.kind == "sha256"
    assert "content sha256" in e.value.reason and "(the store was modified; rebuild it)" in e.value.reason
    store = open_store(path, verify=False)  # opening without verify works; check() refuses
    with pytest.raises(StoreUnavailable) as e2:
        store.check()
    store.close()
    assert e2.value.kind == "sha256"


def test_tampered_state_membership_is_a_sha_mismatch(store_path_n5, copy_store):
    path = copy_store(store_path_n5)
    _sql(path, "UPDATE state_adjacencies SET count = count + 1 WHERE rowid = 1")
    with pytest.raises(StoreUnavailable) as e:
        open_store(path)
    assert e.value.kind == "sha256"


def test_deleted_row_is_a_count_mismatch(store_path_n5, copy_store):
    path = copy_store(store_path_n5)
    _sql(path, "DELETE FROM adjacencies WHERE n = 5 AND rowid IN (SELECT rowid FROM adjacencies WHERE n = 5 LIMIT 1)")
    with pytest.raises(StoreUnavailable) as e:
        open_store(path)
    assert e.value.kind == "counts"
    assert e.value.reason.endswith("adjacencies for n=5 has 599 rows, build_info says 600")


def test_wrong_schema_version(store_path_n5, copy_store):
    path = copy_store(store_path_n5)
    _sql(path, "UPDATE alembic_version SET version_num = '0000'")
    with pytest.raises(StoreUnavailable) as e:
        open_store(path)
    assert e.value.kind == "schema"
    assert "has schema version 0000; this code needs 0002 (rebuild the store)" in e.value.reason


@pytest.mark.parametrize("key", ["complete", "content_sha256", "counts"])
def test_incomplete_build_info(key, store_path_n5, copy_store):
    path = copy_store(store_path_n5)
    _sql(path, f"DELETE FROM build_info WHERE key = '{key}'")
    with pytest.raises(StoreUnavailable) as e:
        open_store(path)
    assert e.value.kind == "incomplete"
    assert e.value.reason.endswith(f"is incomplete (build_info lacks {key})")


def test_not_a_database(tmp_path):
    path = tmp_path / "junk.sqlite"
    path.write_bytes(b"this is not sqlite" * 100)
    with pytest.raises(StoreUnavailable) as e:
        open_store(path)
    assert e.value.kind == "unreachable"
    assert "file is not a database" in e.value.reason


def test_build_info(store_path_n5):
    with open_store(store_path_n5) as store:
        info = store.build_info()
        info["counts"] = None  # a copy: the reader's own is untouched
        assert store.build_info()["counts"]["4"]["strata"] == 14
        assert store.n_values() == [3, 4, 5]


def test_stratum_lookup(store_path_n5):
    with open_store(store_path_n5) as store:
        s = store.stratum(4, 0)
        assert s["signs"] == "++++" and s["code"] == 0 and s["n"] == 4
        assert s["minus_count"] == 0 and s["degree"] == 4
        assert sign_string(s["witness"]) == "++++"
        assert {k: (v["label_signs"], v["size"]) for k, v in s["states"].items()} == {
            "sn": ("++++", 6),
            "sigma": ("++++", 1),
            "cyclic": ("++++", 1),
        }
        assert store.stratum(4, 5) is None  # "+-+-" breaks the 4-point pattern: no stratum
        with pytest.raises(KeyError):
            store.stratum(6, 0)


def test_neighbours(store_path_n5):
    with open_store(store_path_n5) as store:
        nb = store.neighbours(4, 0)
        assert [(x["code"], x["signs"], x["triple"], x["triple_pos"]) for x in nb] == [
            (1, "+++-", (2, 3, 4), 3),
            (2, "++-+", (1, 3, 4), 2),
            (4, "+-++", (1, 2, 4), 1),
            (8, "-+++", (1, 2, 3), 0),
        ]
        for x in nb:
            pos = x["triple_pos"]
            assert sign_string(x["witness"]) == "++++"[:pos] + "0" + "++++"[pos + 1 :]
            assert x["middle"] in x["triple"]
        # symmetric: 0 is among the neighbours of each neighbour
        for x in nb:
            assert 0 in [y["code"] for y in store.neighbours(4, x["code"])]
        assert sum(len(store.neighbours(5, c)) for c in store.load(5).codes.tolist()) == 2 * 600


def test_states_and_state_graph(store_path_n5):
    with open_store(store_path_n5) as store:
        assert [(s["label_signs"], s["size"]) for s in store.states(4, "sn")] == [("++++", 6), ("+++-", 8)]
        assert [s["label"] for s in store.states(4, "sigma")] == [0, 1, 3, 7, 15]
        assert store.states(4, "nosuchkind") == []
        assert store.state_kinds(5) == ["sn", "sigma", "cyclic", "gamma_mn_4", "gamma_nm_4"]
        assert store.state_adjacencies(4, "sigma") == [
            {"a": 0, "b": 1, "count": 4},
            {"a": 1, "b": 3, "count": 8},
            {"a": 3, "b": 7, "count": 8},
            {"a": 7, "b": 15, "count": 4},
        ]
        assert store.state_adjacencies(3, "sn") == [{"a": 0, "b": 0, "count": 1}]
        assert sum(e["count"] for e in store.state_adjacencies(5, "sn")) == 600


def test_load_unknown_n(store_path_n5):
    with open_store(store_path_n5) as store:
        with pytest.raises(KeyError, match=r"n=7 is not in this store \(n = \[3, 4, 5\]\)"):
            store.load(7)


def test_concurrent_reads(store_path_n5):
    with open_store(store_path_n5) as store:
        errors, results = [], []
        codes = store.load(5).codes[:4].tolist()

        def work():
            try:
                for c in codes:
                    results.append(len(store.neighbours(5, c)))
            except Exception as exc:  # pragma: no cover - reported below
                errors.append(exc)

        threads = [threading.Thread(target=work) for _ in range(8)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        assert errors == [] and len(results) == 32 and set(results) <= {4, 5}


points5 = st.lists(
    st.tuples(st.integers(-1000, 1000), st.integers(-1000, 1000)), min_size=5, max_size=5, unique=True
)


@pytest.fixture(scope="module")
def reader_n5(store_path_n5):
    store = open_store(store_path_n5)
    yield store
    store.close()


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(points5)
def test_random_configurations_classify_into_stored_strata(reader_n5, pts):
    """Every configuration in general position lies in a stored stratum, whose prefix of the
    first 4 points is a stored stratum of 4 points."""
    signs = sign_string(pts)
    if "0" in signs:
        return
    s = reader_n5.stratum(5, code_of(signs))
    assert s is not None and s["signs"] == signs
    assert reader_n5.stratum(4, code_of(signs[:4]))["signs"] == signs[:4]
