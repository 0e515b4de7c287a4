"""The flat module names of the layout before the core was grouped still import, with a warning."""

import importlib
import sys

import pytest

import service.core as core


@pytest.mark.parametrize("old", sorted(core.MOVED))
def test_an_old_module_name_is_the_moved_module(old):
    sys.modules.pop(f"service.core.{old}", None)
    with pytest.warns(DeprecationWarning, match=f"service.core.{old} moved to service.core.{core.MOVED[old]}"):
        mod = importlib.import_module(f"service.core.{old}")
    assert mod is importlib.import_module(f"service.core.{core.MOVED[old]}")


def test_old_graph_and_mesh_module_names_reach_their_functions():
    from service.core.graph.atlas import Atlas
    from service.core.mesh.distribution import vertex_signs

    with pytest.warns(DeprecationWarning, match="atlas.Atlas"):
        from service.core.graph import Atlas as old_atlas
    with pytest.warns(DeprecationWarning, match="distribution.vertex_signs"):
        from service.core.mesh import vertex_signs as old_signs
    assert old_atlas is Atlas and old_signs is vertex_signs
    with pytest.raises(ImportError):
        from service.core.graph import no_such_name  # noqa: F401


def test_an_unknown_name_is_still_an_import_error():
    with pytest.raises(ModuleNotFoundError):
        importlib.import_module("service.core.no_such_module")
