"""Success probabilities of a placement: a Gaussian's mass over a convex polygon, with its error.

A point placed at ``to`` lands at ``to + e`` with e ~ N(0, Sigma). While the other points stand
still, the cell it must land in is a convex polygon, the intersection of open half-planes
a x + b y + c > 0 (the lines through pairs of the other points), possibly unbounded. Its mass is
computed, not sampled:

1. *whiten*: with Sigma = L L^T, w = L^-1 (x - mean) is standard normal, and each half-plane
   stays a half-plane nu . w + h > 0 (nu a unit inward normal, h the signed distance of the mean);
2. each edge of the polygon is the part of one line that the others leave (an interval of its
   parameter t along u, the direction with the interior on its left, possibly infinite);
3. *triangulate from the mean*: the signed mass of the sector (mean, edge) is
   sgn(h) [(psi_2 - psi_1) / 2 pi - (T(|h|, t_2/|h|) - T(|h|, t_1/|h|))] with psi = atan(t / |h|)
   and T Owen's T function; the angles add up to 1 when the mean is inside and to 0 otherwise
   (the arc at infinity of an unbounded cell closes the contour), so
   ``mass = [mean inside] - sum over edges of sgn(h) (T(|h|, t_2/|h|) - T(|h|, t_1/|h|))``:
   the failure probability of an inside mean is a sum of positive terms, without cancellation.

Owen's T for 0 <= a <= 1 is its series T(h, a) = (atan a - sum_j (-1)^j a^(2j+1)/(2j+1) R_j)/2 pi,
R_j = P(Poisson(h^2/2) > j) (Owen 1956): the terms alternate and shrink, so stopping after J terms
errs by at most the first omitted one (Leibniz), and R_j is summed from the Poisson masses, whose
neglected tail is bounded by a geometric series. For a > 1 the identity
T(h, a) = (Phi(h) Q(ah) + Phi(ah) Q(h))/2 - T(ah, 1/a) brings it back; for h >= 9, T <= atan(a)
e^(-h^2/2) / 2 pi < 4e-19 is returned as 0 with that bound. The stated ``bound`` adds these
truncation bounds (proven) and an a-priori allowance for floating-point rounding (64 ulp of every
summed magnitude, and the polygon's float geometry): it bounds |p - mass| for the polygon and
covariance as given.

The gradient of the mass with respect to the mean is a boundary integral, in closed form:
grad = sum over edges of nu phi(h) (Phi(t_2) - Phi(t_1)) (whitened); :func:`maximise` climbs it
(the mass is log-concave in the mean, by Prekopa's theorem, so a local maximum is the maximum).

>>> p, bound = mass([0.0, 0.0], [[1.0, 0.0], [0.0, 1.0]], [(1.0, 0.0, 0.0)])   # x > 0
>>> round(p, 15), bound < 1e-14
(0.5, True)
>>> p, _ = mass([0.0, 0.0], [[1.0, 0.0], [0.0, 1.0]], [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0)])  # a quadrant
>>> round(p, 15)
0.25
"""

from __future__ import annotations

from math import erfc, lgamma, log, pi, sqrt

import numpy as np

__all__ = ["owens_t", "mass", "gradient", "whiten", "maximise", "METHOD"]

#: how the probabilities are computed (the ``method`` of an answer)
METHOD = "exact-polygon (Owen's T series, truncation bounded)"

_EPS = float(np.finfo(np.float64).eps)
_H_CUT = 9.0  # T(h, a) <= e^(-h^2/2) / 8 < 4e-19 beyond
_LGAMMA = np.array([lgamma(i + 1.0) for i in range(400)])
_INV_SQRT_2PI = 1.0 / sqrt(2.0 * pi)


def _phi_upper(x: np.ndarray) -> np.ndarray:
    """Q(x) = P(N(0, 1) > x), elementwise (erfc: no cancellation in either tail)."""
    return np.array([0.5 * erfc(v / sqrt(2.0)) for v in np.ravel(x).tolist()]).reshape(np.shape(x))


