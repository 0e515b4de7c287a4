"""The PostgreSQL database the tests may wipe, named by ``CLOTHSTRATA_TEST_POSTGRES_URL`` (e.g.
``postgresql+psycopg://postgres@127.0.0.1:55432/clothstrata_test``; ``.ci/run`` starts one).
Tests that need it skip when it is not set, psycopg is missing or nothing answers there."""

from __future__ import annotations

import os

import pytest

URL = os.environ.get("CLOTHSTRATA_TEST_POSTGRES_URL")


def empty_postgres() -> str:
    """The URL, its ``public`` schema dropped and created again (pytest.skip when unusable)."""
    if not URL:
        pytest.skip("CLOTHSTRATA_TEST_POSTGRES_URL is not set")
    pytest.importorskip("psycopg")
    from sqlalchemy import create_engine, text
    from sqlalchemy.exc import OperationalError

    engine = create_engine(URL)
    try:
        with engine.begin() as conn:
            conn.execute(text("DROP SCHEMA public CASCADE"))
            conn.execute(text("CREATE SCHEMA public"))
    except OperationalError as exc:
        pytest.skip(f"no PostgreSQL server at {URL}: {exc.orig}")
    finally:
        engine.dispose()
    return URL
