"""Plans under uncertainty: step probabilities against Monte-Carlo, robust placements, refusals.

Every robust plan is still judged by the exact verifier. A step's ``p_success`` under actuation
noise alone is a polygon mass with a stated bound, so it must agree with a plain Monte-Carlo
estimate of the same step (10^5 seeded samples of the landing point, classified by exact signs)
within the 99.9 % interval plus the bound. With perception noise the other points' uncertainty is
a first-order approximation: it is checked against a joint Monte-Carlo with a stated tolerance.
"""

from __future__ import annotations

from math import sqrt

import numpy as np
import pytest

from service.core.errors import InvalidInput, NoPlan
from service.core.geometry.orientation import orientation_signs
from service.core.geometry.signs import encode
from service.core.motion.movecells import incident
from service.core.motion.plan import Planner
from service.core.motion.planverify import verify_plan
from service.core.motion.robust import Uncertainty, cell_halfplanes, step_success
from service.core.motion.success import mass

Z999 = 3.2905267314919255
N = 100_000


@pytest.fixture(scope="module")
def atlases(store_path_n6):
    from service.ops import Service

    return Service.from_store(store_path_n6).atlases


def _landing_mc(W, m, cov, factors=None, seed=0, samples=N) -> float:
    """The fraction of landings of m around W[m] (and, with ``factors``, of the other points
    seen with that noise) whose incident signs are the planned ones."""
    rng = np.random.default_rng(seed)
    W = np.asarray(W, dtype=np.float64)
    inc = [q for q, _, _ in incident(len(W), m)]
    want = orientation_signs(W)[inc]
    Y = np.repeat(W[None], samples, axis=0)
    if factors is not None:
        Y = Y + np.einsum("nij,snj->sni", factors, rng.standard_normal(Y.shape))
    Y[:, m] = W[m] + rng.multivariate_normal([0, 0], cov, size=samples)
    return float((orientation_signs(Y)[:, inc] == want).all(axis=1).mean())


def _diag(X) -> float:
    X = np.asarray(X)
    return float(np.hypot(*(X.max(0) - X.min(0))))


def _verify(atlas, X, plan, targets):
    verify_plan(X, plan.waypoints, [s.triple for s in plan.steps], targets=atlas.codes[targets])


@pytest.mark.parametrize("objective", ["shortest", "robust"])
def test_step_probabilities_agree_with_monte_carlo(atlases, objective):
    atlas = atlases[6]
    planner = Planner(atlas)
    rng = np.random.default_rng(61)
    checked = 0
    for trial in range(4):
        X = rng.normal(size=(6, 2))
        t = int(rng.integers(atlas.n_strata))
        d = _diag(X)
        # anisotropic: 2 % of the diagonal along a tilted axis, 0.5 % across it
        R = np.array([[np.cos(0.6), -np.sin(0.6)], [np.sin(0.6), np.cos(0.6)]])
        cov = R @ np.diag([(0.02 * d) ** 2, (0.005 * d) ** 2]) @ R.T
        plan = planner.plan(X, [t], uncertainty=Uncertainty(actuation=cov), objective=objective)
        _verify(atlas, X, plan, [t])
        assert plan.method.startswith("exact-polygon") and len(plan.success) == len(plan.steps)
        assert plan.p_success == pytest.approx(np.prod([p for p, _ in plan.success]))
        for k in range(0, len(plan.steps), 4):  # a few steps of each plan
            s, W = plan.steps[k], plan.waypoints[k]
            p, bound = plan.success[k]
            est = _landing_mc(W, s.move, cov, seed=trial * 100 + k)
            half = Z999 * sqrt(max(p * (1 - p), 1.0 / N) / N)
            assert abs(est - p) <= half + bound, (k, p, est, bound)
            assert bound < 1e-9
            checked += 1
    assert checked >= 8


def test_no_uncertainty_changes_nothing(atlases):
    atlas = atlases[5]
    planner = Planner(atlas)
    rng = np.random.default_rng(5)
    for _ in range(5):
        X = rng.normal(size=(5, 2))
        t = int(rng.integers(atlas.n_strata))
        a = planner.plan(X, [t])
        b = planner.plan(X, [t], uncertainty=Uncertainty(actuation=0.01 * np.eye(2)))
        assert [w.tobytes() for w in a.waypoints] == [w.tobytes() for w in b.waypoints]
        assert (a.success, a.method, a.p_success, a.bound) == ([], "deterministic", 1.0, 0.0)
        assert len(b.success) == len(b.steps) and b.method != "deterministic"


