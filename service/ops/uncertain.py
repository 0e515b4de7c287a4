"""Plans under uncertainty: the actuation and noise of a plan request, and its probabilities.

``actuation`` says where a placed point really lands (a Gaussian around ``to``), ``noise`` how
well the points are seen (as classify's). The step probabilities come from the core
(:mod:`service.core.motion.robust`: a polygon's Gaussian mass with a stated bound; the noise of the other
points to first order); ``p_start``, the probability that the observed start stratum is the true
one, is classify's Monte-Carlo estimate (:mod:`service.core.perception.noise`) of the observed stratum.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

from ..core.errors import InvalidInput
from ..core.geometry.orientation import orientation_signs
from ..core.geometry.signs import encode
from ..core.motion.plan import OBJECTIVES
from ..core.motion.robust import Uncertainty
from ..core.perception.noise import estimate

__all__ = ["UncertainOps", "actuation_covariance", "MODEL"]

#: how the answer's probabilities are to be read
MODEL = (
    "p_success of a step: the probability that the placed point lands in the planned cell (the lines "
    "through pairs of the other points) when it lands at to + N(0, actuation); with noise, the other points' "
    "uncertainty is folded in to first order (each line's offset variance at to, averaged over the lines "
    "likely to be crossed, added as an isotropic covariance): an approximation, while bound covers the "
    "polygon mass itself. The plan's p_success is the product over its steps, each from its planned start; "
    "p_start is the probability that the observed start stratum is the true one (classify's estimate)."
)


def actuation_covariance(actuation) -> np.ndarray | None:
    """The 2x2 covariance of ``{"sigma": s}`` or ``{"covariance": [[a, b], [b, d]]}`` (None for
    sigma 0: placed exactly), checked."""
    shape = 'actuation is {"sigma": s} (a standard deviation >= 0) or {"covariance": [[a, b], [b, d]]}'
    if not isinstance(actuation, Mapping) or len(actuation) != 1 or not set(actuation) <= {"sigma", "covariance"}:
        raise InvalidInput(shape + (f"; got keys {sorted(actuation)}" if isinstance(actuation, Mapping) else ""))
    if "sigma" in actuation:
        s = actuation["sigma"]
        if isinstance(s, bool) or not isinstance(s, (int, float, np.integer, np.floating)):
            raise InvalidInput(f"actuation.sigma must be a number (a standard deviation in table units); got {s!r}")
        if not np.isfinite(s):
            raise InvalidInput(f"actuation.sigma must be finite; got {s}")
        if s < 0:
            raise InvalidInput(f"actuation.sigma must be >= 0 (a standard deviation); got {s}")
        return None if s == 0 else float(s) ** 2 * np.eye(2)
    try:
        c = np.asarray(actuation["covariance"], dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInput("actuation.covariance is a 2x2 matrix [[a, b], [b, d]] of numbers") from None
    if c.shape != (2, 2):
        raise InvalidInput(f"actuation.covariance is a 2x2 matrix [[a, b], [b, d]]; got shape {list(c.shape)}")
    if not np.isfinite(c).all():
        raise InvalidInput("actuation.covariance must be finite numbers")
    a, b, b2, d = c[0, 0], c[0, 1], c[1, 0], c[1, 1]
    if abs(b - b2) > 1e-12 * max(abs(a), abs(d), abs(b), abs(b2)):
        raise InvalidInput(f"actuation.covariance must be symmetric (b = c in [[a, b], [c, d]]); got {c.tolist()}")
    if not (a > 0 and d > 0 and a * d - b * b > 0):
        raise InvalidInput(
            f"actuation.covariance must be positive definite (a > 0, d > 0, ad - b^2 > 0); got {c.tolist()}; "
            'for a point placed exactly use {"sigma": 0}')
    return np.array([[a, b], [b, d]])


class UncertainOps:
    """The uncertainty members of :meth:`~service.ops.plans.PlanOps.plan` (a mixin)."""

    def _uncertainty(self, noise, actuation, n: int, objective: str, min_success):
        """(Uncertainty, noise spec or None) of a plan request, checked."""
        if not isinstance(objective, str) or objective not in OBJECTIVES:
            raise InvalidInput(f"objective must be one of {', '.join(OBJECTIVES)}; got {objective!r}")
        if min_success is not None:
            if isinstance(min_success, bool) or not isinstance(min_success, (int, float)) \
                    or not np.isfinite(min_success) or not 0 < min_success <= 1:
                raise InvalidInput(f"min_success is a probability in (0, 1]; got {min_success!r}")
        act = None if actuation is None else actuation_covariance(actuation)
        spec = None if noise is None else self._noise_spec(noise, n)
        unc = Uncertainty(act, None if spec is None else spec[0])
        if objective == "robust" and not unc.any:
            raise InvalidInput('objective "robust" needs something to be robust against: give actuation '
                               '({"sigma": s} or {"covariance": [[a, b], [b, d]]}) or noise with a sigma > 0')
        return unc, spec

    def _plan_probabilities(self, atlas, q, plan, unc: Uncertainty, spec, objective: str) -> dict:
        """The plan's ``p_success``, ``p_start``, ``method`` and ``bound`` (and how to read them)."""
        p_start, half, how = 1.0, 0.0, "exact"
        if spec is not None and np.any(spec[0]):
            factors, samples, seed = spec
            est = estimate(q, factors, samples, seed, atlas.strat)
            at = np.nonzero(est.index == atlas.index_of(encode(orientation_signs(q))))[0]
            p_start = float(est.p[at[0]]) if at.size else 0.0
            half, how = est.interval, est.method
        return {
            "objective": objective,
            "p_success": plan.p_success,
            "p_start": p_start,
            "p_start_method": how,
            "p_start_interval": half,
            "method": plan.method,
            "bound": plan.bound,
            "model": MODEL if unc.any else "deterministic: the points are seen and placed exactly (p_success 1)",
        }
