"""Perception noise: factors, reproducible sampling, exact sampled signs, and probabilities that
agree with an independent plain Monte-Carlo estimate within the stated interval."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from service.core.errors import InvalidInput
from service.core.perception.noise import _codes, _draw, estimate, interval, noise_factors, sample
from service.core.geometry.orientation import orientation_signs
from service.core.geometry.signs import encode, encode_many
from service.core.build.stratify import build_stratification

SQUARE5 = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 3.0], [1.0, 1.5]])


@pytest.fixture(scope="module")
def strat5():
    return build_stratification(5)


def test_factor_forms():
    assert noise_factors(0.0, 2).tolist() == [[[0.0, 0.0], [0.0, 0.0]]] * 2
    assert noise_factors([1.0, 2.0], 2)[1].tolist() == [[2.0, 0.0], [0.0, 2.0]]
    cov = [[4.0, 2.0], [2.0, 2.0]]
    (f,) = noise_factors([cov], 1)
    assert (f @ f.T).tolist() == cov and f[0, 1] == 0.0
    (g,) = noise_factors([[[0.0, 0.0], [0.0, 9.0]]], 1)  # degenerate: noise along y only
    assert g.tolist() == [[0.0, 0.0], [0.0, 3.0]]


@pytest.mark.parametrize(
    "sigma, message",
    [
        (-0.1, r"noise.sigma must be >= 0 \(a standard deviation\); got -0.1"),
        ([0.1, -2.0, 0.1], r"noise.sigma must be >= 0 \(standard deviations\); p2 has -2.0"),
        ([0.1, 0.2], r"noise.sigma has 2 entries; the configuration has 3 points"),
        ([[[1.0, 0.5], [0.4, 1.0]]] * 3, r"the covariance of p1 must be symmetric"),
        ([[[1.0, 2.0], [2.0, 1.0]]] * 3, r"the covariance of p1 must be positive semi-definite"),
        ([[[1.0, 0.0], [0.0, -1.0]]] * 3, r"the covariance of p1 must be positive semi-definite"),
        (float("nan"), r"noise.sigma must be finite numbers"),
        ([[1.0, 2.0, 3.0]] * 3, r"a covariance per point is a 2x2 matrix"),
    ],
)
def test_bad_sigma(sigma, message):
    with pytest.raises(InvalidInput, match=message):
        noise_factors(sigma, 3)


def test_sampling_is_reproducible_and_has_the_asked_covariance():
    f = noise_factors([[[4.0, 1.2], [1.2, 1.0]]] * 5, 5)
    a, b = sample(SQUARE5, f, 50_000, 3), sample(SQUARE5, f, 50_000, 3)
    assert (a == b).all() and not (a == sample(SQUARE5, f, 50_000, 4)).all()
    d = a[:, 2] - SQUARE5[2]
    assert np.abs(np.cov(d.T) - [[4.0, 1.2], [1.2, 1.0]]).max() < 0.1
    assert np.abs(d.mean(axis=0)).max() < 0.03


def test_sampled_codes_are_the_exact_signs():
    # nearly collinear points with tiny noise: many triples are left to the exact fallback
    base = np.array([[0.1, 0.1], [0.2, 0.2], [0.3, 0.3], [1.0, 0.0], [0.0, 1.0]])
    for sigma in (1e-17, 1e-3, [0.0, 0.0, 0.0, 1.0, 1.0]):
        f = noise_factors(sigma, 5)
        codes, wall = _codes(*_draw(base, f, 4000, 1))
        signs = orientation_signs(sample(base, f, 4000, 1))
        exact_wall = (signs == 0).any(axis=1)
        assert (wall == exact_wall).all()
        assert (codes[~wall] == encode_many(signs[~exact_wall])).all()
    assert wall.all()  # p1, p2, p3 noise-free and exactly collinear (0.1, 0.2, 0.3 on y = x)


def _naive(points, sigma_or_cov, samples, seed, strat):
    """Independent plain Monte-Carlo: one configuration at a time, numpy's own samplers."""
    rng = np.random.default_rng(seed)
    code_index = {int(c): i for i, c in enumerate(strat.codes)}
    counts: Counter = Counter()
    if np.ndim(sigma_or_cov) != 0:  # symmetric square roots (eigen-decomposition, not Cholesky)
        w, v = np.linalg.eigh(sigma_or_cov)
        roots = np.einsum("nij,nj,nkj->nik", v, np.sqrt(np.maximum(w, 0)), v)
    for _ in range(samples):
        if np.ndim(sigma_or_cov) == 0:
            q = rng.normal(points, sigma_or_cov)
        else:
            q = points + np.einsum("nij,nj->ni", roots, rng.standard_normal(points.shape))
        counts[code_index[encode(orientation_signs(q))]] += 1
    return counts


@pytest.mark.parametrize(
    "noise",
    [0.6, [[[0.5, 0.3], [0.3, 0.4]], [[0.1, 0.0], [0.0, 0.1]], [[0.3, -0.1], [-0.1, 0.2]], [[0.2, 0.0], [0.0, 0.6]], [[0.4, 0.2], [0.2, 0.3]]]],
)
def test_probabilities_agree_with_plain_monte_carlo(strat5, noise):
    n_est, n_naive = 20_000, 20_000
    est = estimate(SQUARE5, noise_factors(noise, 5), n_est, 11, strat5)
    assert est.method == "sampled" and est.samples == n_est and est.interval == interval(n_est)
    assert abs(est.p.sum() - 1.0) < 1e-12 and est.wall == 0.0 and (np.diff(est.p) <= 0).all()
    counts = _naive(SQUARE5, noise if np.ndim(noise) == 0 else np.asarray(noise), n_naive, 12345, strat5)
    tol = est.interval + interval(n_naive)
    p_est = dict(zip(est.index.tolist(), est.p.tolist()))
    assert len(p_est) >= 5  # a spread-out answer, not a trivial one
    for i in set(p_est) | set(counts):
        assert abs(p_est.get(i, 0.0) - counts[i] / n_naive) <= tol, i
    # states: sums of strata, checked the same way
    lab = np.asarray(strat5.states["sn"])
    naive_states: Counter = Counter()
    for i, c in counts.items():
        naive_states[int(lab[i])] += c
    codes, probs = est.states["sn"]
    for c, p in zip(codes.tolist(), probs.tolist()):
        assert abs(p - naive_states[c] / n_naive) <= tol


def test_no_noise_is_exact(strat5):
    est = estimate(SQUARE5, noise_factors(0.0, 5), 1000, 0, strat5)
    assert est.method == "exact" and est.samples == 1 and est.interval == 0.0 and est.p.tolist() == [1.0]
    assert int(np.asarray(strat5.codes)[est.index[0]]) == encode(orientation_signs(SQUARE5))
