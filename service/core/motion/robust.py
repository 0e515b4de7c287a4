"""Uncertain placements: the success probability of one single-point step, and robust ``to``.

A step moves point m to ``to`` while the others stand still; it does what it says when m lands in
the planned cell, the open convex polygon of the lines through pairs of the other points with the
signs of the planned stratum (:func:`cell_halfplanes`). The placement lands at ``to + e`` with
e ~ N(0, Sigma_a) (the actuation), so with the other points where they are seen the probability is
the Gaussian mass of the polygon, computed with a stated error bound
(:func:`~service.core.motion.success.mass`).

When the points are seen with noise (``factors``: per point L_i with Sigma_i = L_i L_i^T), the
lines of the cell are uncertain too. To first order, the line through p_u and p_v moves along its
unit normal nu by (1 - lambda) nu . e_u + lambda nu . e_v at the point of it nearest ``to``
(lambda: where that point lies along p_u -> p_v), a variance
s^2 = (1 - lambda)^2 nu^T Sigma_u nu + lambda^2 nu^T Sigma_v nu. That is folded into the
placement as an isotropic covariance s_bar^2 I, s_bar^2 the average of the lines' s^2 weighted by
how likely each line is to be the one crossed (exp(-d^2 / 2 var), d the distance of ``to`` to it):
a first-order convolution approximation (the error bound covers the polygon mass under that
model, not the approximation; the closed-loop benchmark measures the real outcome). The moved
point's own perception noise does not enter: it is placed at absolute coordinates.

:func:`robust_point` chooses ``to`` in a cell: the deepest point in the whitened metric of the
effective covariance (the largest inscribed ellipse of that shape: a small linear programme),
then a Newton ascent of the exact mass (:func:`~service.core.motion.success.maximise`), snapped to a short
dyadic coordinate only as far as it stays within 1e-3 standard deviations, and checked exactly by
the caller.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations
from math import floor, log2, sqrt

import numpy as np

from .movecells import coefficients, heights, incident
from .success import METHOD, Cell, mass, maximise, whiten

__all__ = ["Uncertainty", "cell_halfplanes", "effective_cov", "effective_cell", "step_success", "robust_point", "METHOD"]

_SNAP = 2.0 ** -np.arange(3, 52, dtype=np.float64)


@dataclass(frozen=True)
class Uncertainty:
    """``actuation`` (2, 2) covariance of a placement (or None: exact); ``factors`` (n, 2, 2)
    perception noise factors L_i (or None: the points are seen exactly)."""

    actuation: np.ndarray | None = None
    factors: np.ndarray | None = None

    @property
    def any(self) -> bool:
        return self.actuation is not None or (self.factors is not None and bool(np.any(self.factors)))

    @property
    def method(self) -> str:
        if not self.any:
            return "deterministic"
        if self.factors is not None and np.any(self.factors):
            return METHOD + " + first-order perception noise"
        return METHOD


def cell_halfplanes(X, m: int, want) -> np.ndarray:
    """(k, 3) rows (a, b, c): the cell of point m (the others fixed in ``X``) with signs ``want``
    (+1/-1 per :func:`~service.core.motion.movecells.incident` triple) is {a x + b y + c > 0 for all}."""
    _, _, A, B, C = coefficients(np.asarray(X, dtype=np.float64), m)
    s = np.asarray(want, dtype=np.float64)
    return np.stack([s * A, s * B, s * C], axis=1)


def _line_variances(X, m: int, H: np.ndarray, y, S: np.ndarray):
    """(nu, d, s2): unit normals, signed distances of ``y`` and the first-order variances of the
    offsets of the lines of m's cell at the point nearest ``y`` (S: (n, 2, 2) covariances)."""
    inc = incident(len(X), m)
    us = np.array([u for _, u, _ in inc])
    vs = np.array([v for _, _, v in inc])
    nrm = np.hypot(H[:, 0], H[:, 1])
    nu = H[:, :2] / nrm[:, None]
    y = np.asarray(y, dtype=np.float64)
    d = (H[:, :2] @ y + H[:, 2]) / nrm
    Pu, Pv = X[us], X[vs]
    seg = Pv - Pu
    lam = ((y - Pu) * seg).sum(axis=1) / (seg * seg).sum(axis=1)
    nSu = np.einsum("ki,kij,kj->k", nu, S[us], nu)
    nSv = np.einsum("ki,kij,kj->k", nu, S[vs], nu)
    return nu, d, (1 - lam) ** 2 * nSu + lam**2 * nSv


