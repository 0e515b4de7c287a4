"""The subset bound: its tables against brute force, and searches with it against BFS."""

from __future__ import annotations

from dataclasses import replace
from itertools import permutations

import networkx as nx
import numpy as np
import pytest

from service.core.bounds import _UNPACK, SubsetBound, excess_table, restriction_index
from service.core.errors import InvalidInput, NoPath
from service.core.graph import Atlas, link_sub_atlases
from service.core.signs import decode_many, encode_many, n_triples
from service.core.stratify import build_stratification
from service.core.symmetry import act_many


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
    return _UNPACK[excess_table(a)].reshape(a.n_strata, -1)[:, : a.n_strata]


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
    assert fresh[6]._bound.nbytes == 11904 * 6 * 2 + 264 * 66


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
