"""The same models, migrations, build and reader on PostgreSQL.

Runs only when ``CLOTHSTRATA_TEST_POSTGRES_URL`` names a database the tests may wipe, e.g.
``postgresql+psycopg://postgres@127.0.0.1:55432/clothstrata_test`` (and psycopg is
installed: ``pip install -e '.[postgres]'``); skipped otherwise.
"""

import numpy as np
import pytest
from postgres_db import empty_postgres


@pytest.fixture(scope="module")
def pg_url():
    return empty_postgres()


def test_migrations_match_models(pg_url):
    from alembic.autogenerate import compare_metadata
    from alembic.migration import MigrationContext
    from sqlalchemy import create_engine

    from service.store import models as m
    from service.store.migrate import upgrade_head

    engine = create_engine(pg_url)
    with engine.begin() as conn:
        upgrade_head(conn)
    with engine.connect() as conn:
        diff = compare_metadata(MigrationContext.configure(conn, opts={"compare_type": True}), m.metadata)
    engine.dispose()
    assert diff == []


def test_build_read_tamper_rebuild(pg_url, stratifications_n5, tmp_path, monkeypatch):
    from sqlalchemy import create_engine, text

    from service.store import build as build_mod
    from service.store.build import write_store
    from service.store.content import canonical
    from service.store.errors import StoreUnavailable
    from service.store.read import open_store

    info = write_store(pg_url, stratifications_n5, missed_dir=tmp_path)
    with open_store(pg_url) as store:
        assert store.n_values() == [3, 4, 5]
        assert store.build_info()["content_sha256"] == info["content_sha256"]
        loaded = store.load(5)
        assert np.array_equal(loaded.edge_witness, canonical(stratifications_n5[5]).edge_witness)
        assert [x["code"] for x in store.neighbours(4, 0)] == [1, 2, 4, 8]

    # a failing rebuild rolls back: the previous build is still served
    monkeypatch.setattr(build_mod, "_write_info", lambda *a: (_ for _ in ()).throw(RuntimeError("injected")))
    with pytest.raises(RuntimeError, match="injected"):
        write_store(pg_url, {3: stratifications_n5[3]}, missed_dir=tmp_path)
    monkeypatch.undo()
    with open_store(pg_url) as store:
        assert store.n_values() == [3, 4, 5]

    engine = create_engine(pg_url)
    with engine.begin() as conn:
        conn.execute(text("UPDATE strata SET degree = degree + 1 WHERE n = 4 AND code = 0"))
    engine.dispose()
    with pytest.raises(StoreUnavailable) as e:
        open_store(pg_url)
    assert e.value.kind == "sha256"

    write_store(pg_url, {3: stratifications_n5[3]}, missed_dir=tmp_path)
    with open_store(pg_url) as store:
        assert store.n_values() == [3]


_PG_HOLDER = """
import sys
from service.store.locking import build_lock
with build_lock(sys.argv[1], sys.argv[2]):
    print("locked", flush=True)
    sys.stdin.read()
"""


def test_a_second_build_waits_for_the_advisory_lock(pg_url, stratifications_n5, tmp_path):
    """Two builds of one database: the second says who holds the lock and waits (before, two
    concurrent builds failed with a foreign-key violation)."""
    import subprocess
    import sys
    import threading
    import time
    from pathlib import Path

    from sqlalchemy.engine import make_url

    from service.store.build import write_store
    from service.store.errors import BuildBusy
    from service.store.read import open_store

    holder_dir, our_dir = tmp_path / "holder", tmp_path / "ours"  # two directories: only the database is shared
    holder = subprocess.Popen(
        [sys.executable, "-c", _PG_HOLDER, pg_url, str(holder_dir)],
        cwd=Path(__file__).resolve().parents[2],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    shown = make_url(pg_url).render_as_string(hide_password=True)
    try:
        assert holder.stdout.readline() == "locked\n"
        with pytest.raises(BuildBusy) as e:
            write_store(pg_url, {3: stratifications_n5[3]}, missed_dir=our_dir, wait=False)
        assert str(e.value).startswith(f"another build of {shown} is running (PostgreSQL backend pid ")
        assert str(e.value).endswith("); try again when it has finished")
        said, done = [], []
        t = threading.Thread(
            target=lambda: done.append(
                write_store(pg_url, {3: stratifications_n5[3]}, missed_dir=our_dir, notify=said.append)
            )
        )
        t.start()
        deadline = time.monotonic() + 30
        while not said and time.monotonic() < deadline:
            time.sleep(0.02)
        assert len(said) == 1 and said[0].endswith("; waiting for it to finish")
        time.sleep(0.2)
        assert t.is_alive()
    finally:
        holder.stdin.close()
        holder.wait(timeout=30)
    t.join(timeout=120)
    assert done and done[0]["parameters"]["n_values"] == [3]
    with open_store(pg_url) as store:
        assert store.n_values() == [3]
