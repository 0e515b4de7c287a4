"""An n held by its S_n orbits (n = 8 in a full build), tested with n = 6 above a store of
n <= 5: written, hashed, re-read and re-verified exactly, its counts printed by the tables."""

import sqlite3

import numpy as np
import pytest

from service.cli import format_tables
from service.core.build.orbits import build_orbit_stratification
from service.store.errors import StoreError, StoreUnavailable
from service.store.read import open_store


@pytest.fixture(scope="module")
def orbit_store(tmp_path_factory, stratifications_n5):
    from service.store.build import write_store

    six = build_orbit_stratification(6)
    path = tmp_path_factory.mktemp("orbits") / "clothstrata.sqlite"
    info = write_store(path, stratifications_n5, orbit_strats={6: six})
    return path, six, info


def test_counts_and_tables(orbit_store):
    path, six, info = orbit_store
    c = info["orbit_counts"]["6"]
    assert (c["orbits"], c["strata"], c["strata_by_extension"], c["adjacencies"]) == (20, 11904, 11904, 36000)
    assert c["degree_set"] == [5, 6, 7, 9, 10] and sum(c["degree_counts"].values()) == 11904
    assert info["parameters"]["n_values"] == [3, 4, 5] and info["parameters"]["orbit_n_values"] == [6]
    text = format_tables(info)
    assert "n = 6 by its S_n orbits: 20 orbits; strata 11904" in text and "(agrees)" in text
    assert "adjacencies 36000" in text
    with open_store(path) as store:
        assert format_tables(store.build_info()) == text


def test_reads_back_and_reverifies(orbit_store):
    path, six, _ = orbit_store
    with open_store(path) as store:
        assert store.orbit_n_values() == [6] and store.n_values() == [3, 4, 5]
        loaded = store.load_orbits(6)
        for name, a in six.arrays():
            assert np.array_equal(np.asarray(getattr(loaded, name)), a)
        with pytest.raises(KeyError, match="--n-max 8"):
            store.load_orbits(7)


def test_a_changed_wall_is_refused(orbit_store, copy_store):
    path = copy_store(orbit_store[0])
    con = sqlite3.connect(path)
    try:
        (data,) = con.execute("SELECT data FROM arrays WHERE n = 6 AND name = 'orbit:flip_wall'").fetchone()
        data = bytes([data[0] ^ 1]) + data[1:]
        con.execute("UPDATE arrays SET data = ? WHERE n = 6 AND name = 'orbit:flip_wall'", (data,))
        con.commit()
    finally:
        con.close()
    with pytest.raises(StoreUnavailable) as e:
        open_store(path)
    assert e.value.kind == "sha256"
    with open_store(path, verify=False) as store:  # the hash unchecked, the exact check still refuses
        with pytest.raises(StoreUnavailable, match="do not verify"):
            store.load_orbits(6)


def test_an_orbit_n_must_lie_above_the_flat_ones(tmp_path, stratifications_n5):
    from service.store.build import write_store

    with pytest.raises(StoreError, match="above"):
        write_store(tmp_path / "x.sqlite", stratifications_n5, orbit_strats={5: build_orbit_stratification(5)})