def effective_cov(X, m: int, H: np.ndarray, y, unc: Uncertainty) -> np.ndarray | None:
    """One covariance for placing m near ``y`` under ``unc`` (None when exact): the actuation
    plus, with noise, the lines' first-order variances averaged (weighted by how likely each
    line is to be crossed) as an isotropic term. What robust placement optimises."""
    act = None if unc.actuation is None else np.asarray(unc.actuation, dtype=np.float64)
    F = unc.factors
    if F is None or not np.any(F):
        return act
    X = np.asarray(X, dtype=np.float64)
    nu, d, s2 = _line_variances(X, m, H, y, F @ np.swapaxes(F, 1, 2))
    var = s2 + (0.0 if act is None else np.einsum("ki,ij,kj->k", nu, act, nu))
    with np.errstate(divide="ignore", invalid="ignore"):
        logw = np.where(var > 0, -0.5 * d * d / var, -np.inf)
    if not np.isfinite(logw).any():
        return act
    w = np.exp(logw - logw.max())
    sbar2 = float((w * s2).sum() / w.sum())
    if sbar2 <= 0:
        return act
    extra = sbar2 * np.eye(2)
    return extra if act is None else act + extra


def effective_cell(X, m: int, H: np.ndarray, y, unc: Uncertainty):
    """(covariance, half-planes) whose Gaussian mass is the success probability of placing m at
    ``y`` (None, H when exact). With noise, each line's offset is uncertain to first order
    (variance s_i^2 at the point nearest y): the line is moved so that its own half-plane has the
    probability Phi(d_i / sqrt(nu_i^T Sigma_a nu_i + s_i^2)) under the base covariance (the
    actuation, or the lines' average variance when there is none). Every line's marginal is
    kept to first order; their correlations through shared points are not."""
    act = None if unc.actuation is None else np.asarray(unc.actuation, dtype=np.float64)
    F = unc.factors
    if F is None or not np.any(F):
        return act, H
    X = np.asarray(X, dtype=np.float64)
    base = effective_cov(X, m, H, y, unc) if act is None else act
    if base is None:
        return None, H
    nu, d, s2 = _line_variances(X, m, H, y, F @ np.swapaxes(F, 1, 2))
    b = np.einsum("ki,ij,kj->k", nu, base, nu)
    v = s2 + (0.0 if act is None else np.einsum("ki,ij,kj->k", nu, act, nu))
    f = np.sqrt(b / np.maximum(v, 1e-300))
    y = np.asarray(y, dtype=np.float64)
    c = d * f - nu @ y
    return base, np.concatenate([nu, c[:, None]], axis=1)


def step_success(X_after, m: int, unc: Uncertainty) -> tuple[float, float]:
    """(p, bound): the probability that placing m at ``X_after[m]`` lands in the cell it is in
    (the others as in ``X_after``), under ``unc``; (1, 0) when nothing is uncertain."""
    X = np.asarray(X_after, dtype=np.float64)
    if not unc.any:
        return 1.0, 0.0
    from ..geometry.orientation import orientation_signs

    s = orientation_signs(X)
    want = [int(s[q]) for q, _, _ in incident(len(X), m)]
    cov, Hm = effective_cell(X, m, cell_halfplanes(X, m, want), X[m], unc)
    if cov is None:
        return 1.0, 0.0
    return mass(X[m], cov, Hm)


