"""Simulated cloth and what a camera sees of it: approximate, and says so.

- :mod:`service.sim.render`: depth images seen from above, corner keypoints, zone images;
- :mod:`service.sim.dataset`: the Parquet datasets of ``clothstrata simulate`` and their loader
  :func:`load`.

Submodules are imported on first use, so that importing the package needs no optional extra.
"""

__all__ = ["load"]


def __getattr__(name: str):
    if name == "load":
        from .dataset import load

        return load
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
