"""Gaussian mass over convex polygons: against identities of Owen's T and seeded Monte-Carlo.

Every mass is compared with a plain Monte-Carlo estimate of 10^5 seeded samples: the two must
agree within the estimate's 99.9 % interval (3.29 standard errors of the computed p) plus the
stated bound. The cells include an anisotropic covariance, a thin sliver, cells unbounded on
one or more sides, a mean outside the cell and a mean on a vertex.
"""

from __future__ import annotations

from math import atan, erfc, pi, sqrt

import numpy as np
import pytest

from service.core.motion.success import gradient, mass, maximise, owens_t

Z999 = 3.2905267314919255  # two-sided 99.9 % normal quantile
N = 100_000


def _q(x: float) -> float:
    return 0.5 * erfc(x / sqrt(2.0))


def _mc(mean, cov, H, seed: int) -> float:
    rng = np.random.default_rng(seed)
    Y = rng.multivariate_normal(mean, cov, size=N)
    H = np.asarray(H, dtype=np.float64).reshape(-1, 3)
    return float((Y @ H[:, :2].T + H[:, 2] > 0).all(axis=1).mean())


def _agree(mean, cov, H, seed):
    p, bound = mass(mean, cov, H)
    est = _mc(mean, cov, H, seed)
    half = Z999 * sqrt(max(p * (1 - p), 1.0 / N) / N)
    assert abs(est - p) <= half + bound, (p, bound, est, half)
    assert 0 <= bound < 1e-9
    return p


def test_owens_t_identities():
    hs = np.array([0.0, 0.1, 0.5, 1.0, 2.0, 3.5, 6.0, 8.9, 9.5, 20.0])
    # T(h, 1) = Phi(h) Q(h) / 2 ; T(h, inf) = Q(h) / 2 ; T(h, 0) = 0 ; T(0, a) = atan(a) / 2 pi
    v1, b1 = owens_t(hs, 1.0)
    vi, bi = owens_t(hs, np.inf)
    v0, _ = owens_t(hs, 0.0)
    for h, a, b, c, d in zip(hs, v1, b1, vi, bi):
        assert abs(a - 0.5 * (1 - _q(h)) * _q(h)) <= b + 1e-16
        assert abs(c - 0.5 * _q(h)) <= d + 1e-16
    assert (v0 == 0).all()
    for a in (0.3, 1.0, 4.0, -2.0):
        assert owens_t(0.0, a)[0] == pytest.approx(atan(a) / (2 * pi), abs=1e-16)
    # symmetric in h, odd in a; T(h, a) + T(ah, 1/a) = (Phi(h) + Phi(ah))/2 - Phi(h) Phi(ah)
    assert owens_t(-1.3, -0.7)[0] == -owens_t(1.3, 0.7)[0]
    for h, a in [(0.4, 0.6), (1.7, 2.5), (3.0, 0.9), (0.05, 30.0)]:
        lhs = owens_t(h, a)[0] + owens_t(h * a, 1 / a)[0]
        P, Pa = 1 - _q(h), 1 - _q(a * h)
        assert lhs == pytest.approx(0.5 * (P + Pa) - P * Pa, abs=1e-14)


def test_owens_t_against_quadrature():
    # T(h, a) = 1/(2 pi) int_0^a exp(-h^2 (1 + x^2) / 2) / (1 + x^2) dx, composite Simpson, 2e5 panels
    for h, a in [(0.3, 0.5), (1.2, 1.0), (2.5, 0.2), (0.8, 3.0), (4.0, 0.999)]:
        x = np.linspace(0.0, a, 200_001)
        f = np.exp(-0.5 * h * h * (1 + x * x)) / (1 + x * x)
        w = np.ones_like(x)
        w[1:-1:2], w[2:-1:2] = 4, 2
        ref = (x[1] - x[0]) / 3 * (w * f).sum() / (2 * pi)
        v, b = owens_t(h, a)
        assert abs(v - ref) <= b + 1e-13


ANISO = [[4.0, 1.5], [1.5, 0.8]]


