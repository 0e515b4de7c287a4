"""The compact layout (witnesses per orbit plus arrays), used for n = 7, tested on n = 5:
it stores, re-reads and answers exactly as the row layout does."""

import sqlite3

import numpy as np
import pytest

from service.core.strata.model import Transported
from service.core.build.stratify import build_stratification
from service.store.errors import StoreUnavailable
from service.store.read import open_store
from service.store.verify import first_difference


@pytest.fixture(scope="module")
def compact_store(tmp_path_factory, stratifications_n5):
    from service.store.build import write_store

    strats = dict(stratifications_n5)
    strats[5] = build_stratification(5, compact=True)
    path = tmp_path_factory.mktemp("compact") / "clothstrata.sqlite"
    info = write_store(path, strats)
    return path, strats, info


def test_layout_and_rows(compact_store):
    path, strats, info = compact_store
    c = info["counts"]["5"]
    assert c["layout"] == "compact" and info["counts"]["4"]["layout"] == "rows"
    assert (c["strata"], c["adjacencies"], c["degree_set"]) == (264, 600, [4, 5])
    assert c["rows"]["strata"] == c["rows"]["adjacencies"] == c["rows"]["state_members"] == 0
    assert c["rows"]["orbit_witnesses"] == len(np.unique(strats[5].states["sn"])) == 3
    con = sqlite3.connect(path)
    try:
        assert con.execute("SELECT COUNT(*) FROM strata WHERE n = 5").fetchone() == (0,)
        assert con.execute("SELECT COUNT(*) FROM orbit_witnesses WHERE n = 5").fetchone() == (3,)
        walls = con.execute("SELECT COUNT(*) FROM wall_witnesses WHERE n = 5").fetchone()[0]
    finally:
        con.close()
    assert walls == len(strats[5].edge_witness.base) == c["rows"]["wall_witnesses"]


def test_reads_back_exactly(compact_store, stratifications_n5):
    path, strats, _ = compact_store
    with open_store(path) as store:
        loaded = store.load(5)
    assert isinstance(loaded.witnesses, Transported) and isinstance(loaded.edge_witness, Transported)
    assert first_difference(strats[5], loaded) is None
    plain = stratifications_n5[5]  # the same build with plain arrays
    assert np.array_equal(np.asarray(loaded.witnesses), plain.witnesses)
    assert np.array_equal(np.asarray(loaded.edge_witness), plain.edge_witness)
    assert np.array_equal(loaded.edge_middle, plain.edge_middle)
    assert all(np.array_equal(loaded.states[k], plain.states[k]) for k in plain.states)


def test_lookups_match_the_row_layout(compact_store, store_path_n5):
    path, strats, _ = compact_store
    codes = strats[5].codes[[0, 1, 77, 263]].tolist()
    with open_store(path) as compact, open_store(store_path_n5) as rows:
        for code in codes:
            assert compact.stratum(5, code) == rows.stratum(5, code)
            assert compact.neighbours(5, code) == rows.neighbours(5, code)
        assert compact.stratum(5, 5) is None and rows.stratum(5, 5) is None
        for kind in rows.state_kinds(5):
            assert compact.states(5, kind) == rows.states(5, kind)
            assert compact.state_adjacencies(5, kind) == rows.state_adjacencies(5, kind)


def test_a_changed_array_byte_is_refused(compact_store, copy_store):
    path = copy_store(compact_store[0])
    con = sqlite3.connect(path)
    try:
        (data,) = con.execute("SELECT data FROM arrays WHERE n = 5 AND name = 'edge_middle'").fetchone()
        data = bytes([data[0] ^ 1]) + data[1:]
        con.execute("UPDATE arrays SET data = ? WHERE n = 5 AND name = 'edge_middle'", (data,))
        con.commit()
    finally:
        con.close()
    with pytest.raises(StoreUnavailable) as e:
        open_store(path)
    assert e.value.kind == "sha256"


def test_the_distance_table_is_stored_and_checked(compact_store, copy_store):
    path, strats, info = compact_store
    kinds = len(strats[5].states)
    assert info["counts"]["5"]["rows"]["arrays"] == 8 + 2 * kinds + 1  # ... plus orbit_distances
    with open_store(path) as store:
        loaded = store.load(5)
    assert loaded.distances.shape == (3, 66) and np.array_equal(loaded.distances, strats[5].distances)
    bad = copy_store(path)
    con = sqlite3.connect(bad)
    try:  # one byte short a row: counts and sha256 are not checked (verify=False), the shape is
        con.execute("UPDATE arrays SET shape = '3,65', data = substr(data, 1, 195) WHERE n = 5 AND name = 'orbit_distances'")
        con.commit()
    finally:
        con.close()
    with open_store(bad, verify=False) as store:
        with pytest.raises(StoreUnavailable) as e:
            store.load(5)
    assert e.value.kind == "incomplete" and "orbit_distances has shape (3, 65)" in str(e.value)
