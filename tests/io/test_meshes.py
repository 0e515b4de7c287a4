"""service.io.read_mesh and the in-process mesh inputs: paths, trimesh meshes, arrays."""

from __future__ import annotations

import io

import numpy as np
import pytest

from service.core.errors import InvalidInput
from service.io import format_of, read_mesh

from example_meshes import MESHES  # noqa: E402  (examples/meshes of the repository)


def test_obj_indices_match_the_npz():
    obj, npz = read_mesh(MESHES / "flat.obj"), read_mesh(MESHES / "flat.npz")
    assert obj.faces.tolist() == npz.faces.tolist()
    assert np.abs(obj.vertices - npz.vertices).max() < 5e-7  # 6 decimals
    assert obj.corners is None and npz.corners.tolist() == [0, 612, 628, 16] and npz.rest_vertices.shape == (629, 3)


def test_sources_and_formats():
    import trimesh

    tm = trimesh.load(MESHES / "flat.obj", process=False)
    assert read_mesh(tm).faces.shape == (1152, 3)
    assert read_mesh({"vertices": [[0, 0], [1, 0]]}).vertices.tolist() == [[0.0, 0.0], [1.0, 0.0]]
    buf = io.BytesIO()
    np.save(buf, np.zeros((3, 2)))
    assert read_mesh(buf.getvalue(), name="v.npy").vertices.shape == (3, 2)
    assert format_of("X.OBJ") == "obj" and format_of(None, "model/gltf-binary; q=1") == "glb"
    for bad, msg in ((lambda: read_mesh(b"\x00" * 10, name="a.npz"), "a.npz: not a readable .npz file"),
                     (lambda: read_mesh({"points": [1]}), "<arrays>: an .npz mesh needs an array named 'vertices'"),
                     (lambda: read_mesh(MESHES / "missing.obj"), "no such mesh file"),
                     (lambda: read_mesh(b"", name="a.obj"), "a.obj: the file is empty")):
        with pytest.raises(InvalidInput, match=msg):
            bad()

