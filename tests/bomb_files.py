"""Decompression bombs built in memory for the tests (never committed): .npz archives whose
members inflate to hundreds of MB from about a kB each, and headers that declare more than
their files hold."""

from __future__ import annotations

import bz2
import struct
import zlib

import numpy as np
from numpy.lib import format as npformat

__all__ = ["npy_header", "deflate_zeros", "bzip2_of", "npz", "MiB"]

MiB = 1 << 20


def npy_header(shape: tuple, dtype="<f8") -> bytes:
    """The magic string and version-1.0 header of a .npy array."""
    import io

    buf = io.BytesIO()
    npformat.write_array_header_1_0(buf, {"descr": np.dtype(dtype).str, "fortran_order": False, "shape": shape})
    return buf.getvalue()


def deflate_zeros(head: bytes, zeros: int) -> tuple[bytes, int, int]:
    """(raw deflate stream, crc, size) of ``head`` then ``zeros`` zero bytes (a multiple of
    1 MiB): one compressed MiB block repeated, so a GB costs about a MB and no time."""
    c = zlib.compressobj(9, zlib.DEFLATED, -15)
    first = c.compress(head) + c.flush(zlib.Z_FULL_FLUSH)
    block = c.compress(bytes(MiB)) + c.flush(zlib.Z_FULL_FLUSH)
    stream = first + block * (zeros // MiB) + c.flush(zlib.Z_FINISH)
    crc = zlib.crc32(head)
    zero_crc_state = crc
    chunk = bytes(MiB)
    for _ in range(zeros // MiB):
        zero_crc_state = zlib.crc32(chunk, zero_crc_state)
    return stream, zero_crc_state, len(head) + zeros


def bzip2_of(head: bytes, zeros: int) -> tuple[bytes, int, int]:
    data = head + bytes(zeros)
    return bz2.compress(data, 9), zlib.crc32(data), len(data)


def npz(members: list[tuple[str, int, bytes, int, int]]) -> bytes:
    """A zip archive of already compressed members (name, method, raw bytes, crc, size)."""
    out, central = bytearray(), bytearray()
    for name, method, raw, crc, size in members:
        fname = name.encode()
        offset = len(out)
        version = 46 if method == 12 else 20
        out += struct.pack("<4sHHHHHIIIHH", b"PK\x03\x04", version, 0, method, 0, 0x21, crc, len(raw), size, len(fname), 0)
        out += fname + raw
        central += struct.pack("<4sHHHHHHIIIHHHHHII", b"PK\x01\x02", version, version, 0, method, 0, 0x21, crc,
                               len(raw), size, len(fname), 0, 0, 0, 0, 0, offset)
        central += fname
    start = len(out)
    out += central
    out += struct.pack("<4sHHHHIIH", b"PK\x05\x06", 0, 0, len(members), len(members), len(central), start, 0)
    return bytes(out)
