"""The physical cloth simulator (MuJoCo) and what a camera sees of it: approximate, and says so.

Importing this package never needs MuJoCo; calling the simulator without the optional extra
raises :class:`SimUnavailable` ("install the simulator extra: pip install 'clothstrata[sim]'").

- :func:`apply_mujoco` ``(vertices, faces, rest_vertices, corners, primitive, params=None,
  deadline=None) -> SimResult``: one manipulation primitive (``fold``, ``corner-fold``,
  ``flip``, ``pick-place``, as in ``/v1/mesh/apply``), simulated and settled
  (:mod:`service.sim.apply`).
- :class:`SimParams` and :class:`Material`: every parameter with its documented default.
- :class:`SimResult`: ``vertices`` (V,3), ``settled`` (bool), ``info`` (dict).
- :func:`grid_cloth`: a rectangular grid cloth (default 0.6 m x 0.4 m, 37 x 17 vertices).
- :class:`service.sim.cloth.ClothSim`: the engine (model, pose, grasps along paths, settling).
- :mod:`service.sim.render`: depth images seen from above, corner keypoints, zone images;
- :mod:`service.sim.dataset`: the Parquet datasets of ``clothstrata simulate`` and their loader
  :func:`load`.

Submodules that need optional extras are imported on first use.
"""

from .apply import apply_mujoco
from .errors import INSTALL_HINT, SimError, SimTimeout, SimUnavailable
from .mesh import ClothMesh, grid_cloth
from .params import Material, SimParams, SimResult

__all__ = [
    "apply_mujoco",
    "available",
    "ClothMesh",
    "grid_cloth",
    "INSTALL_HINT",
    "load",
    "Material",
    "SimError",
    "SimParams",
    "SimResult",
    "SimTimeout",
    "SimUnavailable",
]


def available() -> bool:
    """Whether the simulator can run (the `mujoco` package imports)."""
    try:
        import mujoco  # noqa: F401
    except ImportError:
        return False
    return True


def __getattr__(name: str):
    if name == "load":
        from .dataset import load

        return load
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
