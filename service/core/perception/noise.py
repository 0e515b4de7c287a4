"""Perception noise: the probability of every stratum and state under Gaussian point noise.

Each point p_i of a configuration is observed with independent Gaussian noise of covariance
Sigma_i (in the table plane's coordinates): one standard deviation for all points
(Sigma_i = s^2 I), one per point, or a 2x2 covariance per point. The probability of a stratum is
the probability that the true configuration lies in it. It is estimated by plain Monte-Carlo:
``samples`` configurations drawn with ``numpy.random.default_rng(seed)`` (reproducible), each
classified *exactly* (exact orientation signs of the sampled floats, vectorised). A sample with an
exactly zero sign (possible only when some points are noise-free) counts as on a wall.

Every estimated probability p_hat of N samples is within ``interval = 1.96 * 0.5 / sqrt(N)`` of the
true probability with probability at least 95 % (the normal approximation with the worst-case
variance 1/4, valid for every entry at once, not only the largest). When every point is noise
free, the answer is the configuration's own stratum with probability 1 (``method="exact"``).

>>> factors = noise_factors(0.5, 3)
>>> factors[0].tolist()
[[0.5, 0.0], [0.0, 0.5]]
>>> noise_factors([[[4.0, 0.0], [0.0, 1.0]]] * 3, 3)[1].tolist()
[[2.0, 0.0], [0.0, 1.0]]
>>> round(interval(10_000), 4)
0.0098
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InvalidInput
from ..geometry.orientation import CCW_ERRBOUND_A, orientation_signs
from ..geometry.signs import encode_many, triples

__all__ = ["noise_factors", "sample", "interval", "Estimate", "estimate", "Z95"]

_TINY = 2.0**-400  # below this, products may have underflowed (as in .orientation)
#: the two-sided 95 % quantile of the standard normal distribution
Z95 = 1.959963984540054


def interval(samples: int) -> float:
    """Half-width at 95 % of any probability estimated from ``samples`` samples (worst case)."""
    return Z95 * 0.5 / float(np.sqrt(samples))


def _finite(x: np.ndarray, what: str) -> None:
    if not np.isfinite(x).all():
        raise InvalidInput(f"{what} must be finite numbers")


def noise_factors(sigma, n: int) -> np.ndarray:
    """(n, 2, 2) lower-triangular L_i with L_i L_i^T = Sigma_i, from the three accepted forms.

    ``sigma``: a number s >= 0 (every point), a list of n numbers (one per point), or a list of n
    symmetric positive semi-definite 2x2 covariances [[a, b], [b, d]].
    """
    try:
        s = np.asarray(sigma, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInput(
            "noise.sigma is a number, a list of one number per point, or a list of one 2x2 covariance per point"
        ) from None
    out = np.zeros((n, 2, 2))
    if s.ndim == 0:
        _finite(s, "noise.sigma")
        if s < 0:
            raise InvalidInput(f"noise.sigma must be >= 0 (a standard deviation); got {float(s)}")
        out[:, 0, 0] = out[:, 1, 1] = float(s)
        return out
    if s.shape[0] != n:
        raise InvalidInput(f"noise.sigma has {s.shape[0]} entries; the configuration has {n} points")
    if s.ndim == 1:
        _finite(s, "noise.sigma")
        bad = np.nonzero(s < 0)[0]
        if bad.size:
            raise InvalidInput(
                f"noise.sigma must be >= 0 (standard deviations); p{int(bad[0]) + 1} has {float(s[bad[0]])}"
            )
        out[:, 0, 0] = out[:, 1, 1] = s
        return out
    if s.shape[1:] != (2, 2):
        raise InvalidInput(f"a covariance per point is a 2x2 matrix [[a, b], [b, d]]; got shape {list(s.shape[1:])}")
    _finite(s, "noise.sigma")
    for i, c in enumerate(s):
        a, b, b2, d = c[0, 0], c[0, 1], c[1, 0], c[1, 1]
        scale = max(abs(a), abs(d), abs(b), abs(b2))
        if abs(b - b2) > 1e-12 * scale:
            raise InvalidInput(f"the covariance of p{i + 1} must be symmetric; got {c.tolist()}")
        tol = 1e-12 * scale
        if a < -tol or d < -tol or a * d - b * b < -tol * scale:
            raise InvalidInput(
                f"the covariance of p{i + 1} must be positive semi-definite (a >= 0, d >= 0, ad - b^2 >= 0); got {c.tolist()}"
            )
        a, d = max(a, 0.0), max(d, 0.0)
        if a > 0:
            l00 = np.sqrt(a)
            l10 = b / l00
            out[i] = [[l00, 0.0], [l10, np.sqrt(max(d - l10 * l10, 0.0))]]
        else:
            out[i] = [[0.0, 0.0], [0.0, np.sqrt(d)]]
    return out


def sample(points: np.ndarray, factors: np.ndarray, samples: int, seed: int) -> np.ndarray:
    """(samples, n, 2) configurations: p_i + L_i z_i with z_i standard normal, reproducibly.

    The same draws as :func:`estimate` uses (it keeps them coordinate-major, (2, n, samples)).
    """
    x, y = _draw(np.asarray(points, dtype=np.float64), factors, samples, seed)
    return np.stack([x.T, y.T], axis=-1)


def _draw(p: np.ndarray, factors: np.ndarray, samples: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(x, y), each (n, samples): the sampled coordinates."""
    z = np.random.default_rng(seed).standard_normal((2, p.shape[0], samples))
    x = z[0] * factors[:, 0, 0][:, None]
    x += p[:, 0][:, None]
    y = z[1] * factors[:, 1, 1][:, None]
    if np.any(factors[:, 1, 0]):
        y += z[0] * factors[:, 1, 0][:, None]
    y += p[:, 1][:, None]
    return x, y


