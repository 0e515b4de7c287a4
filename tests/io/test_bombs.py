"""Mesh files that declare or inflate to far more than they are: refused from their headers,
fast and in little memory (bombs built by tests/io/bombs.py, never committed)."""

from __future__ import annotations

import io
import struct
import time
import tracemalloc
import zipfile

import numpy as np
import pytest

from service.core.errors import InvalidInput, PayloadTooLarge
from service.io import read_mesh

from bomb_files import MiB, bzip2_of, deflate_zeros, npy_header, npz


def _bounded(fn, mib: float = 24, seconds: float = 10.0):
    """Run fn(), asserting it allocates at most ``mib`` MiB (tracemalloc sees numpy's and
    zlib's buffers) and returns or raises within ``seconds``; returns what it raised."""
    tracemalloc.start()
    t = time.monotonic()
    try:
        fn()
    except Exception as exc:  # noqa: BLE001 - the caller checks what
        raised = exc
    else:
        raised = None
    finally:
        _, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
    assert time.monotonic() - t < seconds
    assert peak < mib * MiB, f"peak {peak / MiB:.0f} MiB"
    return raised


def test_a_bzip2_member_declaring_2_gib_under_another_name_is_never_inflated():
    raw, crc, size = bzip2_of(npy_header((134217728, 2)), 8 * MiB)
    bomb = npz([("junk.npy", zipfile.ZIP_BZIP2, raw, crc, size)])
    assert len(bomb) < 4096
    exc = _bounded(lambda: read_mesh(bomb, name="bomb.npz", max_vertices=200_000))
    assert isinstance(exc, InvalidInput) and "needs an array named 'vertices'" in str(exc)


@pytest.mark.parametrize("method", ["deflate", "bzip2"])
def test_vertices_declaring_more_rows_than_the_limit_are_413_before_inflating(method):
    head = npy_header((16 * MiB, 2))  # 256 MiB of float64 zeros
    if method == "deflate":
        raw, crc, size = deflate_zeros(head, 256 * MiB)
        assert len(raw) < 512 * 1024
        member = ("vertices.npy", zipfile.ZIP_DEFLATED, raw, crc, size)
    else:
        raw, crc, size = bzip2_of(head, 4 * MiB)
        member = ("vertices.npy", zipfile.ZIP_BZIP2, raw, crc, size)
    exc = _bounded(lambda: read_mesh(npz([member]), name="v.npz", max_vertices=200_000))
    assert isinstance(exc, PayloadTooLarge) and "16,777,216 rows" in str(exc)


def test_a_member_ending_before_its_declared_size_is_refused():
    head = npy_header((1000, 2))
    raw, crc, size = deflate_zeros(head, 0)
    raw2, crc2, size2 = bzip2_of(head, 100)
    for member in (("vertices.npy", zipfile.ZIP_DEFLATED, raw, crc, size), ("vertices.npy", zipfile.ZIP_BZIP2, raw2, crc2, size2)):
        with pytest.raises(InvalidInput, match="cut short"):
            read_mesh(npz([member]), name="v.npz")


def test_a_raw_npy_declaring_a_huge_shape_allocates_nothing():
    bomb = npy_header((10**12, 3)) + bytes(48)
    exc = _bounded(lambda: read_mesh(bomb, name="v.npy", max_vertices=200_000), mib=4)
    assert isinstance(exc, PayloadTooLarge)
    exc = _bounded(lambda: read_mesh(npy_header((100, 3)) + bytes(48), name="v.npy"), mib=4)
    assert isinstance(exc, InvalidInput) and "cut short" in str(exc)


def test_object_arrays_and_too_many_members_are_refused():
    with pytest.raises(InvalidInput, match="only numbers"):
        read_mesh(npy_header((3,), "|O") + bytes(24), name="v.npy")
    buf = io.BytesIO()
    np.savez(buf, **{f"a{i}": np.zeros(1) for i in range(100)}, vertices=np.zeros((5, 2)))
    with pytest.raises(PayloadTooLarge, match="at most 64 arrays"):
        read_mesh(buf.getvalue(), name="many.npz")


