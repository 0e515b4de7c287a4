"""The clothstrata command: exact output, one-line errors, exit statuses."""

import json
import os
import re
import subprocess
import sys
import types

import pytest

from service.cli import main

from .oracle import sign_string, triple_order


def run(capsys, *argv):
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


@pytest.mark.parametrize(
    "argv, message",
    [
        (["build", "--n-max", "9"], "argument --n-max: must be from 3 to 8; got 9"),
        (["build", "--n-max", "six"], "argument --n-max: must be an integer from 3 to 8; got 'six'"),
        (["build", "--adjacency", "fast"], "argument --adjacency: invalid choice: 'fast' (choose from 'exact', 'paper')"),
        (["export", "strata", "--n", "9"], "argument --n: must be from 3 to 8; got 9"),
        (["export", "strata"], "the following arguments are required: --n"),
        (["export", "faces", "--n", "4"], "argument what: invalid choice: 'faces' (choose from 'strata', 'adjacencies')"),
        (["serve", "--port", "70000"], "argument --port: must be from 0 to 65535; got 70000"),
        (["frobnicate"], "argument COMMAND: invalid choice: 'frobnicate' (choose from 'build', 'tables', 'export', 'serve', 'label', 'simulate', 'learn')"),
        ([], "the following arguments are required: COMMAND"),
    ],
)
def test_bad_arguments(capsys, argv, message):
    status, out, err = run(capsys, *argv)
    assert status == 2
    assert out == ""
    assert err == f"clothstrata: error: {message}\n"


def test_missing_store(capsys, tmp_path):
    missing = tmp_path / "none.sqlite"
    for argv in (["tables"], ["export", "strata", "--n", "4"]):
        status, out, err = run(capsys, *argv, "--database-url", str(missing))
        assert (status, out) == (1, "")
        assert err == f"clothstrata: error: no store at {missing} (run `clothstrata build`)\n"


def test_n_not_in_store(capsys, store_path_n5):
    status, out, err = run(capsys, "export", "adjacencies", "--n", "6", "--database-url", str(store_path_n5))
    assert (status, out) == (1, "")
    assert err == "clothstrata: error: n=6 is not in this store (n = [3, 4, 5]); rebuild with --n-max 6\n"


@pytest.mark.parametrize(
    "url, start",
    [
        ("sqlite://", "clothstrata: error: the store must be a SQLite file, not sqlite://"),
        ("nosuchdb://x/y", "clothstrata: error: cannot use nosuchdb://x/y: Can't load plugin: sqlalchemy.dialects:nosuchdb"),
        ("postgresql+psycopg://u:secret@127.0.0.1:9/db", "clothstrata: error: cannot "),
    ],
)
def test_unusable_database(capsys, tmp_path, url, start):
    status, out, err = run(capsys, "build", "--n-max", "3", "--quiet", "--database-url", url)
    assert (status, out) == (1, "")
    assert err.startswith(start) and err.count("\n") == 1
    assert "secret" not in err


def test_tables_from_a_store(capsys, store_path_n5):
    status, out, err = run(capsys, "tables", "--database-url", str(store_path_n5))
    assert (status, err) == (0, "")
    assert out.splitlines() == [
        "Table 1 (adjacency: exact)",
        "",
        " n         strata    adjacencies  degree set                                  vs paper",
        "-" * 86,
        " 3          2 / 2          1 / 1  1 / 1                                       match",
        " 4        14 / 14        24 / 24  3,4 / 3,4                                   match",
        " 5      264 / 264      600 / 600  4,5 / 4,5                                   match",
        "",
        "Table 2",
        "",
        " n   S_n-states  sigma*-states  vs paper",
        "-" * 40,
        " 3        1 / 1          2 / 2  match",
        " 4        2 / 2          5 / 5  match",
        " 5        3 / 3        23 / 23  match",
        "",
        "(ours / paper's)",
    ]


def test_tables_n6_mark_the_difference(capsys, store_path_n6):
    status, out, err = run(capsys, "tables", "--database-url", str(store_path_n6))
    assert status == 0
    lines = out.splitlines()
    assert " 6  11904 / 11904  36000 / 30240  5,6,7,9,10 / 2,3,4,5,6,7,9,10               differs" in lines
    assert " 6      20 / 20      150 / 150  match" in lines
    assert lines[-1] == "adjacencies the paper's test misses: n=6: 5760"