def _codes(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(codes, wall) of the sampled configurations: exact signs, encoded as bit codes.

    One pass per triple over contiguous (samples,) rows: the float determinant is kept where
    Shewchuk's bound proves its sign (as in :mod:`.orientation`); every other triple is recomputed
    by :func:`~.orientation.orientation_signs`, exactly.
    """
    n, b = x.shape
    tri = triples(n)
    t = len(tri)
    dx = {(i, k): x[i] - x[k] for k in range(n) for i in range(k)}
    dy = {(i, k): y[i] - y[k] for k in range(n) for i in range(k)}
    codes = np.zeros(b, dtype=np.int64)
    wall = np.zeros(b, dtype=bool)
    for pos, (i, j, k) in enumerate(tri):
        left = dx[i, k] * dy[j, k]
        right = dy[i, k] * dx[j, k]
        det = left - right
        bound = np.abs(left)
        bound += np.abs(right)
        unsure = ~(np.abs(det) > CCW_ERRBOUND_A * bound) | ~(bound > _TINY) | ~np.isfinite(bound)
        neg = det < 0
        if unsure.any():
            at = np.nonzero(unsure)[0]
            pts = np.stack([np.stack([x[v, at], y[v, at]], axis=-1) for v in (i, j, k)], axis=1)
            exact = orientation_signs(pts)[:, 0]
            neg[at] = exact < 0
            wall[at] |= exact == 0
        codes |= neg.astype(np.int64) << (t - 1 - pos)
    return codes, wall


@dataclass(frozen=True)
class Estimate:
    """Monte-Carlo (or exact) probabilities of strata and states.

    - ``index`` (K,) stratum indices and ``p`` (K,) their probabilities, highest first (ties by
      index); ``wall``: the probability of a sample with a zero sign;
    - ``states``: kind -> (label codes (L,), probabilities (L,)), highest first;
    - ``method`` "exact" or "sampled", ``samples``, ``interval`` (0 when exact).
    """

    index: np.ndarray
    p: np.ndarray
    wall: float
    states: dict[str, tuple[np.ndarray, np.ndarray]]
    method: str
    samples: int
    interval: float


def _ranked(keys: np.ndarray, weights: np.ndarray, total: int) -> tuple[np.ndarray, np.ndarray]:
    order = np.lexsort((keys, -weights))
    return keys[order], weights[order] / total


def estimate(points, factors: np.ndarray, samples: int, seed: int, strat) -> Estimate:
    """Probabilities of the strata and states of ``strat`` (a Stratification of n points)."""
    p = np.asarray(points, dtype=np.float64)
    labels = {kind: np.asarray(v, dtype=np.int64) for kind, v in strat.states.items()}
    codes_all = np.asarray(strat.codes, dtype=np.int64)
    if not np.any(factors):
        s = orientation_signs(p)[None]
        wall = (s == 0).any(axis=1)
        codes = encode_many(s[~wall])
        samples_used, method, half = 1, "exact", 0.0
    else:
        codes, wall = _codes(*_draw(p, factors, samples, seed))
        codes = codes[~wall]
        samples_used, method, half = samples, "sampled", interval(samples)
    i = np.minimum(np.searchsorted(codes_all, codes), codes_all.size - 1)
    if codes.size and not (codes_all[i] == codes).all():
        raise InvalidInput(f"a sampled sign vector is missing from the n={strat.n} stratification")
    uniq, counts = np.unique(i, return_counts=True)
    index, prob = _ranked(uniq, counts.astype(np.float64), samples_used)
    states = {}
    for kind, lab in labels.items():
        per = lab[uniq]
        lu, inv = np.unique(per, return_inverse=True)
        w = np.bincount(inv, weights=counts.astype(np.float64), minlength=lu.size)
        states[kind] = _ranked(lu, w, samples_used)
    return Estimate(index, prob, float(wall.sum()) / samples_used, states, method, samples_used, half)
