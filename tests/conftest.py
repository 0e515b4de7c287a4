"""Shared fixtures: stores built once per test session into temporary directories.

- ``stratifications_n5``: ``{n: Stratification}`` for n = 3..5 (exact), as the core built them.
- ``store_path_n5``: a SQLite store of exactly those (exact, n <= 5).
- ``store_path_n6``: a SQLite store for n <= 6 (exact) -- the only n = 6 build of the suite.

The stores are shared: a test that modifies one must copy it first (``copy_store``).
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest


@pytest.fixture(autouse=True, scope="session")
def _no_ambient_store():
    """The suite never reads the developer's store through the environment."""
    saved = os.environ.pop("CLOTHSTRATA_DATABASE_URL", None)
    yield
    if saved is not None:
        os.environ["CLOTHSTRATA_DATABASE_URL"] = saved


@pytest.fixture(scope="session")
def stratifications_n5():
    from service.store.build import compute_stratifications

    strats, _timings = compute_stratifications(5, "exact")
    return strats


@pytest.fixture(scope="session")
def store_path_n5(tmp_path_factory, stratifications_n5) -> Path:
    from service.store.build import write_store

    path = tmp_path_factory.mktemp("store_n5") / "clothstrata.sqlite"
    write_store(path, stratifications_n5)
    return path


@pytest.fixture(scope="session")
def store_info_n6(tmp_path_factory) -> dict:
    """build_info returned by the session's n <= 6 build (with ``paper_missed_files``)."""
    from service.store.build import build_store

    path = tmp_path_factory.mktemp("store_n6") / "clothstrata.sqlite"
    info = build_store(path, n_max=6, mode="exact")
    info["path"] = str(path)
    return info


@pytest.fixture(scope="session")
def store_path_n6(store_info_n6) -> Path:
    return Path(store_info_n6["path"])


@pytest.fixture
def copy_store(tmp_path):
    """copy_store(path) -> a private copy of a store file, safe to modify."""

    def copy(path: Path, name: str = "clothstrata.sqlite") -> Path:
        dst = tmp_path / name
        shutil.copyfile(path, dst)
        return dst

    return copy
