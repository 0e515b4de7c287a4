"""Shortest paths over orbit kinds read off the distance table (service.core.graph.orbitpaths): lengths
against the quotient search of a table-less atlas, step edges against the lowest-numbered
adjacency, on n = 5 (sn with self-loops), n = 6 and the CI-sized n = 7 orbits (not connected);
the cases that keep the search (points held fixed, states avoided, large targets, unreachable)."""

from dataclasses import replace

import numpy as np
import pytest

from service.core.graph import orbitpaths
from service.core.graph.bounds import _bfs
from service.core.errors import InvalidInput, NoPath
from service.core.graph.atlas import Atlas
from service.core.graph.orbitpaths import orbit_state_path
from service.core.build.stratify import build_stratification


@pytest.fixture(scope="module")
def compact5():
    return build_stratification(5, compact=True)


@pytest.fixture(scope="module")
def compact6():
    return build_stratification(6, compact=True)


@pytest.fixture
def every_target(monkeypatch):
    """No member limit: large sn targets read off the table too."""
    monkeypatch.setattr(orbitpaths, "MAX_MEMBERS", 1 << 30)


def _lowest_edges(s, of) -> dict:
    """{(state, state): the lowest-numbered stratum edge between them}, both orders."""
    a, b = of[np.asarray(s.edge_a)], of[np.asarray(s.edge_b)]
    out = {}
    for e in np.flatnonzero(a != b)[::-1].tolist():
        out[(int(a[e]), int(b[e]))] = out[(int(b[e]), int(a[e]))] = e
    return out


def _self_loops(s, of) -> int:
    return int((of[np.asarray(s.edge_a)] == of[np.asarray(s.edge_b)]).sum())


@pytest.mark.parametrize("name,kind,pairs,loops,apart", [
    ("compact5", "cyclic", 150, 0, False), ("compact5", "sn", 9, 240, False),
    ("compact6", "cyclic", 300, 0, False), ("compact6", "sn", 60, 0, False),
    ("small_n7", "cyclic", 300, 0, True), ("small_n7", "sn", 16, 0, False),
])
def test_table_paths_are_as_short_as_the_search(name, kind, pairs, loops, apart, request, every_target):
    s = request.getfixturevalue(name)
    a, searched = Atlas(s), Atlas(replace(s, distances=None))
    of = a.state_of(kind)
    assert _self_loops(s, of) == loops  # sn at n = 5: state B holds two adjacent strata
    lowest = _lowest_edges(s, of)
    rows = a._quotient_adjacency(kind, None)
    k = a.state_labels(kind).size
    rng = np.random.default_rng(k + pairs)
    if k * k <= pairs:
        pick = [(x, y) for x in range(k) for y in range(k)]
    else:  # the few n = 7 orbits are not connected: three targets in four from u's component
        pick = []
        for j, (u, t) in enumerate(rng.integers(0, k, (pairs, 2)).tolist()):
            if j % 4:
                near = np.flatnonzero(_bfs(a._indptr, a._nbr, int(a.members(kind, a.state_labels(kind)[u])[0]), s.n_strata) >= 0)
                t = int(of[rng.choice(near)])
            pick.append((u, t))
    found = unreachable = 0
    for u, t in pick:
        try:
            length = searched.shortest_state_path(kind, u, t).length
        except NoPath as exc:
            unreachable += 1
            assert exc.reason == "unreachable" and orbit_state_path(a, kind, u, t, rows) is None
            with pytest.raises(NoPath) as again:
                a.shortest_state_path(kind, u, t)
            assert again.value.reachable == exc.reachable
            continue
        path = a.shortest_state_path(kind, u, t)
        assert path.length == length
        if u == t:
            assert path.steps == [(u, -1)]
            continue
        found += 1
        assert path.steps == orbit_state_path(a, kind, u, t, rows)  # read off the table
        assert path.steps[0] == (u, -1) and path.steps[-1][0] == t
        for (p, _), (q, e) in zip(path.steps, path.steps[1:]):
            assert e == lowest[(p, q)]
        assert a.shortest_state_path(kind, u, t).steps == path.steps
    assert found >= len(pick) // 2
    assert (unreachable > 0) == apart


def test_large_targets_keep_the_search(compact6):
    a, searched = Atlas(compact6), Atlas(replace(compact6, distances=None))
    rows = a._quotient_adjacency("sn", None)
    sizes = a.state_sizes("sn")
    assert sizes.min() > orbitpaths.MAX_MEMBERS == 64  # every sn state of six points
    assert orbit_state_path(a, "sn", 0, 5, rows) is None
    assert a.shortest_state_path("sn", 0, 5).steps == searched.shortest_state_path("sn", 0, 5).steps


def test_fixed_points_and_avoided_states_keep_the_search(compact6):
    a, searched = Atlas(compact6), Atlas(replace(compact6, distances=None))
    kind = "cyclic"
    rng = np.random.default_rng(3)
    k = a.state_labels(kind).size
    moves_others = avoided = 0
    for u, t in rng.integers(0, k, (200, 2)).tolist():
        if u == t:
            continue
        free = a.shortest_state_path(kind, u, t)
        # every triple's cyclic orbit has one through point 1: moving it alone is as short
        only_1 = a.shortest_state_path(kind, u, t, movable=[0])
        assert only_1.steps == searched.shortest_state_path(kind, u, t, movable=[0]).steps
        assert only_1.length == free.length
        assert all(0 in a.edge_triple(e) for _, e in only_1.steps[1:])
        moves_others += any(0 not in a.edge_triple(e) for _, e in free.steps[1:])
        inner = [x for x, _ in free.steps[1:-1]]
        if inner:
            try:
                around = searched.shortest_state_path(kind, u, t, avoid=inner)
            except NoPath as exc:
                with pytest.raises(NoPath) as again:
                    a.shortest_state_path(kind, u, t, avoid=inner)
                assert (again.value.reason, again.value.reachable) == (exc.reason, exc.reachable)
                continue
            assert a.shortest_state_path(kind, u, t, avoid=inner).steps == around.steps
            assert not set(inner).intersection(x for x, _ in around.steps)
            avoided += 1
    assert moves_others > 0 and avoided > 0  # the table's paths move other points too


def test_a_table_that_does_not_fit_is_refused(compact5):
    zero = Atlas(replace(compact5, distances=np.zeros_like(compact5.distances)))  # every residue 0
    with pytest.raises(InvalidInput, match="distance table"):
        zero.shortest_state_path("cyclic", 0, zero.state_labels("cyclic").size - 1)


def test_csr_quotient_rows_give_the_same_steps(compact6, monkeypatch):
    """At n = 7 the cyclic quotient is kept as CSR arrays (each step's edge by bisection)."""
    from service.core.graph import search

    lists = Atlas(compact6)
    assert isinstance(lists._quotient_adjacency("cyclic", None), search._ListRows)
    monkeypatch.setattr(search, "_LIST_ARCS", 0)
    csr = Atlas(compact6)
    assert isinstance(csr._quotient_adjacency("cyclic", None), search._Rows)
    rng = np.random.default_rng(29)
    k = csr.state_labels("cyclic").size
    for u, t in rng.integers(0, k, (100, 2)).tolist():
        assert csr.shortest_state_path("cyclic", u, t).steps == lists.shortest_state_path("cyclic", u, t).steps
