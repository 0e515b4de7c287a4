"""The simulator's errors: a missing extra, a passed deadline, a model MuJoCo refuses."""

from __future__ import annotations

from service.core.errors import ClothstrataError

__all__ = ["INSTALL_HINT", "SimError", "SimUnavailable", "SimTimeout", "mujoco_module"]

INSTALL_HINT = "install the simulator extra: pip install 'clothstrata[sim]'"


class SimError(ClothstrataError):
    """Base class of the simulator's own errors."""


class SimUnavailable(SimError, ImportError):
    """The `mujoco` package is not installed (the message says how to install it). An
    ImportError, since modules that cannot work without MuJoCo (:mod:`service.sim.scenarios`)
    raise it when imported."""

    def __init__(self, message: str = INSTALL_HINT):
        super().__init__(message)


class SimTimeout(SimError, TimeoutError):
    """The wall-clock deadline passed before the simulation finished; ``simulated`` seconds
    of ``planned`` were done (``planned`` counts the settling budget)."""

    def __init__(self, message: str, simulated: float, steps: int):
        super().__init__(message)
        self.simulated = simulated
        self.steps = steps


def mujoco_module():
    """Import and return `mujoco`, or raise :class:`SimUnavailable`."""
    try:
        import mujoco
    except ImportError as exc:  # the optional extra is not installed
        raise SimUnavailable() from exc
    return mujoco
