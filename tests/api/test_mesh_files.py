"""POST /v1/mesh/distribution/file: multipart uploads and raw bodies of mesh files."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest

from example_meshes import MESHES  # noqa: E402  (examples/meshes of the repository)
CORNERS = [0, 612, 628, 16]


def _obj_vertices(path: Path) -> np.ndarray:
    return np.array([line.split()[1:4] for line in path.read_text().splitlines() if line.startswith("v ")], float)


@pytest.fixture(scope="module")
def wants(client):
    """The answers for the same vertices sent as JSON: the .npz's and the .obj's (6 decimals)."""
    out = {}
    for suffix, v in (("npz", np.load(MESHES / "corner_fold_1.npz")["vertices"]), ("obj", _obj_vertices(MESHES / "corner_fold_1.obj"))):
        out[suffix] = client.post("/v1/mesh/distribution", json={"vertices": v.tolist(), "corners": CORNERS}).json()
    return out


@pytest.fixture(scope="module")
def want(wants):
    return wants["obj"]


def _exported(fmt: str) -> bytes:
    import trimesh

    m = trimesh.load(MESHES / "corner_fold_1.obj", process=False)
    out = m.export(file_type=fmt)
    return out if isinstance(out, bytes) else out.encode()


@pytest.mark.parametrize("name", ["corner_fold_1.obj", "corner_fold_1.npz"])
def test_multipart_upload(client, wants, name):
    want = wants[name.rsplit(".", 1)[1]]
    content = (MESHES / name).read_bytes()
    r = client.post("/v1/mesh/distribution/file", files={"file": (name, content)}, data={"corners": "auto"})
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["corners"] == CORNERS
    assert body["counts"] == want["counts"] and body["zones"] == want["zones"]


def test_npz_names_its_corners_and_form_fields_apply(client):
    content = (MESHES / "half_fold.npz").read_bytes()
    r = client.post("/v1/mesh/distribution/file", files={"file": ("half_fold.npz", content)},
                    data={"kind": "sigma", "tolerance": "0"})
    body = r.json()
    assert r.status_code == 200 and body["corners"] == CORNERS and body["kind"] == "sigma" and body["tolerance"] == 0.0
    assert len(body["labels"]) == 23


@pytest.mark.parametrize("fmt", ["ply", "off", "glb", "stl"])
def test_other_formats(client, want, fmt):
    r = client.post("/v1/mesh/distribution/file", files={"file": (f"cloth.{fmt}", _exported(fmt))}, data={"corners": "auto"})
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["n_vertices"] == 629 and body["counts"] == want["counts"]
    if fmt != "stl":  # an STL's vertices are merged by position: other indices
        assert body["corners"] == CORNERS and body["zones"] == want["zones"]


def test_raw_body_with_media_type(client, want):
    content = (MESHES / "corner_fold_1.obj").read_bytes()
    r = client.post("/v1/mesh/distribution/file?corners=auto", content=content, headers={"content-type": "model/obj"})
    assert r.status_code == 200 and r.json()["counts"] == want["counts"]
    r = client.post("/v1/mesh/distribution/file?corners=0,612,628,16&format=obj", content=content,
                    headers={"content-type": "application/octet-stream"})
    assert r.status_code == 200 and r.json()["zones"] == want["zones"]


def test_file_errors(client):
    obj = (MESHES / "flat.obj").read_bytes()
    r = client.post("/v1/mesh/distribution/file", files={"file": ("cloth.fbx", b"xx")})
    assert r.status_code == 422 and r.json()["detail"].startswith("unknown mesh format (file name 'cloth.fbx'); formats: obj, ply")
    r = client.post("/v1/mesh/distribution/file", files={"file": ("cloth.glb", b"garbage")}, data={"corners": "auto"})
    assert r.status_code == 422 and r.json()["detail"].startswith("cloth.glb: not a readable GLB file")
    r = client.post("/v1/mesh/distribution/file", files={"file": ("cloth.obj", obj)})
    assert r.status_code == 422 and r.json()["detail"] == 'give the 4 corner indices or corners="auto" (this mesh names no corners)'
    r = client.post("/v1/mesh/distribution/file", files={"file": ("cloth.obj", obj)}, data={"corners": "1,613,629,17"})
    assert r.status_code == 422 and "look 1-based" in r.json()["detail"]
    flat = np.load(MESHES / "flat.npz")
    buf = io.BytesIO()  # a vertex in no face: 630 vertices, so 629 is in range
    np.savez(buf, vertices=np.vstack([flat["vertices"], [[0.0, 0.0, 0.5]]]), faces=flat["faces"])
    r = client.post("/v1/mesh/distribution/file", files={"file": ("cloth.npz", buf.getvalue())}, data={"corners": "1,613,629,17"})
    assert r.status_code == 422
    assert r.json()["detail"] == "the corner indices [1, 613, 629, 17] look 1-based: the mesh's corners are [0, 612, 628, 16] (indices are 0-based)"
    points = b"".join(b"v %d %d 0\n" % (i % 5, i // 5) for i in range(25))
    r = client.post("/v1/mesh/distribution/file", files={"file": ("points.obj", points)}, data={"corners": "auto"})
    assert r.status_code == 422 and r.json()["detail"].startswith('corners "auto" needs the mesh\'s faces; this mesh has none')
    r = client.post("/v1/mesh/distribution/file", data={"corners": "auto"})
    assert r.status_code == 422
    r = client.post("/v1/mesh/distribution/file", content=obj, headers={"content-type": "text/csv"})
    assert r.status_code == 422 and r.json()["detail"].startswith("unknown mesh format (media type 'text/csv')")


def test_service_takes_paths_trimesh_and_arrays(svc):
    import trimesh

    by_path = svc.mesh_distribution(str(MESHES / "corner_fold_2.obj"), "auto")
    tm = trimesh.load(MESHES / "corner_fold_2.obj", process=False)
    by_trimesh = svc.mesh_distribution(tm, "auto")
    by_arrays = svc.mesh_distribution(np.asarray(tm.vertices), "auto", faces=np.asarray(tm.faces))
    npz = svc.mesh_distribution(MESHES / "corner_fold_2.npz", None)  # the corners the file names
    assert by_path == by_trimesh == by_arrays
    assert by_path["corners"] == npz["corners"] == [0, 612, 628, 16]
    assert by_path["n_vertices"] == 629 and sum(by_path["counts"]) == by_path["binned"]
