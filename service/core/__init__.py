"""Pure mathematics of clothstrata: no web, no storage (numpy, networkx, stdlib only).

Grouped by concern, lowest layer first; a module imports only from its own package and the
ones before it, never upwards (``tests/test_architecture.py`` holds it to that):

- :mod:`~service.core.errors`: the one exception hierarchy (imports nothing);
- :mod:`~service.core.geometry`: sign vectors, exact orientation, frames, chirotopes, cells;
- :mod:`~service.core.strata`: enumeration, witnesses, symmetry, states, the paper's tables;
- :mod:`~service.core.graph`: the atlas, its searches, bounds and distance tables;
- :mod:`~service.core.motion`: one-point motion plans and their exact verifier;
- :mod:`~service.core.perception` and :mod:`~service.core.mesh`: noise, trajectories, meshes
  (above geometry and strata, beside graph);
- :mod:`~service.core.build`: the build, which composes strata, graph and cells (flat, or by
  orbits).

The modules of the flat layout before this grouping (``service.core.orientation``,
``service.core.mesh`` as a module, ...) stay importable under their old names for one release,
with a :class:`DeprecationWarning`; see :data:`MOVED`.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import warnings

#: old flat module name -> its module now (``service.core.<old>`` -> ``service.core.<new>``)
MOVED = {
    "signs": "geometry.signs", "exact": "geometry.exact", "orientation": "geometry.orientation",
    "frames": "geometry.frames", "chirotope": "geometry.chirotope", "cells": "geometry.cells",
    "enumerate": "strata.enumerate", "witness": "strata.witness", "symmetry": "strata.symmetry",
    "relabel": "strata.relabel", "states": "strata.states", "paper": "strata.paper",
    "model": "strata.model", "search": "graph.search", "bounds": "graph.bounds",
    "distances": "graph.distances", "orbitpaths": "graph.orbitpaths", "nearest": "graph.nearest",
    "plan": "motion.plan", "plansearch": "motion.plansearch", "planverify": "motion.planverify",
    "movecells": "motion.movecells", "noise": "perception.noise",
    "trajectory": "perception.trajectory", "mesh_topology": "mesh.topology",
    "mesh_subsets": "mesh.subsets", "stratify": "build.stratify", "orbitstratify": "build.orbits",
}
# ``service.core.graph`` and ``service.core.mesh`` are packages now; their old modules'
# names live on as attributes of the packages (``graph.Atlas``, ``mesh.vertex_signs``), all but
# ``mesh.distribution``, which is now the module of that name (the function is
# ``mesh.distribution.distribution``).


class _MovedFinder(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Imports ``service.core.<old>`` as the module it moved to, with a warning."""

    def find_spec(self, fullname, path=None, target=None):
        head, _, tail = fullname.rpartition(".")
        if head != __name__ or tail not in MOVED:
            return None
        return importlib.util.spec_from_loader(fullname, self)

    def create_module(self, spec):
        return None

    def exec_module(self, module):
        old = module.__name__
        new = f"{__name__}.{MOVED[old.rpartition('.')[2]]}"
        warnings.warn(f"{old} moved to {new}; the old name goes in the next release",
                      DeprecationWarning, stacklevel=2)
        sys.modules[old] = importlib.import_module(new)  # the import returns this module


if not any(isinstance(f, _MovedFinder) for f in sys.meta_path):
    sys.meta_path.append(_MovedFinder())