def test_robust_beats_plain_in_the_same_cell(atlases):
    atlas = atlases[6]
    planner = Planner(atlas)
    rng = np.random.default_rng(8)
    done = 0
    while done < 6:
        X = rng.normal(size=(6, 2))
        src = atlas.index_of(encode(orientation_signs(X)))
        nbrs = [v for v, e in atlas._adj[src]]
        t = int(nbrs[rng.integers(len(nbrs))])
        cov = np.array([[0.002, 0.0012], [0.0012, 0.0015]]) * _diag(X) ** 2
        unc = Uncertainty(actuation=cov)
        try:
            plain = planner.plan(X, [t], movable=[5], uncertainty=unc)
        except NoPlan:
            continue
        robust = planner.plan(X, [t], movable=[5], uncertainty=unc, objective="robust")
        _verify(atlas, X, robust, [t])
        assert len(plain.steps) == len(robust.steps) == 1
        # the same cell (one movable point, one crossing): the optimum is at least as good
        assert robust.p_success >= plain.p_success - 1e-9
        # and a local maximum of the exact mass: no nearby point of the cell in the box does better
        lo, hi = X.min(0) - _diag(X), X.max(0) + _diag(X)  # the default box
        W = robust.waypoints[0]
        H = cell_halfplanes(W, 5, [int(orientation_signs(W)[q]) for q, _, _ in incident(6, 5)])
        y = W[5]
        sd = sqrt(float(np.linalg.eigvalsh(cov).min()))
        for ang in np.linspace(0, 2 * np.pi, 8, endpoint=False):
            z = y + 0.05 * sd * np.array([np.cos(ang), np.sin(ang)])
            if (z >= lo).all() and (z <= hi).all():
                assert mass(z, cov, H)[0] <= robust.p_success + 1e-6
        done += 1


def test_perception_noise_first_order_against_monte_carlo(atlases):
    # the other points' noise is an approximation: measured here against a joint Monte-Carlo
    atlas = atlases[5]
    planner = Planner(atlas)
    rng = np.random.default_rng(12)
    errs = []
    for trial in range(5):
        X = rng.normal(size=(5, 2))
        t = int(rng.integers(atlas.n_strata))
        d = _diag(X)
        factors = np.repeat((0.01 * d * np.eye(2))[None], 5, axis=0)
        unc = Uncertainty(actuation=(0.01 * d) ** 2 * np.eye(2), factors=factors)
        plan = planner.plan(X, [t], uncertainty=unc, objective="robust")
        _verify(atlas, X, plan, [t])
        for k in range(min(3, len(plan.steps))):
            est = _landing_mc(plan.waypoints[k], plan.steps[k].move, unc.actuation, factors, seed=trial, samples=20_000)
            errs.append(abs(est - plan.success[k][0]))
        assert "first-order" in plan.method
    assert max(errs) < 0.06 and float(np.mean(errs)) < 0.015, errs


def test_step_success_without_uncertainty_is_one():
    X = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 3.0], [2.0, 1.0]])
    assert step_success(X, 4, Uncertainty()) == (1.0, 0.0)


def test_min_success_and_bad_arguments(atlases):
    atlas = atlases[5]
    planner = Planner(atlas)
    X = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 3.0], [2.0, 1.0]])
    t = atlas.index_of(encode(orientation_signs(np.array([[0, 0], [4, 0], [4, 3], [0, 3], [5, 5.0]]))))
    unc = Uncertainty(actuation=0.3 * np.eye(2))
    plan = planner.plan(X, [t], uncertainty=unc, objective="robust")
    with pytest.raises(NoPlan) as exc:
        planner.plan(X, [t], uncertainty=unc, objective="robust", min_success=min(1.0, plan.p_success * 1.5))
    e = exc.value
    assert e.reason == "success" and e.extra["best"] == pytest.approx(plan.p_success)
    assert 1 <= e.extra["step"] <= len(plan.steps)
    assert e.extra["p_step"] == pytest.approx(min(p for p, _ in plan.success))
    assert planner.plan(X, [t], uncertainty=unc, objective="robust", min_success=plan.p_success * 0.99).steps
    with pytest.raises(InvalidInput, match="objective must be one of shortest, robust"):
        planner.plan(X, [t], objective="fastest")
    with pytest.raises(InvalidInput, match="needs something to be robust against"):
        planner.plan(X, [t], objective="robust")
    for bad in (0, 1.5, float("nan"), -0.2):
        with pytest.raises(InvalidInput, match=r"min_success is a probability in \(0, 1\]"):
            planner.plan(X, [t], min_success=bad)