def deepest(H: np.ndarray, L: np.ndarray, origin) -> tuple[np.ndarray, float] | None:
    """(centre, radius) of the largest disc inside {a x + b y + c > 0} (bounded) in the metric
    whitened by L: a linear programme in (w, r), solved over the vertices (triples of bounding
    lines); None when the region is empty."""
    cell = Cell(H, L, origin)
    nu, c = cell.nu, cell.c
    k = len(c)
    if k < 3:
        return None
    T = np.array(list(combinations(range(k), 3)))
    M = np.concatenate([nu[T], -np.ones((len(T), 3, 1))], axis=2)  # nu . w - rho = -c
    det = np.linalg.det(M)
    ok = np.abs(det) > 1e-12
    if not ok.any():
        return None
    sol = np.linalg.solve(M[ok], -c[T[ok]][..., None])[..., 0]
    w, rho = sol[:, :2], sol[:, 2]
    slack = w @ nu.T + c[None, :] - rho[:, None]
    feas = (slack >= -1e-9 * (1 + np.abs(c).max())).all(axis=1) & (rho > 0)
    if not feas.any():
        return None
    best = np.argmax(np.where(feas, rho, -np.inf))
    return cell.origin + L @ w[best], float(rho[best])


def with_box(H: np.ndarray, box) -> np.ndarray:
    """The half-planes H and those of the box (x0, y0, x1, y1)."""
    x0, y0, x1, y1 = box
    return np.concatenate([H, [[1.0, 0.0, -x0], [-1.0, 0.0, x1], [0.0, 1.0, -y0], [0.0, -1.0, y1]]])


def probe_cov(unc: Uncertainty) -> np.ndarray:
    """A covariance of the shape a placement under ``unc`` has, before its cell is known: the
    actuation plus the points' mean noise variance (isotropic), or the identity."""
    out = np.zeros((2, 2)) if unc.actuation is None else np.asarray(unc.actuation, dtype=np.float64)
    if unc.factors is not None and np.any(unc.factors):
        out = out + float(np.mean((unc.factors**2).sum(axis=(1, 2)))) / 2.0 * np.eye(2)
    return out if out[0, 0] > 0 else np.eye(2)


def robust_point(X, m: int, want, box, unc: Uncertainty, required: float, scale: float, check, start=None):
    """(y, (p, bound)): a position for m in its cell with signs ``want`` (inside ``box``)
    maximising the success probability p under ``unc``, keeping every incident height >=
    required * scale, exactly checked by ``check(y)``; or None (no such cell, or the optimum
    breaks the clearance). ``start``: the cell's deepest point for :func:`probe_cov`, if known."""
    X = np.asarray(X, dtype=np.float64)
    H = cell_halfplanes(X, m, want)
    x0, y0, x1, y1 = box
    Hb = with_box(H, box)
    probe = probe_cov(unc)
    Lp = whiten(probe)
    given = start is not None
    if start is None:
        found = deepest(Hb, Lp, X[m])
        if found is None:
            return None
        start = found[0]
    cov = effective_cov(X, m, H, start, unc)
    if cov is None:
        y, cell = start, None
    else:
        L = whiten(cov)
        if not given and not np.allclose(L, Lp, rtol=1e-2, atol=0.0):
            # the deepest point in the metric of the placement's own covariance (a search gives
            # the one of probe_cov, close to it: the ascent below starts from either)
            found = deepest(Hb, L, start)
            if found is None:
                return None
            start = found[0]
        cell = Cell(H, L, start)
        y = maximise(start, cov, H, box, cell=cell)
    U, V, A, B, C = coefficients(X, m)
    s = np.asarray(want, dtype=np.float64)
    sd = sqrt(float(np.linalg.eigvalsh(cov).min())) if cov is not None else 1e-9 * scale
    steps = (2.0 ** floor(log2(scale))) * _SNAP
    snapped = np.round(y[None, :] / steps[:, None]) * steps[:, None]
    close = np.hypot(*(snapped - y).T) <= 1e-3 * sd
    cand = np.concatenate([snapped[close], y[None]])
    D, h = heights(cand, U, V, A, B, C)
    good = (D * s > 0).all(axis=1) & (h.min(axis=1) >= required * scale)
    good &= (cand[:, 0] >= x0) & (cand[:, 0] <= x1) & (cand[:, 1] >= y0) & (cand[:, 1] <= y1)
    for j in np.nonzero(good)[0].tolist()[:3]:
        if check(cand[j]):
            z = cand[j]
            if cov is None:
                return z, (1.0, 0.0)
            if unc.factors is not None and np.any(unc.factors):
                c2, H2 = effective_cell(X, m, H, z, unc)
                return z, mass(z, c2, H2)
            return z, mass(z, cov, H, cell=cell)
    return None
