"""Motion plans: every plan re-checked by the exact verifier, lengths against the stored graph."""

from __future__ import annotations

import numpy as np
import pytest

from service.core.errors import InvalidInput, NoPlan, WitnessError
from service.core.geometry.orientation import orientation_signs
from service.core.motion.plan import Planner, crossing_distances, relative_clearance
from service.core.motion.planverify import verify_plan, verify_step
from service.core.geometry.signs import encode


@pytest.fixture(scope="module")
def atlases(store_path_n6):
    from service.ops import Service

    return Service.from_store(store_path_n6).atlases


def _index(atlas, X):
    return atlas.index_of(encode(orientation_signs(np.asarray(X, dtype=np.float64))))


def _check(atlas, X, plan, targets, movable=None, clearance=None):
    """The only judge: the exact verifier, plus the plan's own bookkeeping."""
    n = atlas.n
    fixed = [i for i in range(n) if movable is not None and i not in movable]
    crossings = [s.triple for s in plan.steps]
    verify_plan(X, plan.waypoints, crossings, fixed=fixed, targets=atlas.codes[targets], clearance=clearance)
    prev = np.asarray(X, dtype=np.float64)
    for step, w in zip(plan.steps, plan.waypoints):
        assert tuple(prev[step.move]) == step.start and tuple(w[step.move]) == step.end
        assert encode(orientation_signs(w)) == step.code
        if step.triple is not None:
            assert verify_step(prev, w, step.triple)["middle"] == step.middle
        prev = w
    assert plan.length == sum(t is not None for t in crossings)
    assert plan.minimal == (plan.length == plan.shortest)


# ---- the verifier ---------------------------------------------------------------------------
SQUARE5 = [[0, 0], [4, 0], [4, 3], [0, 3], [2, 0.5]]


def test_verify_step_accepts_one_crossing():
    after = [[0, 0], [4, 0], [4, 3], [0, 3], [2, -0.5]]
    assert verify_step(SQUARE5, after, (0, 1, 4)) == {"moved": 4, "t": __import__("fractions").Fraction(1, 2), "middle": 4}


@pytest.mark.parametrize(
    "after, triple, message",
    [
        ([[0, 0], [4, 0], [4, 3], [0, 3], [2, 0.5]], None, "moves exactly one point; this one moves 0"),
        ([[0, 1], [4, 0], [4, 3], [0, 3], [2, -0.5]], (0, 1, 4), "moves exactly one point; this one moves 2"),
        ([[0, 0], [4, 0], [4, 3], [0, 3], [2, -0.5]], None, "d125 changes sign but is not the planned wall"),
        ([[0, 0], [4, 0], [4, 3], [0, 3], [2, 2]], (0, 1, 4), "the planned wall d125 is not crossed"),
        ([[0, 0], [4, 0], [4, 3], [0, 3], [5, -1]], (0, 1, 4), "d235 changes sign but is not the planned wall"),
        ([[0, 0], [4, 0], [4, 3], [0, 3], [2, 0]], (0, 1, 4), "d125 is zero at an end of the step"),
        ([[0, 0], [4, 0], [4, 3], [0, 3], [2, -0.5]], (0, 2, 3), "the planned wall d134 is not crossed"),
    ],
)
def test_verify_step_rejects(after, triple, message):
    with pytest.raises(WitnessError, match=message):
        verify_step(SQUARE5, after, triple)


def test_verify_plan_rejects_a_moved_fixed_point_and_a_missed_target():
    after = [[0, 0], [4, 0], [4, 3], [0, 3], [2, -0.5]]
    with pytest.raises(WitnessError, match="fixed point p5 moved"):
        verify_plan(SQUARE5, [after], [(0, 1, 4)], fixed=[4])
    with pytest.raises(WitnessError, match="not in the target"):
        verify_plan(SQUARE5, [after], [(0, 1, 4)], targets=[encode(orientation_signs(np.array(SQUARE5, float)))])
    with pytest.raises(WitnessError, match="closer than the clearance"):
        verify_plan(SQUARE5, [after], [(0, 1, 4)], clearance=0.5)
    verify_plan(SQUARE5, [after], [(0, 1, 4)], fixed=[0, 1, 2, 3], clearance=0.05)


