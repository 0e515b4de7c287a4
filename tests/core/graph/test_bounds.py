"""The subset bound: its tables against brute force, and searches with it against BFS."""

from __future__ import annotations

from dataclasses import replace
from itertools import permutations

import networkx as nx
import numpy as np
import pytest

from service.core.graph.bounds import SubsetBound, excess_table, restriction_index, unpack
from service.core.errors import InvalidInput, NoPath
from service.core.graph.atlas import Atlas, link_sub_atlases
from service.core.geometry.signs import decode_many, encode_many, n_triples
from service.core.build.stratify import build_stratification
from service.core.strata.symmetry import act_many


@pytest.fixture(scope="module")
def atlases():
    return {n: Atlas(build_stratification(n)) for n in (4, 5, 6)}


@pytest.fixture(scope="module")
def bounded6(atlases):
    a = Atlas(atlases[6].strat)
    a.use_subset_bound(atlases[5])
    return a


def _graph(a: Atlas) -> nx.Graph:
    g = nx.Graph()
    g.add_nodes_from(range(a.n_strata))
    g.add_edges_from(zip(a.strat.edge_a.tolist(), a.strat.edge_b.tolist()))
    return g


def _unpacked(a: Atlas) -> np.ndarray:
    return unpack(excess_table(a), a.n_strata)