def test_export_strata(capsys, store_path_n5):
    status, out, err = run(capsys, "export", "strata", "--n", "4", "--database-url", str(store_path_n5))
    assert (status, err) == (0, "")
    rows = [json.loads(x) for x in out.splitlines()]
    assert len(rows) == 14
    assert rows[0] == {
        "signs": "++++",
        "witness": rows[0]["witness"],
        "states": {"sn": "++++", "sigma": "++++", "cyclic": "++++"},
    }
    assert [r["signs"] for r in rows] == sorted(r["signs"] for r in rows)
    assert "+-+-" not in {r["signs"] for r in rows} and "-+-+" not in {r["signs"] for r in rows}
    for r in rows:
        assert set(r) == {"signs", "witness", "states"}
        assert sign_string(r["witness"]) == r["signs"]
        assert r["states"]["sn"] in ("++++", "+++-")


def test_export_adjacencies(capsys, store_path_n5):
    status, out, err = run(capsys, "export", "adjacencies", "--n", "5", "--database-url", str(store_path_n5))
    assert (status, err) == (0, "")
    rows = [json.loads(x) for x in out.splitlines()]
    assert len(rows) == 600
    order = triple_order(5)
    for r in rows:
        assert set(r) == {"a", "b", "triple", "witness"}
        pos = order.index(tuple(r["triple"]))
        assert [i for i in range(10) if r["a"][i] != r["b"][i]] == [pos]
        assert sign_string(r["witness"]) == r["a"][:pos] + "0" + r["a"][pos + 1 :]


def test_build_quiet_prints_nothing(capsys, tmp_path):
    path = tmp_path / "q.sqlite"
    assert run(capsys, "build", "--n-max", "4", "--quiet", "--database-url", str(path)) == (0, "", "")
    assert path.is_file()


def test_build_command(capsys, tmp_path):
    path = tmp_path / "b.sqlite"
    status, out, err = run(capsys, "build", "--n-max", "4", "--database-url", str(path))
    assert status == 0
    # not a terminal: one line per step, when it is done
    assert [re.sub(r"\(\d+\.\d s\)$", "(t)", x) for x in err.splitlines()] == [
        "clothstrata: n=3 computed and verified (t)",
        "clothstrata: n=4 computed and verified (t)",
        "clothstrata: store written (t)",
        "clothstrata: store re-verified as written (t)",
    ]
    lines = out.splitlines()
    assert lines[0].startswith(f"built sqlite:///{path} in ")
    assert " 4        14 / 14        24 / 24  3,4 / 3,4                                   match" in lines
    assert " 4        2 / 2          5 / 5  match" in lines
    assert path.is_file()


