"""The distances a plan search reads off the per-orbit table, against breadth-first searches."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from service.core.graph.atlas import Atlas
from service.core.motion.distoracle import (ListDistances, QuotientDistances, SetDistances, TableDistances,
                                            target_distances)
from service.core.motion.plan import Planner, crossing_distances
from service.core.motion.planverify import verify_plan
from service.core.geometry.orientation import orientation_signs
from service.core.geometry.signs import encode
from service.core.build.stratify import build_stratification


@pytest.fixture(scope="module", params=[4, 5])
def pair(request):
    """(atlas with the distance table, the same atlas without it)."""
    s = build_stratification(request.param, compact=True)
    return Atlas(s), Atlas(replace(s, distances=None))


def _index(atlas, X):
    return atlas.index_of(encode(orientation_signs(np.asarray(X, dtype=np.float64))))


def _all(oracle, atlas, start):
    """Every stratum's value, reached the way the search reaches them (through neighbours)."""
    seen, todo = {start}, [start]
    while todo:
        u = todo.pop()
        oracle.around(u)
        for v in atlas._nbr[atlas._indptr[u]:atlas._indptr[u + 1]].tolist():
            if v not in seen:
                seen.add(v)
                todo.append(v)
    return np.asarray([oracle[v] for v in range(atlas.n_strata)])


def test_one_target_reads_exact_distances(pair):
    atlas, plain = pair
    rng = np.random.default_rng(3)
    for t in rng.choice(atlas.n_strata, 6, replace=False).tolist():
        bfs = crossing_distances(plain, [t])
        oracle = TableDistances(atlas, t, exact=True)
        start = int(rng.integers(atlas.n_strata))
        assert oracle[start] == bfs[start]  # a walk
        assert np.array_equal(_all(oracle, atlas, start), bfs)


@pytest.mark.parametrize("kind", ["sn", "cyclic", "sigma", "gamma_mn_4"])
def test_state_targets_exact_or_consistent_bounds(pair, kind):
    atlas, plain = pair
    if kind not in atlas.strat.states:  # gamma_mn_4 at n = 4 is sn's
        kind = "sn"
    labels = atlas.state_labels(kind)
    rng = np.random.default_rng(5)
    a, b = atlas.strat.edge_a, atlas.strat.edge_b
    for label in rng.choice(labels, min(5, labels.size), replace=False).tolist():
        members = atlas.members(kind, int(label))
        bfs = crossing_distances(plain, members)
        oracle = target_distances(atlas, members, True)
        if members.size == 1:
            assert isinstance(oracle, TableDistances)
        elif kind in ("sn", "cyclic"):
            assert isinstance(oracle, QuotientDistances)
        else:  # another kind's state: member by member, unless it is a union of orbits
            assert isinstance(oracle, SetDistances) or (isinstance(oracle, QuotientDistances) and oracle.exact)
        if isinstance(oracle, QuotientDistances):
            got = np.asarray([oracle[v] for v in range(atlas.n_strata)])
        else:  # through neighbours, as the search meets them, from a walk at one start
            got = _all(oracle, atlas, int(rng.integers(atlas.n_strata)))
        if oracle.exact:
            assert np.array_equal(got, bfs)
        else:
            assert (got <= bfs).all() and (got >= 0).all()
            assert (np.abs(got[a] - got[b]) <= 1).all()  # consistent: A* stays minimal
        assert oracle.exact or kind not in ("sn", "cyclic")


def test_plans_with_the_table_are_verified_and_minimal(pair):
    atlas, plain = pair
    n = atlas.n
    with_table, without = Planner(atlas), Planner(plain)
    rng = np.random.default_rng(11)
    for trial in range(30):
        X = rng.normal(size=(n, 2))
        src = _index(atlas, X)
        if trial % 3 == 2:
            kind = ["sn", "sigma", "cyclic", "gamma_mn_4"][trial % 12 // 3]
            kind = kind if kind in atlas.strat.states else "sigma"
            labels = atlas.state_labels(kind)
            targets = atlas.members(kind, int(labels[rng.integers(labels.size)]))
        else:
            targets = np.asarray([int(rng.integers(atlas.n_strata))])
        mov = None if trial % 2 == 0 else sorted(rng.choice(n, 2, replace=False).tolist())
        want = crossing_distances(plain, targets, mov)[src]
        if want < 0:
            continue
        try:
            plan = with_table.plan(X, targets, movable=mov)
        except Exception as exc:  # the same answer as without the table
            with pytest.raises(type(exc)):
                without.plan(X, targets, movable=mov)
            continue
        assert plan.shortest == want
        crossings = [s.triple for s in plan.steps]
        fixed = [] if mov is None else [i for i in range(n) if i not in mov]
        verify_plan(X, plan.waypoints, crossings, fixed=fixed, targets=atlas.codes[targets])
        if mov is None:
            assert plan.minimal


def test_without_a_table_the_search_runs_a_bfs(pair):
    _, plain = pair
    assert target_distances(plain, np.asarray([0]), True) is None
    planner = Planner(plain)
    assert isinstance(planner.oracle(np.asarray([0]), tuple(range(plain.n))), ListDistances)
