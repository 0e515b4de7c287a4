"""What the Atlas caches between calls gives the answers of a fresh computation."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest

from service.core.errors import InvalidInput
from service.core.graph.atlas import Atlas, NoPath
from service.core.build.stratify import build_stratification


@pytest.fixture(scope="module")
def atlas5():
    return Atlas(build_stratification(5))


def _fresh_movable(a: Atlas, movable) -> np.ndarray:
    allowed = np.zeros(a.n, dtype=bool)
    allowed[list(movable)] = True
    return np.asarray([bool(allowed[list(a.edge_triple(e))].any()) for e in range(a.strat.n_edges)])


def test_movable_edges_cached_per_set(atlas5):
    m = atlas5.movable_edges([4, 2])
    assert m is atlas5.movable_edges((2, 4)) is atlas5.movable_edges({4, 2})  # one entry per set
    assert (m == _fresh_movable(atlas5, [2, 4])).all()
    assert 0 < m.sum() < m.size
    with pytest.raises(ValueError):
        m[0] = not m[0]  # read-only: a caller cannot spoil the cache
    with pytest.raises(InvalidInput):
        atlas5.movable_edges([5])


@pytest.mark.parametrize("kind", ["sn", "sigma", "cyclic"])
@pytest.mark.parametrize("movable", [None, [4], [0, 3]])
def test_state_paths_with_movable_match_quotient_bfs(atlas5, kind, movable):
    a = atlas5
    of = a.state_of(kind)
    ok = None if movable is None else _fresh_movable(a, movable)
    q = nx.Graph()
    k = a.state_labels(kind).size
    q.add_nodes_from(range(k))
    for e, (x, y) in enumerate(zip(a.strat.edge_a.tolist(), a.strat.edge_b.tolist())):
        if of[x] != of[y] and (ok is None or ok[e]):
            q.add_edge(int(of[x]), int(of[y]))
    for repeat in range(2):  # the second round runs on the cached quotient graph
        for s in range(0, k, 7):
            for t in range(0, k, 11):
                try:
                    path = a.shortest_state_path(kind, s, t, movable=movable)
                except NoPath:
                    assert not nx.has_path(q, s, t)
                    continue
                assert path.length == nx.shortest_path_length(q, s, t)
                for (p, _), (r, e) in zip(path.steps, path.steps[1:]):
                    assert {int(of[a.strat.edge_a[e]]), int(of[a.strat.edge_b[e]])} == {p, r}
                    assert ok is None or ok[e]


def test_quotient_cache_is_bounded(atlas5):
    a = Atlas(atlas5.strat)
    for m in range(1, 1 << 5):
        a.shortest_state_path("sn", 0, 0, movable=[p for p in range(5) if m >> p & 1])
    for kind in a.kinds():
        a.shortest_state_path(kind, 0, 0)
    assert len(a._quotient_cache) <= 256
    assert ("sn", frozenset({0})) in a._quotient_cache


def test_node_link_built_once(atlas5):
    assert atlas5.state_graph_node_link("sigma") is atlas5.state_graph_node_link("sigma")