def test_build_default_location(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    status, out, err = run(capsys, "build", "--n-max", "3", "--quiet")
    assert status == 0
    assert (tmp_path / "data" / "clothstrata.sqlite").is_file()
    monkeypatch.setenv("CLOTHSTRATA_DATABASE_URL", str(tmp_path / "env.sqlite"))
    status, out, err = run(capsys, "build", "--n-max", "3", "--quiet")
    assert status == 0 and (tmp_path / "env.sqlite").is_file()


def _fake_server(monkeypatch):
    """service.api.server with the real settings but no socket and no uvicorn: run() records."""
    from service.api import server as real

    calls = []
    mod = types.ModuleType("service.api.server")
    mod.ServeError, mod.settings_for = real.ServeError, real.settings_for
    mod.bind = lambda host, port: ("socket", host, port)
    mod.run = lambda settings, sock: calls.append(
        {"host": settings.host, "port": settings.port, "database_url": settings.database_url, "sock": sock}
    )
    monkeypatch.setitem(sys.modules, "service.api.server", mod)
    return calls


def test_serve_uses_an_existing_store(capsys, monkeypatch, store_path_n5, copy_store):
    path = copy_store(store_path_n5)
    calls = _fake_server(monkeypatch)
    import service.store.build as b

    monkeypatch.setattr(b, "build_store", lambda *a, **k: pytest.fail("must not rebuild"))
    status, out, err = run(capsys, "serve", "--port", "8123", "--database-url", str(path))
    assert status == 0
    assert calls == [{"host": "127.0.0.1", "port": 8123, "database_url": f"sqlite:///{path}",
                      "sock": ("socket", "127.0.0.1", 8123)}]


def test_serve_builds_a_missing_store(capsys, monkeypatch, tmp_path):
    calls = _fake_server(monkeypatch)
    import service.store.build as b

    built = []
    monkeypatch.setattr(b, "build_store", lambda url, **k: built.append((url, k)))
    path = tmp_path / "new.sqlite"
    status, out, err = run(capsys, "serve", "--host", "0.0.0.0", "--database-url", str(path))
    assert status == 0
    assert [(u, k["n_max"], k["mode"]) for u, k in built] == [(f"sqlite:///{path}", 6, "exact")]
    assert calls == [{"host": "0.0.0.0", "port": 8000, "database_url": f"sqlite:///{path}",
                      "sock": ("socket", "0.0.0.0", 8000)}]
    assert "no store yet; building it" in err


def test_serve_does_not_rebuild_a_damaged_store(capsys, monkeypatch, store_path_n5, copy_store):
    """A store that exists but fails its checks is served as is: /readyz reports why."""
    import sqlite3

    path = copy_store(store_path_n5)
    con = sqlite3.connect(path)
    con.execute("UPDATE strata SET degree = 0 WHERE n = 3")
    con.commit()
    con.close()
    calls = _fake_server(monkeypatch)
    status, out, err = run(capsys, "serve", "--database-url", str(path))
    assert status == 0 and len(calls) == 1


def test_console_script_has_no_traceback(tmp_path):
    exe = [sys.executable, "-m", "service.cli"]
    r = subprocess.run([*exe, "export", "strata", "--n", "4", "--database-url", str(tmp_path / "x")], capture_output=True, text=True)
    assert r.returncode == 1
    assert r.stdout == ""
    assert r.stderr == f"clothstrata: error: no store at {tmp_path / 'x'} (run `clothstrata build`)\n"
    r = subprocess.run([*exe, "build", "--n-max", "0"], capture_output=True, text=True, cwd=tmp_path)
    assert (r.returncode, r.stderr) == (2, "clothstrata: error: argument --n-max: must be from 3 to 8; got 0\n")
    assert list(tmp_path.iterdir()) == []


def test_export_to_a_closed_pipe(store_path_n5):
    """`clothstrata export ... | head -1` ends quietly."""
    p = subprocess.Popen(
        [sys.executable, "-m", "service.cli", "export", "adjacencies", "--n", "5", "--database-url", str(store_path_n5)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    first = p.stdout.readline()
    p.stdout.close()
    err = p.stderr.read()
    p.wait()
    assert json.loads(first)["a"] == "++++++++++"
    assert b"Traceback" not in err


def test_the_first_build_in_serve_shows_progress(capsys, monkeypatch, tmp_path):
    """Not a terminal (a log, a container): one line per step of the build, on stderr."""
    _fake_server(monkeypatch)
    import service.store.build as b

    def fake_build(url, progress, notify, **k):
        for n in (3, 4):
            progress(f"n={n} sample strata", 1, 2)
            progress(f"n={n} verify", 1, 1)
        notify("another build of x is running (pid 1, lock y); waiting for it to finish")
        progress("write", 5, 5)
        progress("verify store", 2, 2)

    monkeypatch.setattr(b, "build_store", fake_build)
    status, out, err = run(capsys, "serve", "--database-url", str(tmp_path / "s.sqlite"))
    assert (status, out) == (0, "")
    assert [re.sub(r"\(\d+\.\d s\)$", "(t)", x) for x in err.splitlines()] == [
        "clothstrata: no store yet; building it (exact, n <= 6)",
        "clothstrata: n=3 computed and verified (t)",
        "clothstrata: n=4 computed and verified (t)",
        "clothstrata: another build of x is running (pid 1, lock y); waiting for it to finish",
        "clothstrata: store written (t)",
        "clothstrata: store re-verified as written (t)",
    ]


def test_build_on_a_terminal_shows_one_bar_per_step(monkeypatch, tmp_path):
    import tqdm as tqdm_mod

    from service.cli import _Bars
    from service.store.build import build_store

    made = []
    real = tqdm_mod.tqdm

    def counting(*a, **k):
        bar = real(*a, **{**k, "file": open(os.devnull, "w")})  # noqa: SIM115
        made.append(k["desc"])
        return bar

    monkeypatch.setattr(tqdm_mod, "tqdm", counting)
    bars = _Bars(enabled=True, tty=True)
    build_store(tmp_path / "t.sqlite", n_max=5, progress=bars, notify=bars.notify)
    bars.close()
    assert [d.split(" ")[0] if d.startswith("n=") else d for d in made] == ["n=3", "n=4", "n=5", "write", "verify store"]
