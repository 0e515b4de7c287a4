"""The adjacency graph of the strata: the atlas, its searches, lower bounds and distance tables.

May import :mod:`service.core.geometry` and :mod:`service.core.strata`, nothing higher.
``csr`` (the rows every search reads) is its lowest module.
"""

from __future__ import annotations

import importlib
import warnings


def __getattr__(name: str):
    # this package was the module service/core/graph.py (now graph/atlas.py): its names stay
    # reachable here for one release
    if name.startswith("__"):
        raise AttributeError(name)
    atlas = importlib.import_module(f"{__name__}.atlas")
    if not hasattr(atlas, name):
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    warnings.warn(f"{__name__}.{name} moved to {__name__}.atlas.{name}", DeprecationWarning, stacklevel=2)
    return getattr(atlas, name)