# ---- plans against the stored graph ---------------------------------------------------------
@pytest.mark.parametrize("n, trials", [(4, 40), (5, 40), (6, 25)])
def test_random_plans_are_exact_and_minimal(atlases, n, trials):
    atlas = atlases[n]
    planner = Planner(atlas)
    rng = np.random.default_rng(100 + n)
    minimal = 0
    for _ in range(trials):
        X = rng.normal(size=(n, 2))
        t = int(rng.integers(atlas.n_strata))
        plan = planner.plan(X, [t])
        _check(atlas, X, plan, [t])
        assert plan.shortest == atlas.shortest_path(_index(atlas, X), [t]).length
        minimal += plan.minimal
    # every point movable: a shortest path is realised by single-point moves in every trial
    assert minimal == trials


@pytest.mark.parametrize("n, kind", [(4, "sigma"), (5, "sn"), (5, "gamma_mn_4"), (6, "sigma"), (6, "cyclic")])
def test_state_targets(atlases, n, kind):
    atlas = atlases[n]
    planner = Planner(atlas)
    rng = np.random.default_rng(7 * n)
    labels = atlas.state_labels(kind)
    for _ in range(8):
        X = rng.normal(size=(n, 2))
        label = int(labels[rng.integers(labels.size)])
        members = atlas.members(kind, label)
        plan = planner.plan(X, members)
        _check(atlas, X, plan, members)
        end = plan.waypoints[-1] if plan.waypoints else X
        assert int(atlas.strat.states[kind][_index(atlas, end)]) == label
        assert plan.shortest == atlas.shortest_path(_index(atlas, X), members).length
        assert plan.minimal


@pytest.mark.parametrize("k", [1, 2, 4])
def test_movable_subsets_keep_fixed_points(atlases, k):
    atlas = atlases[6]
    planner = Planner(atlas)
    rng = np.random.default_rng(50 + k)
    outcomes = {"minimal": 0, "longer": 0}
    for _ in range(12):
        X = rng.normal(size=(6, 2))
        mov = sorted(rng.choice(6, k, replace=False).tolist())
        src = _index(atlas, X)
        dist = crossing_distances(atlas, [src], mov)
        t = int(rng.choice(np.flatnonzero(dist > 0)))
        assert dist[t] == atlas.shortest_path(src, [t], movable=mov).length
        try:
            plan = planner.plan(X, [t], movable=mov)
        except NoPlan as exc:
            assert exc.reason in ("no-cell", "not-found")
            outcomes[exc.reason] = outcomes.get(exc.reason, 0) + 1
            continue
        _check(atlas, X, plan, [t], movable=mov)
        assert plan.shortest == dist[t]
        assert all(s.move in mov for s in plan.steps)
        outcomes["minimal" if plan.minimal else "longer"] += 1
    assert outcomes["minimal"] >= 9


def test_three_points(atlases):
    atlas = atlases[3]
    X = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]
    for movable in (None, [0], [2]):
        plan = Planner(atlas).plan(X, [1 - _index(atlas, X)], movable=movable)
        _check(atlas, X, plan, [1 - _index(atlas, X)], movable=movable)
        assert plan.length == 1 and plan.minimal


def test_tick_is_called_and_may_stop_the_search(atlases):
    atlas = atlases[6]
    X = np.random.default_rng(11).normal(size=(6, 2))
    calls = []

    def tick():
        calls.append(1)
        raise TimeoutError("deadline")

    with pytest.raises(TimeoutError):
        # 2 movable points and a far target: many placements, so the tick comes round
        Planner(atlas).plan(X, [int(np.argmax(crossing_distances(atlas, [_index(atlas, X)], [0, 1])))],
                            movable=[0, 1], tick=tick)
    assert calls == [1]


def test_already_there(atlases):
    atlas = atlases[5]
    plan = Planner(atlas).plan(SQUARE5, [_index(atlas, SQUARE5)])
    assert (plan.steps, plan.waypoints, plan.length, plan.minimal) == ([], [], 0, True)


# ---- single movable point: the cells of the fixed points decide -----------------------------
RECT = [[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 3.0], [2.0, 1.0]]
# p1..p4 in the same order type but with p1p4 and p2p3 meeting above (2, 6); p5 beyond the apex
TRAPEZOID = [[0.0, 0.0], [4.0, 0.0], [3.0, 3.0], [1.0, 3.0], [2.0, 10.0]]