def _series(h: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(T(h, a), bound) for 0 < h < _H_CUT and 0 <= a <= 1 (arrays of one shape, 1-D)."""
    q = 0.5 * h * h
    qmax = float(q.max())
    J = int(min(390, np.ceil(qmax + 12.0 * sqrt(qmax) + 30.0)))
    j = np.arange(J + 2, dtype=np.float64)[:, None]
    logp = -q[None, :] + j * np.log(q)[None, :] - _LGAMMA[: J + 2, None]
    p = np.exp(logp)  # Poisson masses P(N = j), j = 0..J+1
    # P(N > J + 1) <= p_{J+1} * r / (1 - r), r = q / (J + 2) < 1 (a geometric majorant)
    r = q / (J + 2.0)
    beyond = p[-1] * r / (1.0 - r)
    tails = np.cumsum(p[::-1], axis=0)[::-1]  # tails[j] = sum_{i >= j} p_i (without beyond)
    R = tails[1:] + beyond  # R[j] = P(N > j), j = 0..J; overestimates by at most `beyond`
    k = j[: J + 1]
    coef = np.power(a[None, :], 2.0 * k + 1.0) / (2.0 * k + 1.0)
    sgn = np.where(k % 2 == 0, 1.0, -1.0)
    terms = sgn * coef * R[: J + 1]
    total = terms[:J].sum(axis=0)  # j = 0..J-1 summed; terms[J] is the first omitted one
    at = np.arctan(a)
    val = (at - total) / (2.0 * pi)
    trunc = np.abs(terms[J])  # Leibniz: |rest| <= first omitted term
    # R overestimated by `beyond` in every term: sum_j coef_j * beyond <= beyond * (J + 1)
    bound = (trunc + beyond * (J + 1) + 64.0 * _EPS * (at + np.abs(terms).sum(axis=0))) / (2.0 * pi)
    return val, bound


def owens_t(h, a) -> tuple[np.ndarray, np.ndarray]:
    """(T(h, a), bound) elementwise: Owen's T function T(h, a) = 1/(2 pi) integral_0^a
    exp(-h^2 (1 + x^2) / 2) / (1 + x^2) dx for any real h and any a (+-inf too)."""
    h = np.abs(np.asarray(h, dtype=np.float64))
    a = np.asarray(a, dtype=np.float64)
    h, a = np.broadcast_arrays(h, a)
    shape = h.shape
    h, a = h.ravel().copy(), a.ravel().copy()
    s = np.sign(a)
    a = np.abs(a)
    val = np.zeros_like(h)
    bnd = np.zeros_like(h)
    zero = h == 0
    val[zero] = np.arctan(a[zero]) / (2.0 * pi)
    bnd[zero] = 2.0 * _EPS
    big = ~zero & (h >= _H_CUT)  # T(h, a) <= atan(a) e^(-h^2/2) / 2 pi
    bnd[big] = np.arctan(a[big]) * np.exp(-0.5 * h[big] ** 2) / (2.0 * pi)
    small = ~zero & ~big & (a <= 1.0)
    large = ~zero & ~big & (a > 1.0)
    hl, al = h[large], a[large]
    ah = hl * al  # may be inf for a = inf
    go = ah < _H_CUT
    # one series call for both: T(h, a) for a <= 1, and T(ah, 1/a) for a > 1
    sh = np.concatenate([h[small], ah[go]])
    sa = np.concatenate([a[small], 1.0 / al[go]])
    sv, sb = _series(sh, sa) if sh.size else (sh, sh)
    ns = int(small.sum())
    val[small], bnd[small] = sv[:ns], sb[:ns]
    if large.any():
        qh, qah = _phi_upper(hl), _phi_upper(ah)
        base = 0.5 * ((1.0 - qh) * qah + (1.0 - qah) * qh)
        inner = np.zeros_like(hl)
        ib = np.zeros_like(hl)
        inner[go], ib[go] = sv[ns:], sb[ns:]
        far = ~go  # T(ah, 1/a) <= atan(1/a) e^(-(ah)^2/2) / 2 pi
        ib[far] = np.arctan(1.0 / al[far]) * np.exp(-0.5 * np.minimum(ah[far], 1e154) ** 2) / (2.0 * pi)
        val[large] = base - inner
        bnd[large] = ib + 64.0 * _EPS * (base + inner)
    return (s * val).reshape(shape), bnd.reshape(shape)


def whiten(cov) -> np.ndarray:
    """L (lower triangular) with L L^T = cov; cov must be symmetric positive definite."""
    c = np.asarray(cov, dtype=np.float64)
    if c.shape != (2, 2) or not np.isfinite(c).all():
        raise ValueError("a covariance is a finite 2x2 matrix")
    a, b, d = c[0, 0], 0.5 * (c[0, 1] + c[1, 0]), c[1, 1]
    if not (a > 0 and a * d - b * b > 0):
        raise ValueError("the covariance must be positive definite")
    l00 = sqrt(a)
    l10 = b / l00
    return np.array([[l00, 0.0], [l10, sqrt(d - l10 * l10)]])


class Cell:
    """The convex cell {a x + b y + c > 0 for each row of ``halfplanes``} in the coordinates
    whitened by L around ``origin`` (w = L^-1 (x - origin)), its bounding edges found once: for
    each line that bounds the cell, its unit inward normal nu, offset c (nu . w + c > 0) and the
    interval [t1, t2] of the edge along u (the direction with the inside on its left), measured
    from the foot of the origin (+-inf for rays)."""

    def __init__(self, halfplanes, L: np.ndarray, origin=(0.0, 0.0)):
        H = np.asarray(halfplanes, dtype=np.float64).reshape(-1, 3)
        self.L = L
        self.origin = np.asarray(origin, dtype=np.float64)
        self.Linv = np.array([[1.0 / L[0, 0], 0.0], [-L[1, 0] / (L[0, 0] * L[1, 1]), 1.0 / L[1, 1]]])
        n = H[:, :2] @ L  # (a, b) . (L w + o) + c = (L^T (a, b)) . w + (a, b) . o + c
        norm = np.hypot(n[:, 0], n[:, 1])
        nu = n / norm[:, None]
        c = (H[:, :2] @ self.origin + H[:, 2]) / norm
        self.nu_all, self.c_all = nu, c
        k = len(c)
        if k == 0:
            self.nu, self.c, self.u = nu, c, nu
            self.t1 = self.t2 = c
            return
        u = np.stack([nu[:, 1], -nu[:, 0]], axis=1)
        foot = -c[:, None] * nu  # the point of line i nearest the origin
        # line i at foot_i + t u_i; half-plane j needs t (nu_j . u_i) > -(nu_j . foot_i + c_j)
        du = nu @ u.T  # [j, i]
        rhs = -(nu @ foot.T + c[:, None])  # [j, i]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = rhs / du
        lo = np.where(du > 0, t, -np.inf)
        hi = np.where(du < 0, t, np.inf)
        never = (du == 0) & (rhs >= 0)  # parallel and on the wrong side: no edge
        # the same half-plane twice (the same line, the same side): the first one keeps the edge
        same = (du == 0) & (rhs == 0) & ((nu @ nu.T) > 0)
        idx = np.arange(k)
        never &= ~(same & (idx[:, None] > idx[None, :]))
        lo[idx, idx] = -np.inf
        hi[idx, idx] = np.inf
        never[idx, idx] = False
        t1, t2 = lo.max(axis=0), hi.min(axis=0)
        keep = (t1 < t2) & ~never.any(axis=0)
        self.nu, self.c, self.u, self.t1, self.t2 = nu[keep], c[keep], u[keep], t1[keep], t2[keep]

    def whiten(self, x) -> np.ndarray:
        return self.Linv @ (np.asarray(x, dtype=np.float64) - self.origin)

    def at(self, w) -> tuple:
        """(h, nu, s1, s2, inside) seen from the whitened point w: h the signed distances of w to
        the bounding lines (> 0 inside), s1 <= s2 the edge's ends from the foot of w."""
        h = self.nu @ w + self.c
        tu = self.u @ w
        inside = bool((self.nu_all @ w + self.c_all > 0).all())
        return h, self.nu, self.t1 - tu, self.t2 - tu, inside


def _edges(mean, L, halfplanes):
    """The edges of the cell seen from ``mean`` (whitened by L around it): see :meth:`Cell.at`."""
    return Cell(halfplanes, L, mean).at(np.zeros(2))


def _boundary_fraction(nu: np.ndarray) -> float:
    """The fraction of directions d around a point on the lines with normals ``nu`` (k, 2) that
    enter every half-plane nu . d > 0: the interior angle over 2 pi (a cone through the point)."""
    rays = np.concatenate([np.stack([nu[:, 1], -nu[:, 0]], axis=1), np.stack([-nu[:, 1], nu[:, 0]], axis=1)])
    ok = rays[((rays @ nu.T) >= -1e-12).all(axis=1)]
    if ok.shape[0] == 0:
        return 0.0
    ang = np.sort(np.arctan2(ok[:, 1], ok[:, 0]))
    gaps = np.diff(np.concatenate([ang, ang[:1] + 2 * pi]))
    # the cone is the circle minus its largest gap between boundary rays (or a single ray: 0)
    mid = ang + 0.5 * gaps
    inside = ((np.stack([np.cos(mid), np.sin(mid)], axis=1) @ nu.T) > 0).all(axis=1)
    return float(gaps[inside].sum() / (2 * pi))


def mass(mean, cov, halfplanes, cell: Cell | None = None) -> tuple[float, float]:
    """(p, bound): the mass of N(mean, cov) over {x : a x + b y + c > 0 for every (a, b, c)},
    with |p - true mass| <= bound (see the module docstring). An empty list is the whole plane.
    ``cell``: the same half-planes already whitened by ``cov`` (a :class:`Cell`), to reuse.

    A mean exactly on a line (h = 0) contributes a degenerate triangle (no mass) and the
    interior angle of the cell at the mean replaces [mean inside]."""
    if cell is None:
        cell = Cell(halfplanes, whiten(cov), mean)
    L = cell.L
    wm = cell.whiten(mean)
    h, nu, s1, s2, inside = cell.at(wm)
    if h.size == 0:
        return (1.0 if inside else 0.0), 0.0
    on = h == 0
    if on.any():
        hall = cell.nu_all @ wm + cell.c_all
        frac = 0.0 if (hall < 0).any() else _boundary_fraction(cell.nu_all[hall == 0])
        h, nu, s1, s2 = h[~on], nu[~on], s1[~on], s2[~on]
    else:
        frac = 1.0 if inside else 0.0
    if h.size == 0:
        return frac, 4.0 * _EPS
    ah = np.abs(h)
    T, B = owens_t(np.concatenate([ah, ah]), np.concatenate([s1 / ah, s2 / ah]))
    k = h.size
    sig = np.where(h > 0, 1.0, -1.0)
    dT = T[k:] - T[:k]
    p = frac - float((sig * dT).sum())
    # float geometry: each edge's offset (and the whitening) is known to ~64 ulp times the
    # whitening's condition number; moving an edge by delta changes the mass by at most its
    # boundary density times delta, and an end moved by delta' (1 + s^2: an intersection of
    # nearly parallel lines far away is less precise) by the density there times delta'
    kappa = 64.0 * _EPS * _cond(L) * (1.0 + float(np.hypot(*wm)))
    dens = _INV_SQRT_2PI * np.exp(-0.5 * ah * ah)
    ends = sum(_INV_SQRT_2PI * np.exp(-0.5 * np.minimum(s * s, 1e300)) * (1.0 + np.minimum(s * s, 1e300))
               for s in (s1, s2))
    geom = float((dens * (np.abs(_phi_upper(s1) - _phi_upper(s2)) * (1.0 + ah) + ends)).sum()) * kappa
    bound = float(B.sum()) + 64.0 * _EPS * float(np.abs(dT).sum() + 1.0) + geom
    return min(1.0, max(0.0, p)), bound


def _cond(L: np.ndarray) -> float:
    """The 2-norm condition number of a 2x2 matrix (closed form)."""
    a, b, c, d = L[0, 0], L[0, 1], L[1, 0], L[1, 1]
    f = a * a + b * b + c * c + d * d
    det = abs(a * d - b * c)
    disc = sqrt(max(f * f - 4.0 * det * det, 0.0))
    return sqrt((f + disc) / max(f - disc, 1e-300)) if det > 0 else float("inf")


def _grad_w(h, nu, s1, s2) -> np.ndarray:
    """d mass / d mean in whitened coordinates: sum of nu phi(h) (Phi(s2) - Phi(s1))."""
    w = _INV_SQRT_2PI * np.exp(-0.5 * h * h) * (_phi_upper(s1) - _phi_upper(s2))
    return (nu * w[:, None]).sum(axis=0)


def gradient(mean, cov, halfplanes) -> np.ndarray:
    """(2,) the gradient of :func:`mass` with respect to the mean (table coordinates)."""
    L = whiten(cov)
    h, nu, s1, s2, _ = _edges(mean, L, halfplanes)
    g = _grad_w(h, nu, s1, s2) if h.size else np.zeros(2)
    return np.linalg.solve(L.T, g)  # d/dm = L^-T d/dw


def _q_approx(x: np.ndarray) -> np.ndarray:
    """Q(x) = P(N(0, 1) > x) to about 1e-7 (Abramowitz & Stegun 7.1.26), vectorised: for the
    optimiser's directions only; the masses themselves use erfc."""
    z = np.abs(x) / sqrt(2.0)
    t = 1.0 / (1.0 + 0.3275911 * z)
    poly = t * (0.254829592 + t * (-0.284496736 + t * (1.421413741 + t * (-1.453152027 + t * 1.061405429))))
    half = 0.5 * poly * np.exp(-np.minimum(z * z, 1e300))
    return np.where(x >= 0, half, 1.0 - half)


def _grad_hess_w(h, nu, s1, s2) -> tuple[np.ndarray, np.ndarray]:
    """(gradient, Hessian) of the mass in the whitened mean: each edge's end moves along u as
    the foot of the mean does (ds/dmu = -u) and its offset h along nu (dh/dmu = nu). Phi to
    1e-7 (:func:`_q_approx`): the optimiser's direction, not a reported number."""
    dens = _INV_SQRT_2PI * np.exp(-0.5 * h * h)
    dphi = _q_approx(s1) - _q_approx(s2)
    e1 = _INV_SQRT_2PI * np.exp(-0.5 * np.minimum(s1 * s1, 1e300))
    e2 = _INV_SQRT_2PI * np.exp(-0.5 * np.minimum(s2 * s2, 1e300))
    w = dens * dphi
    g = np.array([(nu[:, 0] * w).sum(), (nu[:, 1] * w).sum()])
    a = -h * w
    b = -dens * (e2 - e1)
    n0, n1 = nu[:, 0], nu[:, 1]
    u0, u1 = n1, -n0
    h00 = (a * n0 * n0 + b * n0 * u0).sum()
    h11 = (a * n1 * n1 + b * n1 * u1).sum()
    h01 = 0.5 * ((a * n0 * n1 + b * n0 * u1).sum() + (a * n1 * n0 + b * n1 * u0).sum())
    return g, np.array([[h00, h01], [h01, h11]])


def maximise(start, cov, halfplanes, box=None, iterations: int = 16, cell: Cell | None = None) -> np.ndarray:
    """A maximiser of ``mass(., cov, halfplanes)`` over the mean, from ``start`` (inside the
    cell), staying in the cell and in ``box`` (x0, y0, x1, y1) when given.

    Newton's method on the exact gradient and Hessian in whitened coordinates (a gradient step
    where the Hessian is not negative definite), each step kept inside the feasible region and
    halved while it overshoots the maximum along its direction. The mass is log-concave in the
    mean, so the local maximum it converges to is the maximum over the convex feasible region."""
    x = np.asarray(start, dtype=np.float64).copy()
    if cell is None:
        cell = Cell(halfplanes, whiten(cov), x)
    if cell.c.size == 0:
        return x
    L = cell.L
    F = np.asarray(halfplanes, dtype=np.float64).reshape(-1, 3)
    if box is not None:
        x0, y0, x1, y1 = box
        F = np.concatenate([F, [[1.0, 0.0, -x0], [-1.0, 0.0, x1], [0.0, 1.0, -y0], [0.0, -1.0, y1]]])
    FA = F[:, :2] @ L  # feasibility along a whitened step dw: F . x + c + t FA . dw > 0
    w = cell.whiten(x)

    def at(v):
        h, nu, s1, s2, _ = cell.at(v)
        return _grad_hess_w(h, nu, s1, s2)

    g, Hs = at(w)
    for _ in range(iterations):
        g0, g1 = float(g[0]), float(g[1])
        gn = sqrt(g0 * g0 + g1 * g1)
        if not gn > 1e-14:
            break
        a, b, d = float(Hs[0, 0]), float(Hs[0, 1]), float(Hs[1, 1])
        det = a * d - b * b
        if a < 0 and det > 1e-24 * (a * a + d * d):  # negative definite: the Newton step
            dw = np.array([-(d * g0 - b * g1) / det, -(a * g1 - b * g0) / det])
        else:
            dw = g / gn
        if not (g @ dw > 0):
            dw = g / gn
        slack = F[:, :2] @ x + F[:, 2]
        # on the border of the feasible region (within 1e-6 standard deviations): climb along it
        active = slack < 1e-6 * np.hypot(FA[:, 0], FA[:, 1])
        if active.any():
            for i in np.nonzero(active)[0].tolist():
                if FA[i] @ dw < 0:
                    a = FA[i] / float(np.hypot(*FA[i]))
                    dw = g - (g @ a) * a  # the gradient projected on the border
            if (FA[active] @ dw < -1e-12 * float(np.hypot(*dw))).any() or not (g @ dw > 0):
                break  # a corner: every ascent leaves the region
            e = dw / float(np.hypot(*dw))
            curv = float(e @ Hs @ e)  # Newton along the border where it is concave, else 1 sd
            dw = e * (float(g @ e) / -curv if curv < 0 else 1.0)
        step = float(np.hypot(*dw))
        if step > 2.0:  # at most two standard deviations per iteration
            dw *= 2.0 / step
            step = 2.0
        rate = FA @ dw
        with np.errstate(divide="ignore"):
            lim = np.where(rate < 0, slack / -rate, np.inf)
        t = min(1.0, 0.9 * float(lim.min()))
        if not t > 0:
            break
        d0 = float(g @ dw)
        if d0 * t < 1e-11:  # the step would gain less than this much probability
            break
        for _ in range(30):
            v = w + t * dw
            g2, H2 = at(v)
            # along dw the mass rises then falls: accept unless it overshoots the top by more
            # than it climbed (the derivative there steeper downwards than it was upwards)
            if float(g2 @ dw) >= -d0:
                break
            t *= 0.5
        else:
            break
        x = x + t * (L @ dw)
        w, g, Hs = v, g2, H2
        if t * step < 1e-9:
            break
    return x
