"""Lookups by relabelling and A* over the implicit graph, against the flat n = 6 tables and
breadth-first search (where BFS is possible)."""

import numpy as np
import pytest

from service.core.errors import NotAStratum
from service.core.geometry.orientation import integer_signs
from service.core.geometry.signs import decode_many, encode_many
from service.core.graph.orbitgraph import OrbitGraph, RestrictionBound, bfs_distances
from service.core.build.orbits import build_orbit_stratification
from service.core.build.stratify import build_stratification


@pytest.fixture(scope="module")
def six():
    flat = build_stratification(6)
    return flat, OrbitGraph(build_orbit_stratification(6)), build_stratification(5)


def test_neighbours_are_the_flat_adjacencies_with_exact_walls(six):
    flat, g, _ = six
    rng = np.random.default_rng(0)
    for i in rng.choice(flat.n_strata, 60, replace=False).tolist():
        code = int(flat.codes[i])
        nb = g.neighbours(code)
        js = np.concatenate([flat.edge_b[flat.edge_a == i], flat.edge_a[flat.edge_b == i]])
        assert sorted(x["code"] for x in nb) == sorted(flat.codes[js].tolist())
        for x in nb:
            want = decode_many(np.asarray([code]), 6)[0]
            want[x["pos"]] = 0
            assert (integer_signs(x["wall"][None])[0] == want).all()
            assert x["middle"] in x["triple"]
        st = g.stratum(code)
        assert int(encode_many(integer_signs(st["witness"][None]))[0]) == code
        assert st["label"] == int(flat.states["sn"][i]) and st["degree"] == len(nb)
        assert st["cyclic"] == int(flat.states["cyclic"][i])


def test_classify_and_bad_codes(six):
    _, g, _ = six
    pts = np.asarray([[0, 0], [10, 0], [10, 10], [0, 10], [5, 3], [2, 7]])
    c = g.classify(pts)
    assert not c["on_wall"] and c["code"] == int(encode_many(integer_signs(pts[None]))[0])
    assert g.classify(np.asarray([[0, 0], [1, 0], [2, 0], [0, 5], [3, 3], [1, 7]]))["on_wall"]
    with pytest.raises(NotAStratum):
        g.frame(int("1010" + "0" * 16, 2))  # +-+- on the first four points: no configuration


def test_the_bound_is_below_bfs_and_astar_finds_bfs_lengths(six):
    flat, g, five = six
    bound = RestrictionBound(6, five.codes, five.edge_a, five.edge_b)
    rng = np.random.default_rng(1)
    for t in rng.choice(flat.n_strata, 4, replace=False).tolist():
        exact = bfs_distances(flat.codes, flat.edge_a, flat.edge_b, t)
        h = bound.for_target(int(flat.codes[t]))(flat.codes)
        assert (h <= exact).all() and h[t] == 0
        # consistent: one crossing changes the bound by at most one
        assert (np.abs(h[flat.edge_a] - h[flat.edge_b]) <= 1).all()
        for s in rng.choice(flat.n_strata, 5, replace=False).tolist():
            path, _ = g.shortest_path(int(flat.codes[s]), int(flat.codes[t]), bound)
            assert len(path) - 1 == exact[s]
            assert all(int(b) in g.neighbour_codes(a).tolist() for a, b in zip(path, path[1:]))


def test_the_pair_bound_is_consistent_and_astar_with_it_is_exact(six):
    from service.core.graph.atlas import Atlas
    from service.core.graph.bounds import excess_table
    from service.core.graph.orbitgraph import PairBound

    flat, g, _ = six
    four = build_stratification(4)
    bound = PairBound(6, four.codes, excess_table(Atlas(four)))
    rng = np.random.default_rng(2)
    for t in rng.choice(flat.n_strata, 3, replace=False).tolist():
        exact = bfs_distances(flat.codes, flat.edge_a, flat.edge_b, t)
        h = bound.for_target(int(flat.codes[t]))(flat.codes)
        assert (h <= exact).all() and h[t] == 0 and (np.abs(h[flat.edge_a] - h[flat.edge_b]) <= 1).all()
        for s in rng.choice(flat.n_strata, 4, replace=False).tolist():
            assert len(g.shortest_path(int(flat.codes[s]), int(flat.codes[t]), bound)[0]) - 1 == exact[s]
