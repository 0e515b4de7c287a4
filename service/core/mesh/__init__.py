"""Cloth meshes: the distribution of their vertices over states, topology (auto corners), subsets;
primitives (the ideal model of a fold), batch (many poses scored at once), planning (between
distributions).

May import :mod:`service.core.geometry` and :mod:`service.core.strata`, nothing higher.
"""

from __future__ import annotations

import importlib
import warnings


def __getattr__(name: str):
    # this package was the module service/core/mesh.py (now mesh/distribution.py): its names stay
    # reachable here for one release
    if name.startswith("__"):
        raise AttributeError(name)
    dist = importlib.import_module(f"{__name__}.distribution")
    if not hasattr(dist, name):
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    warnings.warn(f"{__name__}.{name} moved to {__name__}.distribution.{name}", DeprecationWarning, stacklevel=2)
    return getattr(dist, name)
