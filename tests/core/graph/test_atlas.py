"""The Atlas against brute-force oracles (networkx BFS, exact geometry of the witnesses)."""

from __future__ import annotations

from fractions import Fraction
from itertools import combinations

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from service.core.errors import InvalidInput
from service.core.graph.atlas import Atlas, NoPath, NotAStratum, alignment, internal_mask
from service.core.geometry.orientation import integer_signs
from service.core.geometry.signs import decode, from_string, to_string, triples
from service.core.build.stratify import build_stratification


@pytest.fixture(scope="module")
def atlases():
    return {n: Atlas(build_stratification(n)) for n in (3, 4, 5, 6)}


def _nx(atlas: Atlas, edge_ok=None, blocked=()):
    s = atlas.strat
    g = nx.Graph()
    g.add_nodes_from(range(atlas.n_strata))
    for e, (a, b) in enumerate(zip(s.edge_a.tolist(), s.edge_b.tolist())):
        if edge_ok is None or edge_ok[e]:
            g.add_edge(a, b)
    g.remove_nodes_from(blocked)
    return g


def _middle_by_geometry(w, triple):
    """The point of a collinear triple lying between the other two (exact, by coordinates)."""
    pts = [tuple(Fraction(int(c)) for c in w[p]) for p in triple]
    key = 0 if len({p[0] for p in pts}) > 1 else 1
    order = sorted(range(3), key=lambda i: pts[i][key])
    return triple[order[1]]


def test_alignment_strings():
    assert alignment((0, 1, 2), 1) == "1-2-3"
    assert alignment((0, 1, 2), 0) == "2-1-3"
    assert alignment((1, 3, 5), 5) == "2-6-4"
    with pytest.raises(InvalidInput):
        alignment((0, 1, 2), 3)


def test_sigma_star_to_first_sign_is_1_2_3(atlases):
    """Appendix A: the wall between (++++) and (-+++) is the alignment 1-2-3."""
    a = atlases[4]
    nb = {to_string(decode(int(a.codes[x.index]), 4)): x for x in a.neighbors(a.index_of(0))}
    assert sorted(nb) == ["+++-", "++-+", "+-++", "-+++"]
    assert nb["-+++"].triple == (0, 1, 2) and nb["-+++"].alignment == "1-2-3"


@pytest.mark.parametrize("n", [4, 5])
def test_every_neighbour_is_one_flip_with_a_wall_witness(atlases, n):
    a = atlases[n]
    tri = triples(n)
    for s in range(a.n_strata):
        here = decode(int(a.codes[s]), n)
        nbs = a.neighbors(s)
        assert len(nbs) == a.degree(s)
        assert [int(a.codes[x.index]) for x in nbs] == sorted(int(a.codes[x.index]) for x in nbs)
        for x in nbs:
            there = decode(int(a.codes[x.index]), n)
            (pos,) = np.nonzero(here != there)[0]
            assert tri[pos] == x.triple
            wall = integer_signs(x.witness)
            assert wall[pos] == 0 and (np.delete(wall, pos) == np.delete(here, pos)).all()
            assert x.middle == _middle_by_geometry(x.witness, x.triple)


def test_lookup(atlases):
    a = atlases[5]
    assert a.index_of(0) == 0
    with pytest.raises(NotAStratum, match="not a stratum of n=5"):
        a.index_of(int("0101010101", 2))
    codes = np.array([0, int(a.codes[-1]), 12345 % 1024], dtype=np.int64)
    got = a.indices_of(codes)
    assert got[0] == 0 and got[1] == a.n_strata - 1
    assert got[2] == a.strat.index_of(int(codes[2]))


def test_consistent_resolves_free_walls(atlases):
    a = atlases[4]
    s = from_string("++++")
    free = np.array([True, False, False, False])
    got = sorted(to_string(decode(int(a.codes[i]), 4)) for i in a.consistent(s, free))
    assert got == ["++++", "-+++"]
    everything = a.consistent(np.zeros(4, np.int8), np.ones(4, bool))
    assert everything.tolist() == list(range(14))
    with pytest.raises(InvalidInput):
        a.consistent(np.zeros(4, np.int8), free)


def test_internal_mask_matches_convex_position(atlases):
    """Internal (some 4 points with odd minuses) iff a witness point lies in a triangle."""
    for n in (4, 5):
        a = atlases[n]
        for s in range(a.n_strata):
            w = a.strat.witnesses[s]
            inside = False
            for q in combinations(range(n), 4):
                for p in q:
                    t = [x for x in q if x != p]
                    d = integer_signs(np.array([w[t[0]], w[t[1]], w[p]]))[0], integer_signs(
                        np.array([w[t[1]], w[t[2]], w[p]])
                    )[0], integer_signs(np.array([w[t[2]], w[t[0]], w[p]]))[0]
                    inside |= len(set(d)) == 1
            assert bool(a.internal[s]) == inside
    assert internal_mask(np.array([0]), 3).tolist() == [False]


