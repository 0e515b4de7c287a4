"""Shared fixtures: stores built once per test session into temporary directories.

- ``stratifications_n5``: ``{n: Stratification}`` for n = 3..5 (exact), as the core built them.
- ``store_path_n5``: a SQLite store of exactly those (exact, n <= 5).
- ``store_path_n6``: a SQLite store for n <= 6 (exact) -- the only n = 6 build of the suite.
- ``n7_orbits``, ``n7_pool``: the n = 7 strata under S_7 and a witness of every orbit.
- ``small_n7``: a compact n = 7 Stratification of a few orbits (``tests/n7small.py``), and
  ``store_path_small_n7``: a SQLite store of n <= 6 plus it (what CI serves at n = 7).

The stores are shared: a test that modifies one must copy it first (``copy_store``).
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest
from skipreport import pytest_terminal_summary  # noqa: F401 - the loud list of skipped tests at the end of a run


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


@pytest.fixture(scope="session")
def n7_orbits():
    """(codes, rep, perm) of the n = 7 strata under S_7 (``orbit_labels``)."""
    from service.core.strata.enumerate import enumerate_strata
    from service.core.strata.states import orbit_labels, sn_generators

    codes = enumerate_strata(7)
    _, rep, perm = orbit_labels(codes, 7, sn_generators(7))
    return codes, rep, perm


@pytest.fixture(scope="session")
def n7_pool(n7_orbits):
    """Realisations of every S_7 orbit representative, grown from n = 6 (as the build does)."""
    from service.core.build import stratify

    codes, rep, perm = n7_orbits
    return stratify._pool(codes, 7, rep, perm, 0, None)


@pytest.fixture(scope="session")
def small_n7(n7_orbits, n7_pool):
    from n7small import few_orbits

    return few_orbits(*n7_orbits, n7_pool, k=4)


@pytest.fixture(scope="session")
def strata_small_n7(store_path_n6, small_n7) -> dict:
    """{n: Stratification}: n = 3..6 as stored, and the few n = 7 orbits."""
    from service.store.read import open_store

    with open_store(store_path_n6) as store:
        strats = {n: store.load(n) for n in store.n_values()}
    strats[7] = small_n7
    return strats


@pytest.fixture(scope="session")
def store_path_small_n7(tmp_path_factory, strata_small_n7) -> Path:
    from service.store.build import write_store

    path = tmp_path_factory.mktemp("store_small_n7") / "clothstrata.sqlite"
    write_store(path, strata_small_n7, missed_dir=path.parent)
    return path