@pytest.mark.parametrize("n", [4, 5])
def test_excess_table_is_the_all_pairs_excess(atlases, n):
    a = atlases[n]
    dist = dict(nx.all_pairs_shortest_path_length(_graph(a)))
    codes = a.codes.tolist()
    want = np.array(
        [[min(3, (dist[x][y] - (codes[x] ^ codes[y]).bit_count()) // 2) for y in range(a.n_strata)] for x in range(a.n_strata)]
    )
    assert np.array_equal(_unpacked(a), want)
    assert want.max() == {4: 0, 5: 1}[n]  # n = 5: some pairs lie 2 crossings beyond their Hamming distance


def test_excess_table_without_states_searches_from_every_stratum(atlases):
    a = atlases[5]
    assert np.array_equal(_unpacked(Atlas(replace(a.strat, states={}))), _unpacked(a))


@pytest.mark.parametrize("n", [5, 6])
def test_restriction_index_deletes_one_point(atlases, n):
    a, sub = atlases[n], atlases[n - 1]
    rows = restriction_index(a, sub)
    signs = decode_many(a.codes, n)
    shift = n_triples(n) - n_triples(n - 1)
    for d in range(n):
        perm = tuple([x for x in range(n) if x != d] + [d])  # d last: the first signs avoid it
        want = sub.indices_of(encode_many(act_many(perm, signs)) >> shift)
        assert np.array_equal(rows[:, d], want)


def test_bound_is_a_consistent_lower_bound(atlases, bounded6):
    a = bounded6
    g = _graph(a)
    rng = np.random.default_rng(5)
    tight = 0
    for t in rng.integers(0, a.n_strata, 4).tolist():
        h = a._bound.heuristic(t)
        dist = nx.single_source_shortest_path_length(g, t)
        hs = [h(v) for v in range(a.n_strata)]
        assert all(hs[v] <= dist[v] for v in range(a.n_strata)) and hs[t] == 0
        ham = np.bitwise_count(a.codes ^ a.codes[t])
        assert all(hs[v] >= ham[v] for v in range(a.n_strata))
        assert all(abs(hs[x] - hs[y]) == 1 for x, y in zip(a.strat.edge_a.tolist(), a.strat.edge_b.tolist()))
        tight += sum(hs[v] == dist[v] for v in range(a.n_strata))
        assert sum(hs[v] > ham[v] for v in range(a.n_strata)) > 0  # stronger than Hamming somewhere
    assert tight > 0.5 * 4 * a.n_strata


def _check_walk(a, path, u, targets, edge_ok=None, blocked=()):
    nodes = [x for x, _ in path.steps]
    assert nodes[0] == u and nodes[-1] in targets and path.steps[0][1] == -1
    for (p, _), (q, e) in zip(path.steps, path.steps[1:]):
        assert {int(a.strat.edge_a[e]), int(a.strat.edge_b[e])} == {p, q}
        assert edge_ok is None or edge_ok[e]
        assert q not in blocked


def test_bounded_search_matches_bfs_on_random_pairs(atlases, bounded6):
    a, plain = bounded6, atlases[6]
    g = _graph(a)
    rng = np.random.default_rng(11)
    for u, v in rng.integers(0, a.n_strata, size=(300, 2)).tolist():
        path = a.shortest_path(u, [v])
        assert path.length == nx.shortest_path_length(g, u, v) == plain.shortest_path(u, [v]).length
        _check_walk(a, path, u, {v})
        assert a.shortest_path(u, [v]).steps == path.steps  # the same query, the same path


def test_bounded_search_with_movable_and_avoid_matches_bfs(bounded6):
    a = bounded6
    rng = np.random.default_rng(12)
    for _ in range(60):
        movable = sorted(set(rng.integers(0, 6, int(rng.integers(1, 7))).tolist()))
        avoid = set(rng.integers(0, a.n_strata, 40).tolist())
        u, v = (int(x) for x in rng.integers(0, a.n_strata, 2))
        ok = a.movable_edges(movable)
        g = nx.Graph()
        g.add_nodes_from(range(a.n_strata))
        g.add_edges_from((x, y) for e, (x, y) in enumerate(zip(a.strat.edge_a.tolist(), a.strat.edge_b.tolist())) if ok[e])
        g.remove_nodes_from(avoid)
        try:
            path = a.shortest_path(u, [v], movable=movable, avoid=sorted(avoid))
        except NoPath:
            assert u in avoid or v in avoid or not nx.has_path(g, u, v)
            continue
        assert path.length == nx.shortest_path_length(g, u, v)
        _check_walk(a, path, u, {v}, ok, avoid)


def test_descent_to_the_nearest_members_of_a_state_matches_bfs(atlases):
    """A state target: the descent aims at the members nearest in Hamming distance; where no
    descending path exists A* over all members takes over. Both give BFS lengths."""
    a = atlases[6]
    g = _graph(a)
    rng = np.random.default_rng(13)
    for kind in ("sn", "sigma", "cyclic"):
        labels = a.state_labels(kind)
        for _ in range(25):
            u = int(rng.integers(a.n_strata))
            members = a.members(kind, int(labels[rng.integers(labels.size)]))
            path = a.shortest_path(u, members)
            assert path.length == nx.multi_source_dijkstra_path_length(g, set(members.tolist()))[u]
            _check_walk(a, path, u, set(members.tolist()))


def test_link_sub_atlases_attaches_bounds_above_the_threshold(atlases):
    fresh = {n: Atlas(atlases[n].strat) for n in (4, 5, 6)}
    link_sub_atlases(fresh)
    assert all(x._bound is None for x in fresh.values())  # n <= 6: below the threshold
    link_sub_atlases(fresh, min_strata=100)
    assert fresh[4]._bound is None and isinstance(fresh[5]._bound, SubsetBound) and isinstance(fresh[6]._bound, SubsetBound)
    assert fresh[6]._bound.nbytes == 11904 * 6 * 2 + 66 * 264


def test_restriction_index_refuses_a_wrong_sub_atlas(atlases):
    with pytest.raises(InvalidInput):
        restriction_index(atlases[6], atlases[4])


def test_permutations_of_rows_agree(atlases):
    """Row g.r of the table is row r relabelled (the symmetry the table is filled by)."""
    a = atlases[5]
    table = _unpacked(a)
    signs = decode_many(a.codes, 5)
    for g in list(permutations(range(5)))[::17]:
        p = a.indices_of(encode_many(act_many(g, signs)))
        assert np.array_equal(table[np.ix_(p, p)], table)


def _quotient(a: Atlas, kind: str) -> nx.Graph:
    of = a.state_of(kind)
    q = nx.Graph()
    q.add_nodes_from(range(a.state_labels(kind).size))
    q.add_edges_from((int(of[x]), int(of[y])) for x, y in zip(a.strat.edge_a.tolist(), a.strat.edge_b.tolist()) if of[x] != of[y])
    return q


@pytest.mark.parametrize("kind", ["cyclic", "sn"])
def test_orbit_bound_is_consistent_and_below_the_quotient_distance(atlases, kind):
    a = atlases[6]
    q = _quotient(a, kind)
    rng = np.random.default_rng(17)
    for t in rng.integers(0, a.state_labels(kind).size, 5).tolist():
        h = a._orbit_bound(kind, a.codes[a.members(kind, int(a.state_labels(kind)[t]))].tolist())
        dist = nx.single_source_shortest_path_length(q, t)
        assert h(t) == 0 and all(h(v) <= d for v, d in dist.items())
        assert all(abs(h(x) - h(y)) <= 1 for x, y in q.edges)


@pytest.mark.parametrize("kind", ["cyclic", "sigma", "gamma_nm_5"])
def test_state_paths_on_six_points_match_quotient_bfs(atlases, kind):
    """cyclic: descent and A* with the orbit bound; sigma, gamma: the bidirectional BFS."""
    a = atlases[6]
    of = a.state_of(kind)
    q = _quotient(a, kind)
    rng = np.random.default_rng(19)
    k = a.state_labels(kind).size
    for s, t in rng.integers(0, k, size=(80, 2)).tolist():
        path = a.shortest_state_path(kind, s, t)
        assert path.length == nx.shortest_path_length(q, s, t)
        assert path.steps[0] == (s, -1) and path.steps[-1][0] == t
        for (p, _), (r, e) in zip(path.steps, path.steps[1:]):
            assert {int(of[a.strat.edge_a[e]]), int(of[a.strat.edge_b[e]])} == {p, r}
        assert a.shortest_state_path(kind, s, t).steps == path.steps
    avoid = set(rng.integers(0, k, 30).tolist())
    for s, t in rng.integers(0, k, size=(40, 2)).tolist():
        g = q.copy()
        g.remove_nodes_from(avoid)
        try:
            path = a.shortest_state_path(kind, s, t, avoid=sorted(avoid))
        except NoPath as exc:
            assert s in avoid or t in avoid or not nx.has_path(g, s, t)
            if exc.reason == "unreachable":
                assert exc.reachable == len(nx.node_connected_component(g, s))
            continue
        assert path.length == nx.shortest_path_length(g, s, t)
        assert not avoid.intersection(x for x, _ in path.steps)


@pytest.mark.parametrize("kind", ["cyclic", "sigma"])
def test_a_walled_in_target_state_reports_what_the_source_reaches(atlases, kind):
    a = atlases[6]
    q = _quotient(a, kind)
    t = 5
    ring = sorted(q.neighbors(t))
    g = q.copy()
    g.remove_nodes_from(ring)
    s = next(x for x in range(q.number_of_nodes()) if x != t and x not in ring)
    with pytest.raises(NoPath) as exc:
        a.shortest_state_path(kind, s, t, avoid=ring)
    assert exc.value.reason == "unreachable"
    assert exc.value.reachable == len(nx.node_connected_component(g, s)) > 1


@pytest.mark.parametrize("deepenings", [1, 2, 3])
def test_deepening_then_astar_matches_bfs(atlases, bounded6, deepenings):
    """Paths longer than the last budget tried come from A*; every split gives BFS lengths."""
    g = _graph(bounded6)
    rng = np.random.default_rng(23)
    for base in (atlases[6], bounded6):
        a = Atlas.__new__(Atlas)
        a.__dict__.update(base.__dict__)
        a._deepenings = deepenings
        h = (lambda t: a._bound.heuristic(t)) if a._bound else (lambda t: lambda v: int(np.bitwise_count(a.codes[v] ^ a.codes[t])))
        beyond = 0
        for u, v in rng.integers(0, a.n_strata, size=(150, 2)).tolist():
            path = a.shortest_path(u, [v])
            assert path.length == nx.shortest_path_length(g, u, v)
            _check_walk(a, path, u, {v})
            beyond += path.length >= h(v)(u) + 2 * deepenings
        assert beyond > 0 or deepenings > 1  # with one budget, A* finds some of the paths


def test_member_codes_and_the_codes_argument(atlases):
    a = atlases[6]
    rng = np.random.default_rng(29)
    for kind in ("sn", "sigma"):
        labels = a.state_labels(kind)
        for label in labels[rng.integers(0, labels.size, 6)].tolist():
            members = a.members(kind, label)
            assert a.member_codes(kind, label).tolist() == a.codes[members].tolist()
            u = int(rng.integers(a.n_strata))
            avoid = members[::3].tolist()
            for kw in ({}, {"avoid": avoid}):
                want = a.shortest_path(u, members, **kw)
                got = a.shortest_path(u, members, codes=a.member_codes(kind, label), **kw)
                assert got.steps == want.steps