def test_one_stratum_is_internal_without_the_whole_mask(atlases):
    for n in (4, 5):
        fresh = Atlas(atlases[n].strat)
        flags = [fresh.is_internal(s) for s in range(fresh.n_strata)]
        assert "internal" not in fresh.__dict__  # no mask built for single answers
        assert flags == fresh.internal.tolist() and [fresh.is_internal(s) for s in range(fresh.n_strata)] == flags


@settings(max_examples=60, deadline=None)
@given(st.data())
def test_shortest_matches_bfs(atlases, data):
    n = data.draw(st.sampled_from([4, 5, 6]))
    a = atlases[n]
    u = data.draw(st.integers(0, a.n_strata - 1))
    v = data.draw(st.integers(0, a.n_strata - 1))
    path = a.shortest_path(u, [v])
    assert path.length == nx.shortest_path_length(_nx(a), u, v)
    _check_walk(a, path, u, {v})


def _check_walk(a: Atlas, path, u, targets, edge_ok=None, blocked=()):
    nodes = [x for x, _ in path.steps]
    assert nodes[0] == u and nodes[-1] in targets and path.steps[0][1] == -1
    for (p, _), (q, e) in zip(path.steps, path.steps[1:]):
        assert {int(a.strat.edge_a[e]), int(a.strat.edge_b[e])} == {p, q}
        assert edge_ok is None or edge_ok[e]
        assert q not in blocked


@settings(max_examples=40, deadline=None)
@given(st.data())
def test_shortest_with_movable_and_avoid_matches_bfs(atlases, data):
    n = data.draw(st.sampled_from([5, 6]))
    a = atlases[n]
    movable = data.draw(st.sets(st.integers(0, n - 1), min_size=1, max_size=n))
    avoid = data.draw(st.sets(st.integers(0, a.n_strata - 1), max_size=30))
    u = data.draw(st.integers(0, a.n_strata - 1))
    v = data.draw(st.integers(0, a.n_strata - 1))
    ok = a.movable_edges(movable)
    blocked = set(avoid)
    g = _nx(a, ok, blocked)
    try:
        path = a.shortest_path(u, [v], movable=movable, avoid=avoid)
    except NoPath as exc:
        assert u in blocked or v in blocked or not (g.has_node(u) and g.has_node(v) and nx.has_path(g, u, v)), exc
        return
    assert path.length == nx.shortest_path_length(g, u, v)
    _check_walk(a, path, u, {v}, ok, blocked)


def test_nearest_member_of_a_state(atlases):
    a = atlases[6]
    g = _nx(a)
    rng = np.random.default_rng(1)
    for kind in ("sn", "sigma", "gamma_mn_5"):
        labels = a.state_labels(kind)
        for _ in range(5):
            u = int(rng.integers(a.n_strata))
            label = int(labels[rng.integers(labels.size)])
            members = a.members(kind, label)
            path = a.shortest_path(u, members)
            dist = nx.multi_source_dijkstra_path_length(g, set(members.tolist()))
            assert path.length == dist[u]
            _check_walk(a, path, u, set(members.tolist()))


def test_convex_position_strata_are_isolated_among_external_ones(atlases):
    """Why the API has no 'avoid internal strata': every neighbour of a stratum in convex
    position is internal, for every n."""
    for n in (4, 5, 6):
        a = atlases[n]
        for s in np.nonzero(~a.internal)[0].tolist():
            assert all(a.internal[x.index] for x in a.neighbors(s))


def test_no_path_reasons(atlases):
    a = atlases[4]
    plus, minus = a.index_of(0), a.index_of(15)
    with pytest.raises(NoPath) as e:
        a.shortest_path(plus, [minus], movable=[0])
    assert e.value.reason == "fixed-wall" and "d234" in str(e.value)
    with pytest.raises(NoPath) as e:
        a.shortest_path(plus, [minus], avoid=[plus])
    assert e.value.reason == "source-avoided"
    with pytest.raises(NoPath) as e:
        a.shortest_path(plus, [minus], avoid=[minus])
    assert e.value.reason == "target-avoided"
    ring = [x.index for x in a.neighbors(plus)]
    with pytest.raises(NoPath) as e:
        a.shortest_path(plus, [minus], avoid=ring)
    assert e.value.reason == "unreachable" and e.value.reachable == 1
    assert "the 1 stratum reachable from the source is not in it" in str(e.value)


