""".npy and .npz bytes read under limits: every header is read and checked before any array
data is inflated or allocated.

``numpy.load`` trusts a file: it allocates what a ``.npy`` header declares and inflates each
``.npz`` member completely before anything can be checked, so a file of a few kB can ask for
gigabytes (a bzip2 member of zeros compresses about a million to one). Here, for each array:

1. the zip member (stored, deflate or bzip2) is inflated only up to the ``.npy`` header (at
   most :data:`HEADER_BYTES`), through decompressors that never give more than asked for;
2. the header's name, shape and dtype are checked by the caller's ``check(name, shape, dtype)``
   (which raises) and against ``max_bytes`` for the whole file; a member the caller does not
   want (``check`` returns False) is never inflated further;
3. exactly the declared number of bytes is then inflated and viewed as the array; a member
   that ends early is refused.

Only numeric dtypes (no objects, so no pickles) are read. An archive of more than
:data:`MAX_MEMBERS` members is refused before its directory is parsed.
"""

from __future__ import annotations

import bz2
import io
import struct
import zipfile
import zlib
from math import prod
from typing import Callable

import numpy as np
from numpy.lib import format as npformat

from ..core.errors import InvalidInput, PayloadTooLarge

__all__ = ["read_npy", "read_npz", "HEADER_BYTES", "MAX_MEMBERS"]

#: the most bytes a .npy magic string and header may take (numpy writes < 200 for a plain array)
HEADER_BYTES = 16 * 1024
#: the most members an .npz archive may hold
MAX_MEMBERS = 64

#: check(name, shape, dtype) -> True to read the array, False to skip it; raises to refuse
Check = Callable[[str, tuple, np.dtype], bool]


class _Inflater:
    """A file-like ``read(n)`` over one zip member's compressed bytes that inflates no more than
    ``n`` bytes per call (zipfile's own reader inflates a bzip2 chunk whole)."""

    def __init__(self, raw: bytes, method: int, source: str):
        self.raw, self.method, self.source = raw, method, source
        self.pos = 0
        if method == zipfile.ZIP_DEFLATED:
            self.d = zlib.decompressobj(-15)
        elif method == zipfile.ZIP_BZIP2:
            self.d = bz2.BZ2Decompressor()
        elif method != zipfile.ZIP_STORED:
            raise InvalidInput(
                f"{source}: compression method {method} is not supported; write the archive with "
                "numpy.savez or numpy.savez_compressed (stored, deflate; bzip2 is read too)"
            )
        self.fed = False

    def read(self, n: int) -> bytes:
        if n <= 0:
            return b""
        if self.method == zipfile.ZIP_STORED:
            out = self.raw[self.pos:self.pos + n]
            self.pos += len(out)
            return out
        parts, got = [], 0
        try:
            while got < n:
                if self.method == zipfile.ZIP_DEFLATED:
                    data = self.raw if not self.fed else self.d.unconsumed_tail
                    self.fed = True
                    out = self.d.decompress(data, n - got)
                    if not out and len(self.d.unconsumed_tail) >= len(data):
                        break  # no progress: the member ended
                else:
                    if self.d.eof or (self.fed and self.d.needs_input):
                        break  # the member ended, or its compressed bytes ran out
                    data = b"" if self.fed else self.raw
                    self.fed = True
                    out = self.d.decompress(data, n - got)
                    if not out:
                        break
                parts.append(out)
                got += len(out)
        except (zlib.error, OSError, EOFError, ValueError) as exc:
            raise InvalidInput(f"{self.source}: a damaged compressed member ({type(exc).__name__}: {exc})") from None
        return b"".join(parts)


def _header(f, source: str) -> tuple[tuple, bool, np.dtype]:
    try:
        version = npformat.read_magic(f)
        if version == (1, 0):
            shape, fortran, dtype = npformat.read_array_header_1_0(f, max_header_size=HEADER_BYTES)
        elif version in ((2, 0), (3, 0)):
            shape, fortran, dtype = npformat.read_array_header_2_0(f, max_header_size=HEADER_BYTES)
        else:
            raise ValueError(f"unknown .npy version {version}")
    except InvalidInput:
        raise
    except Exception as exc:  # numpy raises ValueError, and others on a damaged header
        raise InvalidInput(f"{source}: not a readable .npy array ({type(exc).__name__}: {exc})") from None
    if dtype.hasobject or dtype.kind not in "biuf" or dtype.fields is not None or dtype.subdtype is not None:
        raise InvalidInput(f"{source}: holds {dtype} data; only numbers are read")
    return tuple(int(x) for x in shape), bool(fortran), dtype


