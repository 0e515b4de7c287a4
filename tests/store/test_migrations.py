"""The Alembic migrations create exactly the schema of the models."""

import os
import subprocess
import sys
from pathlib import Path

import pytest
from alembic import command
from alembic.autogenerate import compare_metadata
from alembic.migration import MigrationContext
from sqlalchemy import create_engine, inspect

from service.store import models as m
from service.store.migrate import alembic_config, head_revision, upgrade_head

ROOT = Path(__file__).resolve().parents[2]


def _upgraded(path):
    engine = create_engine(f"sqlite:///{path}")
    with engine.begin() as conn:
        upgrade_head(conn)
    return engine


def test_head_is_the_models_schema_version():
    assert head_revision() == m.SCHEMA_VERSION == "0002"


def test_upgrade_head_matches_models(tmp_path):
    engine = _upgraded(tmp_path / "s.sqlite")
    with engine.connect() as conn:
        diff = compare_metadata(MigrationContext.configure(conn, opts={"compare_type": True}), m.metadata)
        insp = inspect(conn)
        tables = set(insp.get_table_names())
        version = conn.exec_driver_sql("SELECT version_num FROM alembic_version").scalar_one()
        indexes = {t: sorted(i["name"] for i in insp.get_indexes(t)) for t in m.metadata.tables}
        pks = {t: insp.get_pk_constraint(t)["constrained_columns"] for t in m.metadata.tables}
        fks = sorted(
            (t, tuple(fk["constrained_columns"]), fk["referred_table"], fk["name"])
            for t in m.metadata.tables
            for fk in insp.get_foreign_keys(t)
        )
    engine.dispose()
    assert diff == []
    assert tables == set(m.metadata.tables) | {"alembic_version"}
    assert version == "0002"
    assert indexes == {
        "strata": [],
        "adjacencies": ["ix_adjacencies_n_code_b"],
        "states": [],
        "state_members": ["ix_state_members_n_code"],
        "state_adjacencies": ["ix_state_adjacencies_state_b"],
        "build_info": [],
        "orbit_witnesses": [],
        "wall_witnesses": [],
        "arrays": [],
    }
    assert pks == {
        "strata": ["n", "code"],
        "adjacencies": ["n", "code_a", "code_b"],
        "states": ["id"],
        "state_members": ["state_id", "n", "code"],
        "state_adjacencies": ["state_a", "state_b"],
        "build_info": ["key"],
        "orbit_witnesses": ["n", "orbit"],
        "wall_witnesses": ["n", "wall"],
        "arrays": ["n", "idx"],
    }
    assert fks == [
        ("adjacencies", ("n", "code_a"), "strata", "fk_adjacencies_n_code_a_strata"),
        ("adjacencies", ("n", "code_b"), "strata", "fk_adjacencies_n_code_b_strata"),
        ("state_adjacencies", ("state_a",), "states", "fk_state_adjacencies_state_a_states"),
        ("state_adjacencies", ("state_b",), "states", "fk_state_adjacencies_state_b_states"),
        ("state_members", ("n", "code"), "strata", "fk_state_members_n_code_strata"),
        ("state_members", ("state_id",), "states", "fk_state_members_state_id_states"),
    ]


def test_compare_metadata_notices_a_difference(tmp_path):
    """The comparison above can fail: a schema without one index is reported."""
    engine = _upgraded(tmp_path / "s.sqlite")
    with engine.begin() as conn:
        conn.exec_driver_sql("DROP INDEX ix_state_members_n_code")
    with engine.connect() as conn:
        diff = compare_metadata(MigrationContext.configure(conn), m.metadata)
    engine.dispose()
    assert [d[0] for d in diff] == ["add_index"]
    assert diff[0][1].name == "ix_state_members_n_code"


def test_downgrade_base_removes_everything(tmp_path):
    path = tmp_path / "s.sqlite"
    _upgraded(path).dispose()
    command.downgrade(alembic_config(str(path)), "base")
    engine = create_engine(f"sqlite:///{path}")
    with engine.connect() as conn:
        assert set(inspect(conn).get_table_names()) == {"alembic_version"}
    engine.dispose()


def test_alembic_command_line_from_another_directory(tmp_path):
    """`alembic -c alembic.ini -x url=... upgrade head` works from any current directory."""
    path = tmp_path / "cli.sqlite"
    alembic = Path(sys.executable).with_name("alembic")
    env = {k: v for k, v in os.environ.items() if k != "CLOTHSTRATA_DATABASE_URL"}
    r = subprocess.run(
        [str(alembic), "-c", str(ROOT / "alembic.ini"), "-x", f"url=sqlite:///{path}", "upgrade", "head"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        env=env,
    )
    assert r.returncode == 0, r.stderr
    engine = create_engine(f"sqlite:///{path}")
    with engine.connect() as conn:
        assert set(inspect(conn).get_table_names()) == set(m.metadata.tables) | {"alembic_version"}
    engine.dispose()


def test_alembic_reads_the_environment_url(tmp_path):
    path = tmp_path / "env.sqlite"
    alembic = Path(sys.executable).with_name("alembic")
    env = dict(os.environ, CLOTHSTRATA_DATABASE_URL=str(path))
    r = subprocess.run(
        [str(alembic), "-c", str(ROOT / "alembic.ini"), "upgrade", "head"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        env=env,
    )
    assert r.returncode == 0, r.stderr
    assert path.is_file()
    assert not (tmp_path / "data").exists()


def test_migrations_dir_override_and_error(tmp_path, monkeypatch):
    from service.store.errors import StoreError
    from service.store.paths import migrations_dir

    assert migrations_dir() == ROOT / "migrations"
    monkeypatch.setenv("CLOTHSTRATA_MIGRATIONS", str(ROOT / "migrations"))
    assert migrations_dir() == ROOT / "migrations"
    monkeypatch.setenv("CLOTHSTRATA_MIGRATIONS", str(tmp_path))
    with pytest.raises(StoreError, match=f"Alembic migrations not found \\(looked in {tmp_path}\\)"):
        migrations_dir()
