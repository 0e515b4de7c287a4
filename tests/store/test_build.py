"""The build: exact counts, a lossless round trip, witnesses re-checked from the file, and
atomicity (whatever fails, the previous store is left byte for byte)."""

import json
import os
import sqlite3

import numpy as np
import pytest

from service.core.errors import WitnessError
from service.store import build as build_mod
from service.store import models as m
from service.store.build import build_store, write_store
from service.store.content import canonical
from service.store.errors import BuildError, StoreError
from service.store.read import open_store

from .oracle import code_of, sign_string, strictly_between, triple_order

N5_COUNTS = {
    "3": {"strata": 2, "adjacencies": 1, "degree_set": [1]},
    "4": {"strata": 14, "adjacencies": 24, "degree_set": [3, 4]},
    "5": {"strata": 264, "adjacencies": 600, "degree_set": [4, 5]},
}


def _info(path):
    con = sqlite3.connect(path)
    try:
        return {k: json.loads(v) for k, v in con.execute("SELECT key, value FROM build_info")}
    finally:
        con.close()


def test_n5_counts_and_tables(store_path_n5):
    info = _info(store_path_n5)
    assert set(info) == set(m.REQUIRED_INFO_KEYS) | {"code_commit", "orbit_counts"}
    assert info["complete"] is True
    assert info["schema_version"] == "0002"
    assert info["parameters"] == {"n_max": 5, "n_values": [3, 4, 5], "orbit_n_values": [], "mode": "exact"}
    assert {n: {k: c[k] for k in ("strata", "adjacencies", "degree_set")} for n, c in info["counts"].items()} == N5_COUNTS
    assert info["table1"] == N5_COUNTS
    assert info["table2"] == {"3": {"sn": 1, "sigma": 2}, "4": {"sn": 2, "sigma": 5}, "5": {"sn": 3, "sigma": 23}}
    assert info["paper_table2"]["6"] == {"sn": 20, "sigma": 150}
    assert info["paper_table1"]["6"] == {
        "strata": 11904,
        "adjacencies": 30240,
        "degree_set": [2, 3, 4, 5, 6, 7, 9, 10],
    }
    assert info["counts"]["4"]["states"] == {"sn": 2, "sigma": 5, "cyclic": 5}
    assert info["counts"]["5"]["state_members"] == 264 * 5
    assert info["paper_missed"] == {n: {"count": 0, "file": None} for n in ("3", "4", "5")}
    assert len(info["content_sha256"]) == 64


def test_n5_rows(store_path_n5):
    con = sqlite3.connect(store_path_n5)
    try:
        per_n = dict(con.execute("SELECT n, COUNT(*) FROM strata GROUP BY n").fetchall())
        adj = dict(con.execute("SELECT n, COUNT(*) FROM adjacencies GROUP BY n").fetchall())
        first = con.execute("SELECT n, code, signs, minus_count, degree FROM strata ORDER BY n, code LIMIT 3").fetchall()
        sn4 = con.execute(
            "SELECT label, label_signs, size FROM states WHERE n = 4 AND kind = 'sn' ORDER BY label"
        ).fetchall()
        loops = con.execute(
            "SELECT a.count FROM state_adjacencies a JOIN states s ON s.id = a.state_a "
            "WHERE s.n = 3 AND s.kind = 'sn' AND a.state_a = a.state_b"
        ).fetchall()
        degree_sum = con.execute("SELECT SUM(degree) FROM strata WHERE n = 5").fetchone()[0]
    finally:
        con.close()
    assert per_n == {3: 2, 4: 14, 5: 264}
    assert adj == {3: 1, 4: 24, 5: 600}
    assert first == [(3, 0, "+", 0, 1), (3, 1, "-", 1, 1), (4, 0, "++++", 0, 4)]
    assert sn4 == [(0, "++++", 6), (1, "+++-", 8)]
    assert loops == [(1,)]  # the two strata of 3 points are one S_3-state: a self-loop
    assert degree_sum == 2 * 600