@pytest.mark.parametrize("kind", ["sn", "sigma", "gamma_nm_4"])
def test_state_paths_match_quotient_bfs(atlases, kind):
    a = atlases[5]
    of = a.state_of(kind)
    q = nx.Graph()
    q.add_nodes_from(range(a.state_labels(kind).size))
    for x, y in zip(a.strat.edge_a.tolist(), a.strat.edge_b.tolist()):
        if of[x] != of[y]:
            q.add_edge(int(of[x]), int(of[y]))
    k = a.state_labels(kind).size
    for s in range(0, k, 3):
        for t in range(0, k, 5):
            path = a.shortest_state_path(kind, s, t)
            assert path.length == nx.shortest_path_length(q, s, t)
            for (p, _), (r, e) in zip(path.steps, path.steps[1:]):
                ends = {int(of[a.strat.edge_a[e]]), int(of[a.strat.edge_b[e]])}
                assert ends == {p, r}


def test_state_graph_node_link_has_self_loops(atlases):
    a = atlases[5]
    data = a.state_graph_node_link("sn")
    assert [node["id"] for node in data["nodes"]] == ["++++++++++", "+++++++++-", "+++++++---"]
    assert [node["size"] for node in data["nodes"]] == [24, 120, 120]
    loops = {(link["source"], link["target"]) for link in data["links"] if link["source"] == link["target"]}
    assert ("+++++++++-", "+++++++++-") in loops  # section 4: state B holds two adjacent strata
    assert sum(link["weight"] for link in data["links"]) == a.strat.n_edges
    assert next(x for x in data["nodes"] if x["id"] == "+++++++++-")["self_loop"] is True
    sigma = a.state_graph("sigma")
    assert not any(u == v for u, v in sigma.edges)  # Definition 2: no two adjacent strata share a state


def test_csr_matches_a_sort_of_both_directions():
    from service.core.graph.atlas import _csr

    rng = np.random.default_rng(0)
    for size in (5, 50, 2000):
        a, b = rng.integers(0, size, 5000), rng.integers(0, size, 5000)
        pairs = np.unique(np.stack([a[a < b], b[a < b]], 1), axis=0)
        for shuffle in (False, True):
            ea, eb = pairs[:, 0], pairs[:, 1]
            if shuffle:
                o = rng.permutation(len(ea))
                ea, eb = ea[o], eb[o]
            src, dst = np.concatenate([ea, eb]), np.concatenate([eb, ea])
            eid = np.concatenate([np.arange(ea.size)] * 2)
            order = np.lexsort((dst, src))
            indptr, nbr, edge = _csr(ea, eb, size)
            assert np.array_equal(indptr, np.concatenate([[0], np.cumsum(np.bincount(src, minlength=size))]))
            assert np.array_equal(nbr, dst[order]) and np.array_equal(edge, eid[order])


def test_members_grouping_matches_a_scan(atlases):
    for n in (5, 6):
        a = atlases[n]
        for kind in ("sn", "sigma", "cyclic"):
            of = a.state_of(kind)
            for s, label in enumerate(a.state_labels(kind).tolist()):
                got = a.members(kind, label)
                assert got.dtype == np.int64 and got.tolist() == np.nonzero(of == s)[0].tolist()


def test_csr_rows_match_the_list_rows_and_give_the_same_paths(atlases):
    """n = 7 keeps the adjacency as memoryview CSR rows; the searches must not notice."""
    from service.core.graph.atlas import _CsrRows

    a = atlases[6]
    b = Atlas(a.strat)
    b._adj = _CsrRows(b._indptr, b._nbr, b._nbr_edge)
    assert len(b._adj) == a.n_strata
    for s in range(0, a.n_strata, 97):
        assert b._adj[s] == a._adj[s] and all(type(x) is int for pair in b._adj[s] for x in pair)
    rng = np.random.default_rng(3)
    for _ in range(30):
        u, v = (int(x) for x in rng.integers(0, a.n_strata, 2))
        avoid = rng.integers(0, a.n_strata, 20).tolist()
        avoid = [x for x in avoid if x not in (u, v)]
        for kw in ({}, {"movable": [0, 2]}, {"avoid": avoid}):
            try:
                want = a.shortest_path(u, [v], **kw).steps
            except NoPath as exc:
                with pytest.raises(NoPath) as got:
                    b.shortest_path(u, [v], **kw)
                assert (got.value.reason, got.value.reachable) == (exc.reason, exc.reachable)
                continue
            assert b.shortest_path(u, [v], **kw).steps == want