@pytest.mark.parametrize(
    "name, mean, cov, H",
    [
        ("triangle, isotropic", [0.2, 0.1], [[1.0, 0.0], [0.0, 1.0]], [(0, 1, 1), (1, 0, 1), (-1, -1, 1.5)]),
        ("hexagon, anisotropic", [0.3, -0.2], ANISO,
         [(np.cos(t), np.sin(t), 1.7) for t in np.linspace(0, 2 * pi, 7)[:-1]]),
        ("thin sliver", [0.0, 0.0], [[0.04, 0.01], [0.01, 0.09]],
         [(0.02, 1.0, 0.01), (-0.02, -1.0, 0.01), (1.0, 0.0, 2.0), (-1.0, 0.0, 2.0)]),
        ("unbounded on one side", [0.5, 0.5], ANISO, [(1, 0, 0), (0, 1, 0), (-1, -1, 3)][:2] + [(-1, 0.3, 2.0)]),
        ("a wedge (two rays)", [1.0, 0.2], ANISO, [(1, 2, -0.5), (1, -1, 0.2)]),
        ("a strip (parallel lines)", [0.0, 0.3], ANISO, [(0.3, 1, 1), (-0.3, -1, 0.5)]),
        ("mean outside", [3.0, 2.0], ANISO, [(0, 1, 1), (1, 0, 1), (-1, -1, 1.5)]),
        ("mean outside, unbounded", [-2.0, 0.0], [[0.3, 0.0], [0.0, 2.0]], [(1, 0, 0.5), (0.2, 1, 0)]),
        ("mean on a vertex", [0.0, 0.0], ANISO, [(1, 0, 0), (0, 1, 0), (-1, -1, 2)]),
        ("mean on an edge", [0.0, 0.5], [[1.0, 0.0], [0.0, 1.0]], [(1, 0, 0), (0, 1, 0), (-1, -1, 2)]),
        ("far tail", [0.0, 0.0], [[0.01, 0.0], [0.0, 0.01]], [(1, 0, -0.25), (0, 1, 1)]),
        ("half-plane", [0.1, 0.0], ANISO, [(1, 1, 0)]),
    ],
)
def test_mass_against_monte_carlo(name, mean, cov, H):
    _agree(mean, cov, H, seed=sum(map(ord, name)))


def test_mass_edge_cases():
    assert mass([0, 0], np.eye(2), []) == (1.0, 0.0)
    # an empty cell: x > 1 and x < -1
    assert mass([0, 0], np.eye(2), [(1, 0, -1), (-1, 0, -1)])[0] == 0.0
    # a box of half-width 1: (2 Phi(1) - 1)^2
    p, b = mass([0, 0], np.eye(2), [(1, 0, 1), (-1, 0, 1), (0, 1, 1), (0, -1, 1)])
    assert abs(p - (1 - 2 * _q(1.0)) ** 2) <= b + 1e-16
    # redundant half-planes change nothing
    p2, _ = mass([0, 0], np.eye(2), [(1, 0, 1), (-1, 0, 1), (0, 1, 1), (0, -1, 1), (1, 1, 5), (2, 0, 2)])
    assert p2 == pytest.approx(p, abs=1e-14)


def test_gradient_is_the_derivative_of_the_mass():
    H = [(np.cos(t), np.sin(t), 1.0 + 0.3 * np.sin(3 * t)) for t in np.linspace(0, 2 * pi, 6)[:-1]]
    for m in ([0.1, 0.2], [-0.3, 0.0], [0.4, -0.4]):
        g = gradient(m, ANISO, H)
        eps = 1e-5
        fd = [(mass(np.add(m, e), ANISO, H)[0] - mass(np.subtract(m, e), ANISO, H)[0]) / (2 * eps)
              for e in ([eps, 0], [0, eps])]
        assert g == pytest.approx(fd, rel=1e-5, abs=1e-9)


def test_maximise_beats_the_deepest_point_for_an_anisotropic_covariance():
    # a long triangle; the covariance is long across it: the Euclidean incentre is not the optimum
    H = [(0, 1, 0), (-0.2, -1, 2), (1, 0, 0.5)]
    cov = [[0.05, 0.0], [0.0, 0.4]]
    start = np.array([1.5, 0.5])
    x = maximise(start, cov, H)
    p0, p1 = mass(start, cov, H)[0], mass(x, cov, H)[0]
    assert p1 > p0 + 1e-3
    g = gradient(x, cov, H)
    assert np.hypot(*g) < 1e-3 * max(1.0, np.hypot(*gradient(start, cov, H)))
    # with a box, the optimum stays inside it
    y = maximise(start, cov, H, box=(-1, 0, 2.0, 1.0))
    assert -1 <= y[0] <= 2.0 and 0 <= y[1] <= 1.0