def test_round_trip_is_lossless(store_path_n5, stratifications_n5):
    with open_store(store_path_n5) as store:
        assert store.n_values() == [3, 4, 5]
        for n, built in stratifications_n5.items():
            built = canonical(built)
            loaded = store.load(n)
            assert loaded.n == n and loaded.mode == "exact"
            for f in ("codes", "witnesses", "edge_a", "edge_b", "edge_triple", "edge_middle", "edge_witness"):
                a, b = getattr(built, f), getattr(loaded, f)
                assert a.shape == b.shape and a.dtype == b.dtype == np.int64, f
                assert np.array_equal(a, b), f
            assert list(loaded.states) == list(built.states)
            for kind in built.states:
                assert np.array_equal(loaded.states[kind], built.states[kind]), kind
            assert loaded.degree_set() == built.degree_set()
            assert loaded.extra == {k: v for k, v in built.extra.items() if k != "paper_missed"}


def _recheck_file(path, n_values):
    """Every stored witness, re-checked with Python integers straight from the file."""
    con = sqlite3.connect(path)
    checked = 0
    try:
        for n in n_values:
            for code, signs, witness in con.execute(
                "SELECT code, signs, witness FROM strata WHERE n = ?", (n,)
            ):
                pts = json.loads(witness)
                assert len(pts) == n and all(abs(c) < 2**31 for p in pts for c in p)
                assert sign_string(pts) == signs and code_of(signs) == code
                checked += 1
            strata = dict(con.execute("SELECT code, signs FROM strata WHERE n = ?", (n,)))
            order = triple_order(n)
            for a, b, pos, tri, mid, witness in con.execute(
                "SELECT code_a, code_b, triple_pos, triple, middle, wall_witness FROM adjacencies WHERE n = ?",
                (n,),
            ):
                pts = json.loads(witness)
                sa, sb = strata[a], strata[b]
                assert a < b and order[pos] == tuple(map(int, tri.split(",")))
                assert [i for i in range(len(sa)) if sa[i] != sb[i]] == [pos]
                assert sign_string(pts) == sa[:pos] + "0" + sa[pos + 1 :]
                others = [pts[i - 1] for i in order[pos] if i != mid]
                assert mid in order[pos] and strictly_between(pts[mid - 1], *others)
                checked += 1
    finally:
        con.close()
    return checked


def test_witnesses_recheck_from_the_file(store_path_n5):
    assert _recheck_file(store_path_n5, [3, 4, 5]) == 2 + 14 + 264 + 1 + 24 + 600


def test_n6_store(store_info_n6, store_path_n6):
    info = store_info_n6
    assert info["table1"]["6"] == {"strata": 11904, "adjacencies": 36000, "degree_set": [5, 6, 7, 9, 10]}
    assert info["table2"]["6"] == {"sn": 20, "sigma": 150}
    assert info["counts"]["6"]["states"]["sn"] == 20
    assert info["paper_missed"]["6"] == {"count": 5760, "file": "paper_missed_n6.jsonl"}
    assert info["paper_missed"]["5"] == {"count": 0, "file": None}
    missed = store_path_n6.parent / "paper_missed_n6.jsonl"
    assert info["paper_missed_files"] == {"6": str(missed)}
    assert sorted(p.name for p in store_path_n6.parent.iterdir()) == ["clothstrata.sqlite", "paper_missed_n6.jsonl"]
    rows = [json.loads(line) for line in missed.read_text().splitlines()]
    assert len(rows) == 5760 == 36000 - 30240
    con = sqlite3.connect(store_path_n6)
    try:
        stored = {
            (sa, sb, tri)
            for sa, sb, tri in con.execute(
                "SELECT x.signs, y.signs, a.triple FROM adjacencies a "
                "JOIN strata x ON x.n = a.n AND x.code = a.code_a "
                "JOIN strata y ON y.n = a.n AND y.code = a.code_b WHERE a.n = 6"
            )
        }
    finally:
        con.close()
    order = triple_order(6)
    for r in rows:
        assert set(r) == {"a", "b", "triple", "witness"}
        assert (r["a"], r["b"], ",".join(map(str, r["triple"]))) in stored
        pos = order.index(tuple(r["triple"]))
        assert sign_string(r["witness"]) == r["a"][:pos] + "0" + r["a"][pos + 1 :]