def _data(f, shape: tuple, fortran: bool, dtype: np.dtype, source: str) -> np.ndarray:
    nbytes = prod(shape) * dtype.itemsize
    data = f.read(nbytes)
    if len(data) < nbytes:
        raise InvalidInput(f"{source}: the array is cut short ({len(data)} of the {nbytes} bytes its header declares)")
    return np.frombuffer(data, dtype=dtype).reshape(shape, order="F" if fortran else "C")


def _declared(shape: tuple, dtype: np.dtype, total: int, max_bytes: int, source: str) -> int:
    nbytes = prod(shape) * dtype.itemsize
    if total + nbytes > max_bytes:
        raise PayloadTooLarge(
            f"{source}: declares {nbytes:,} bytes of arrays ({'x'.join(map(str, shape)) or 'scalar'} {dtype}); "
            f"at most {max_bytes:,} are read"
        )
    return total + nbytes


def read_npy(data: bytes, source: str, check: Check, max_bytes: int) -> np.ndarray:
    """The array of a ``.npy`` file, its header checked (``check("vertices", shape, dtype)``)
    before anything is allocated."""
    f = io.BytesIO(data)
    shape, fortran, dtype = _header(f, source)
    check("vertices", shape, dtype)
    _declared(shape, dtype, 0, max_bytes, source)
    return _data(f, shape, fortran, dtype, source)


def read_npz(data: bytes, source: str, check: Check, max_bytes: int) -> dict[str, np.ndarray]:
    """The arrays of an ``.npz`` archive that ``check`` accepts (by name, shape and dtype from
    each member's header), each inflated only after its header passed."""
    if data.count(b"PK\x01\x02") > MAX_MEMBERS:  # central directory entries, counted before parsing
        raise PayloadTooLarge(f"{source}: an .npz archive holds at most {MAX_MEMBERS} arrays")
    try:
        zf = zipfile.ZipFile(io.BytesIO(data))
        infos = zf.infolist()
    except (zipfile.BadZipFile, zipfile.LargeZipFile, OSError, ValueError, EOFError) as exc:
        raise InvalidInput(f"{source}: not a readable .npz file ({type(exc).__name__}: {exc})") from None
    if len(infos) > MAX_MEMBERS:
        raise PayloadTooLarge(f"{source}: an .npz archive holds at most {MAX_MEMBERS} arrays; it has {len(infos)}")
    out: dict[str, np.ndarray] = {}
    total = 0
    for info in infos:
        if info.is_dir():
            continue
        name = info.filename[:-4] if info.filename.endswith(".npy") else info.filename
        where = f"{source}: array {name!r}"
        if info.flag_bits & 0x1:
            raise InvalidInput(f"{where} is encrypted")
        f = _Inflater(_raw_member(data, info, where), info.compress_type, where)
        shape, fortran, dtype = _header(f, where)
        if not check(name, shape, dtype):
            continue  # not wanted: never inflated
        total = _declared(shape, dtype, total, max_bytes, where)
        out[name] = _data(f, shape, fortran, dtype, where)
    return out


def _raw_member(data: bytes, info: zipfile.ZipInfo, where: str) -> bytes:
    """The compressed bytes of one member, located through its local header."""
    at = info.header_offset
    head = data[at:at + 30]
    if len(head) < 30 or head[:4] != b"PK\x03\x04":
        raise InvalidInput(f"{where}: a damaged zip member (no local header)")
    name_len, extra_len = struct.unpack("<HH", head[26:30])
    start = at + 30 + name_len + extra_len
    raw = data[start:start + info.compress_size]
    if len(raw) < info.compress_size:
        raise InvalidInput(f"{where}: a damaged zip member (cut short)")
    return raw