def test_ordinary_archives_still_read():
    rng = np.random.default_rng(0)
    v = rng.random((50, 3))
    faces = rng.integers(0, 50, (30, 3))
    for save in (np.savez, np.savez_compressed):
        buf = io.BytesIO()
        save(buf, vertices=v, faces=faces, corners=np.array([0, 1, 2, 3]), uv=rng.random((50, 2)),
             big=np.zeros(300_000))
        md = read_mesh(buf.getvalue(), name="m.npz")
        assert np.array_equal(md.vertices, v) and np.array_equal(md.faces, faces) and md.corners.tolist() == [0, 1, 2, 3]
        assert set(md.extra) == {"uv"}  # "big" (2.4 MB) is never inflated
    fortran = np.asfortranarray(v)
    buf = io.BytesIO()
    np.save(buf, fortran)
    assert np.array_equal(read_mesh(buf.getvalue(), name="v.npy").vertices, v)
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_BZIP2) as zf:
        inner = io.BytesIO()
        np.save(inner, v)
        zf.writestr("vertices.npy", inner.getvalue())
    assert np.array_equal(read_mesh(buf.getvalue(), name="b.npz").vertices, v)


def test_ply_and_off_headers_declaring_more_rows_than_given_are_refused():
    ply = b"ply\nformat ascii 1.0\nelement vertex 1000000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n0 0 0\n1 0 0\n"
    with pytest.raises(PayloadTooLarge, match="1,000,000,000 vertices"):
        read_mesh(ply, name="a.ply", max_vertices=200_000)
    with pytest.raises(InvalidInput, match="declares 1,000,000,000 rows .* holds 2: the file is cut short"):
        read_mesh(ply, name="a.ply", max_vertices=10**9)
    short = ply.replace(b"1000000000", b"3")
    with pytest.raises(InvalidInput, match="declares 3 rows .* holds 2"):
        read_mesh(short, name="a.ply")
    binary = b"ply\nformat binary_little_endian 1.0\nelement vertex 100\nproperty float x\nproperty float y\nend_header\n" + bytes(16)
    with pytest.raises(InvalidInput, match="cut short"):
        read_mesh(binary, name="b.ply")
    off = b"OFF\n3 1000000 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"
    with pytest.raises(InvalidInput, match="declares 1,000,003 rows .* holds 4"):
        read_mesh(off, name="a.off")
    with pytest.raises(PayloadTooLarge):
        read_mesh(b"OFF 1000000000 0 0\n0 0 0\n", name="a.off", max_vertices=1000)
    good = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"
    assert read_mesh(good, name="g.ply").faces.tolist() == [[0, 1, 2]]
    assert read_mesh(b"OFF\n# c\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", name="g.off").vertices.shape == (3, 3)


def test_a_glb_instancing_one_mesh_many_times_is_refused_before_it_is_placed():
    import trimesh

    box = trimesh.creation.box()
    scene = trimesh.Scene()
    for i in range(200):
        scene.add_geometry(box, geom_name="box", node_name=f"n{i}", transform=trimesh.transformations.translation_matrix([i, 0, 0]))
    glb = trimesh.exchange.gltf.export_glb(scene)
    with pytest.raises(PayloadTooLarge, match="places 1,600 vertices"):
        read_mesh(glb, name="s.glb", max_vertices=1000)
    assert read_mesh(glb, name="s.glb").vertices.shape[0] == 1600


def test_binary_stl_declaring_more_triangles_than_it_holds():
    stl = b"\0" * 80 + struct.pack("<I", 10**9) + b"\0" * 100
    with pytest.raises(InvalidInput):
        read_mesh(stl, name="a.stl")