def test_n6_witnesses_recheck_from_the_file(store_path_n6):
    assert _recheck_file(store_path_n6, [6]) == 11904 + 36000


# ------------------------------------------------------------------ atomicity


def _boom(*a, **k):
    raise RuntimeError("injected")


def _raise_after_first_chunk(orig):
    def rows(*args):
        it = orig(*args)
        yield next(it)
        raise RuntimeError("injected")

    return rows


INJECTIONS = {
    "migrations": lambda mp: mp.setattr(build_mod, "upgrade_head", _boom),
    "rows": lambda mp: mp.setattr(build_mod, "content_rows", _raise_after_first_chunk(build_mod.content_rows)),
    "build_info": lambda mp: mp.setattr(build_mod, "_write_info", _boom),
    "verify": lambda mp: mp.setattr(build_mod, "first_difference", lambda a, b: "codes"),
    "fsync": lambda mp: mp.setattr(build_mod, "_fsync", _boom),
    "rename": lambda mp: mp.setattr(build_mod.os, "replace", _boom),
    "interrupt": lambda mp: mp.setattr(
        build_mod, "_write_info", lambda *a: (_ for _ in ()).throw(KeyboardInterrupt())
    ),
}


@pytest.mark.parametrize("where", sorted(INJECTIONS))
def test_failure_leaves_previous_store_untouched(where, store_path_n5, stratifications_n5, copy_store, monkeypatch):
    path = copy_store(store_path_n5)
    before = path.read_bytes()
    small = {3: stratifications_n5[3], 4: stratifications_n5[4]}  # a different store
    INJECTIONS[where](monkeypatch)
    with pytest.raises((RuntimeError, BuildError, KeyboardInterrupt)):
        write_store(path, small)
    monkeypatch.undo()
    assert path.read_bytes() == before
    assert sorted(p.name for p in path.parent.iterdir()) == ["clothstrata.sqlite"]
    with open_store(path) as store:
        assert store.n_values() == [3, 4, 5]


def test_successful_rebuild_replaces_the_store(store_path_n5, stratifications_n5, copy_store):
    path = copy_store(store_path_n5)
    info = write_store(path, {3: stratifications_n5[3]})
    assert info["parameters"]["n_values"] == [3]
    assert sorted(p.name for p in path.parent.iterdir()) == ["clothstrata.sqlite"]
    with open_store(path) as store:
        assert store.n_values() == [3]
        assert store.build_info()["content_sha256"] == info["content_sha256"]


def _tampered(s, **fields):
    from dataclasses import replace

    return replace(s, **{k: v.copy() for k, v in fields.items()})


def test_a_bad_witness_is_refused_before_writing(store_path_n5, stratifications_n5, copy_store):
    path = copy_store(store_path_n5)
    before = path.read_bytes()
    s = stratifications_n5[4]
    w = s.witnesses.copy()
    w[0, 0] = w[0, 1]  # two coincident points: the signs change
    bad = _tampered(s, witnesses=w)
    with pytest.raises(BuildError, match="n=4: the witness of stratum 0 does not realise it"):
        write_store(path, {4: bad})
    assert path.read_bytes() == before


def test_a_bad_wall_witness_is_refused(stratifications_n5, tmp_path):
    s = stratifications_n5[4]
    ew = s.edge_witness.copy()
    ew[0] = s.witnesses[s.edge_a[0]]  # off the wall
    with pytest.raises(BuildError, match="wall witness"):
        write_store(tmp_path / "x.sqlite", {4: _tampered(s, edge_witness=ew)})
    assert list(tmp_path.iterdir()) == []


