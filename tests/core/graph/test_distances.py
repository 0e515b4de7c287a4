"""Per-orbit distance tables (service.core.graph.distances): every row against a plain one-source BFS,
every path read off a table against the searched shortest path, on n = 5, n = 6 and the CI-sized
n = 7 orbits; unreachable strata, and tables that do not fit their stratification."""

from dataclasses import replace

import numpy as np
import pytest

from service.core.graph.bounds import _bfs
from service.core.graph.distances import OrbitDistances, distance_table, orbit_sources, unpack_row
from service.core.errors import InvalidInput, NoPath
from service.core.graph.atlas import Atlas
from service.core.build.stratify import build_stratification


@pytest.fixture(scope="module")
def compact6():
    return build_stratification(6, compact=True)


@pytest.fixture(scope="module")
def compact5():
    return build_stratification(5, compact=True)


def _strat(name, request):
    return request.getfixturevalue(name)


@pytest.mark.parametrize("name", ["compact5", "compact6", "small_n7"])
def test_each_row_is_a_breadth_first_search_mod_3(name, request):
    s = _strat(name, request)
    table = s.distances
    assert table is not None and np.array_equal(table, distance_table(s))
    a = Atlas(s)
    sources = orbit_sources(s)
    assert table.shape == (sources.size, (s.n_strata + 3) // 4)
    assert np.array_equal(np.asarray(s.witnesses.ref)[sources], np.arange(sources.size))
    for o, r in enumerate(sources.tolist()):
        d = _bfs(a._indptr, a._nbr, r, s.n_strata)
        assert np.array_equal(unpack_row(table, o, s.n_strata), np.where(d < 0, 3, d % 3)), o
    # padding entries of the last byte are 0
    if s.n_strata % 4:
        assert not (table[:, -1] >> (2 * (s.n_strata % 4))).any()


@pytest.mark.parametrize("name,pairs", [("compact5", 300), ("compact6", 600), ("small_n7", 400)])
def test_paths_read_off_the_table_are_shortest(name, pairs, request):
    s = _strat(name, request)
    with_table, searched = Atlas(s), Atlas(replace(s, distances=None))
    assert with_table._distances is not None and searched._distances is None
    rng = np.random.default_rng(len(name) + pairs)
    unreachable = 0
    for k, t in enumerate(rng.integers(0, s.n_strata, size=pairs).tolist()):
        # the few n = 7 orbits are not connected: three sources in four from t's component
        near = np.flatnonzero(_bfs(with_table._indptr, with_table._nbr, t, s.n_strata) >= 0)
        u = int(rng.choice(near) if k % 4 else rng.integers(0, s.n_strata))
        try:
            length = searched.shortest_path(u, [t]).length
        except NoPath:
            unreachable += 1
            assert u not in near and with_table._distances.path(u, t) is None
            with pytest.raises(NoPath):
                with_table.shortest_path(u, [t])
            continue
        steps = with_table.shortest_path(u, [t]).steps
        assert steps[0] == (u, -1) and steps[-1][0] == t
        assert len(steps) - 1 == length
        for (x, _), (y, e) in zip(steps, steps[1:]):
            assert sorted((int(s.edge_a[e]), int(s.edge_b[e]))) == sorted((x, y))
    assert (unreachable > 0) == (name == "small_n7") and unreachable <= pairs // 4


def test_avoided_strata_and_fixed_points_still_search(compact6):
    a = Atlas(compact6)
    u, t = 0, compact6.n_strata - 1
    direct = a.shortest_path(u, [t]).steps
    around = a.shortest_path(u, [t], avoid=[direct[1][0]]).steps
    assert direct[1][0] not in [x for x, _ in around] and around[-1][0] == t
    moved = a.shortest_path(u, [t], movable=range(6)).steps
    assert len(moved) == len(direct)


def test_unreachable_strata_fall_back_to_the_search(compact5):
    s = compact5
    ref = np.asarray(s.witnesses.ref)
    lonely = ref == ref[0]  # stratum 0's orbit loses every adjacency: still closed under S_5
    keep = ~lonely[s.edge_a] & ~lonely[s.edge_b]
    cut = replace(s, edge_a=s.edge_a[keep], edge_b=s.edge_b[keep], edge_triple=s.edge_triple[keep],
                  edge_middle=s.edge_middle[keep], edge_witness=s.edge_witness[keep], distances=None)
    cut = replace(cut, distances=distance_table(cut))
    a = Atlas(cut)
    o = int(np.asarray(s.witnesses.ref)[0])
    assert a._distances.residue(o, 0) == 0  # stratum 0 is its orbit's source
    assert {a._distances.residue(o, x) for x in range(1, s.n_strata)} == {3}
    assert a._distances.path(0, 5) is None and not lonely[5]
    with pytest.raises(NoPath) as exc:
        a.shortest_path(0, [5])
    assert exc.value.reason == "unreachable"


def test_tables_that_do_not_fit_are_refused(compact5):
    s = compact5
    with pytest.raises(InvalidInput, match="shape"):
        Atlas(replace(s, distances=s.distances[:, :-1]))
    zero = Atlas(replace(s, distances=np.zeros_like(s.distances)))  # every residue 0
    with pytest.raises(InvalidInput, match="no step down"):
        zero.shortest_path(0, [s.n_strata - 1])
    with pytest.raises(InvalidInput, match="per orbit"):
        orbit_sources(build_stratification(4))
    assert isinstance(OrbitDistances(Atlas(s), s.distances).nbytes, int)


@pytest.fixture(scope="module")
def bounded6(compact6):
    """The compact n = 6 atlas with the subset bound from n = 5, as the served n = 7 one has."""
    from service.core.graph.atlas import link_sub_atlases

    atlases = {5: Atlas(build_stratification(5)), 6: Atlas(compact6)}
    link_sub_atlases(atlases, min_strata=0)
    assert atlases[6]._bound is not None
    return atlases[6]


@pytest.mark.parametrize("which", ["compact6", "bounded6", "small_n7"])
def test_paths_to_the_nearest_member_of_a_state_are_shortest(which, request):
    from service.core.graph.nearest import lower_bounds

    a = request.getfixturevalue(which)
    a = a if isinstance(a, Atlas) else Atlas(a)
    s = a.strat
    searched = Atlas(replace(s, distances=None))
    rng = np.random.default_rng(len(which))
    seen = 0
    for kind in sorted(s.states):
        labels = a.state_labels(kind)
        for u, k in zip(rng.integers(0, s.n_strata, 25).tolist(), rng.integers(0, labels.size, 25).tolist()):
            members = a.members(kind, labels[k])
            try:
                want = searched.shortest_path(u, members).length
            except NoPath:
                with pytest.raises(NoPath):
                    a.shortest_path(u, members, codes=a.codes[members])
                continue
            steps = a.shortest_path(u, members, codes=a.codes[members]).steps
            assert steps[0] == (u, -1) and steps[-1][0] in set(members.tolist())
            assert len(steps) - 1 == want, (kind, u, k)
            for (x, _), (y, e) in zip(steps, steps[1:]):
                assert sorted((int(s.edge_a[e]), int(s.edge_b[e]))) == sorted((x, y))
            # the bounds are below every member's distance, and the nearest one's is met
            d = _bfs(a._indptr, a._nbr, u, s.n_strata)[members]
            lb = lower_bounds(a, u, members, a.codes[members])
            ok = d >= 0  # the few n = 7 orbits: some members are in other components
            assert (lb[ok] <= d[ok]).all() and (lb >= np.bitwise_count(a.codes[members] ^ a.codes[u])).all()
            assert d[ok].min() == want
            seen += 1
    assert seen >= 35  # fixed seeds: 41 of the few n = 7 orbits' queries have a reachable member