def test_single_point_target_without_a_cell(atlases):
    atlas = atlases[5]
    t = _index(atlas, TRAPEZOID)
    assert crossing_distances(atlas, [t], [4])[_index(atlas, RECT)] > 0  # combinatorially fine
    with pytest.raises(NoPlan) as exc:
        Planner(atlas).plan(RECT, [t], movable=[4])
    assert exc.value.reason == "no-cell"
    assert str(exc.value) == (
        "with p1, p2, p3, p4 fixed where they are, the target needs p5 in a cell that the lines "
        "through pairs of the fixed points do not bound: d145 > 0, d235 < 0 cannot hold together"
    )
    # moving p3 and p4 as well makes it possible
    plan = Planner(atlas).plan(RECT, [t], movable=[2, 3, 4])
    _check(atlas, RECT, plan, [t], movable=[2, 3, 4])


def test_target_needs_a_fixed_point(atlases):
    atlas = atlases[5]
    t = _index(atlas, [[0, 0], [0, 3], [4, 3], [4, 0], [2, 1]])  # p1..p4 clockwise
    with pytest.raises(NoPlan) as exc:
        Planner(atlas).plan(RECT, [t], movable=[4])
    assert exc.value.reason == "fixed-wall"
    assert "none of points 1, 2, 3 may move" in str(exc.value)


# ---- clearance, box, steps, bad input -------------------------------------------------------
def test_clearance_is_kept(atlases):
    atlas = atlases[6]
    planner = Planner(atlas)
    rng = np.random.default_rng(3)
    done = 0
    while done < 6:
        X = rng.normal(size=(6, 2))
        scale = float(np.hypot(*(X.max(0) - X.min(0))))
        if relative_clearance(X, scale).min() < 0.03:
            continue
        t = int(rng.integers(atlas.n_strata))
        plan = planner.plan(X, [t], clearance=0.03)
        _check(atlas, X, plan, [t], clearance=0.03)
        assert plan.clearance >= 0.03 and plan.warnings == []
        done += 1


def test_clearance_too_large_and_negative(atlases):
    atlas = atlases[5]
    t = _index(atlas, [[0, 0], [4, 0], [4, 3], [0, 3], [5, 5]])
    with pytest.raises(NoPlan) as exc:
        Planner(atlas).plan(RECT, [t], movable=[4], clearance=0.9)
    assert exc.value.reason == "clearance"
    with pytest.raises(InvalidInput, match="clearance must be a finite number >= 0"):
        Planner(atlas).plan(RECT, [t], clearance=-0.1)


def test_box(atlases):
    atlas = atlases[5]
    planner = Planner(atlas)
    t = _index(atlas, [[0, 0], [4, 0], [4, 3], [0, 3], [5, 5]])
    box = (-0.5, -0.5, 4.5, 3.5)
    plan = planner.plan(RECT, [t], box=box)
    _check(atlas, RECT, plan, [t])
    for w in plan.waypoints:
        assert (w[:, 0] >= box[0]).all() and (w[:, 0] <= box[2]).all()
        assert (w[:, 1] >= box[1]).all() and (w[:, 1] <= box[3]).all()
    with pytest.raises(NoPlan) as exc:
        planner.plan(RECT, [t], movable=[4], box=(-0.5, -0.5, 4.0, 3.5))
    assert exc.value.reason == "bounds"
    with pytest.raises(InvalidInput, match=r"the box does not contain the points: p2 = \(4, 0\), p3 = \(4, 3\)$"):
        planner.plan(RECT, [t], box=(-1, -1, 3.5, 5))


def test_max_steps_and_bad_input(atlases):
    atlas = atlases[5]
    planner = Planner(atlas)
    t = _index(atlas, [[0, 0], [4, 0], [4, 3], [0, 3], [5, 5]])
    with pytest.raises(NoPlan, match="needs at least 4 wall crossings with these movable points; max_steps is 3"):
        planner.plan(RECT, [t], max_steps=3)
    plan = planner.plan(RECT, [t], max_steps=4)
    assert len(plan.steps) <= 4 and plan.length == 4
    with pytest.raises(InvalidInput, match="movable points must be a non-empty subset of 1..5"):
        planner.plan(RECT, [t], movable=[5])
    with pytest.raises(InvalidInput, match="lies on a wall"):
        planner.plan([[0, 0], [4, 0], [4, 3], [0, 3], [2, 0]], [t])