def test_the_core_verifier_runs_before_writing(monkeypatch, tmp_path):
    import service.core.build.stratify as stratify

    def fail(s):
        raise WitnessError(f"n={s.n}: injected")

    monkeypatch.setattr(stratify, "verify_stratification", fail)
    with pytest.raises(WitnessError, match="n=3: injected"):
        build_store(tmp_path / "x.sqlite", n_max=3)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"n_max": 9}, "n_max must be from 3 to 8; got 9"),
        ({"n_max": 2}, "n_max must be from 3 to 8; got 2"),
        ({"n_max": True}, "n_max must be an integer from 3 to 8; got True"),
        ({"mode": "fast"}, "mode must be one of exact, paper; got 'fast'"),
        ({"n_max": 7, "mode": "paper"}, "the paper's adjacency test stops at n = 6; build n_max=7 in exact mode"),
    ],
)
def test_bad_parameters(kwargs, message, tmp_path):
    with pytest.raises(StoreError) as e:
        build_store(tmp_path / "x.sqlite", **kwargs)
    assert str(e.value) == message
    assert list(tmp_path.iterdir()) == []


def test_in_memory_sqlite_is_refused():
    with pytest.raises(StoreError, match="must be a SQLite file"):
        build_store("sqlite://", n_max=3)


def test_paper_mode_n5(tmp_path):
    stale = tmp_path / "paper_missed_n5.jsonl"  # left by an earlier exact build of another store
    stale.write_text("old\n")
    info = build_store(tmp_path / "p.sqlite", n_max=5, mode="paper")
    assert not stale.exists()
    assert info["parameters"]["mode"] == "paper"
    assert info["table1"] == N5_COUNTS
    assert info["paper_missed"] == {}
    assert info["paper_missed_files"] == {}
    with open_store(tmp_path / "p.sqlite") as store:
        assert store.load(5).mode == "paper"


def test_progress_reports_every_stage(tmp_path):
    seen = {}

    def progress(stage, done, total):
        assert 0 <= done <= total
        seen[stage] = (done, total)

    build_store(tmp_path / "x.sqlite", n_max=4, progress=progress)
    assert seen["write"][0] == seen["write"][1] == 2 + 1 + 14 + 24 + (2 + 2 + 1) + 3 * 2 + (2 + 5 + 5) + 3 * 14 + 3 + 9
    assert seen["verify store"] == (2, 2)
    assert seen["n=4 verify"] == (1, 1)
    assert {s.split(" ", 1)[0] if s.startswith("n=") else s for s in seen} == {"n=3", "n=4", "write", "verify store"}


def test_missed_files_go_beside_the_store(tmp_path, stratifications_n5):
    """An exact build writes paper_missed_n<n>.jsonl only for nonempty lists, and removes a
    stale one when the list became empty."""
    from dataclasses import replace

    s4 = stratifications_n5[4]
    fake = [{"a": "++++", "b": "+++-", "triple": [2, 3, 4], "witness": s4.edge_witness[0].tolist()}]
    stale = tmp_path / "paper_missed_n3.jsonl"
    stale.write_text("old\n")
    info = write_store(
        tmp_path / "x.sqlite",
        {3: stratifications_n5[3], 4: replace(s4, extra={**s4.extra, "paper_missed": fake})},
    )
    assert info["paper_missed_files"] == {"4": str(tmp_path / "paper_missed_n4.jsonl")}
    assert not stale.exists()
    assert [json.loads(x) for x in (tmp_path / "paper_missed_n4.jsonl").read_text().splitlines()] == fake
    assert info["paper_missed"] == {"3": {"count": 0, "file": None}, "4": {"count": 1, "file": "paper_missed_n4.jsonl"}}


def test_build_does_not_depend_on_the_current_directory(tmp_path, monkeypatch, stratifications_n5):
    monkeypatch.chdir(tmp_path)
    os.mkdir("elsewhere")
    monkeypatch.chdir("elsewhere")
    write_store("../rel.sqlite", {3: stratifications_n5[3]})
    assert (tmp_path / "rel.sqlite").is_file()
