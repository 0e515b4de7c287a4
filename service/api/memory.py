"""Memory given back to the system after large requests.

glibc keeps freed heap memory for reuse: after a request that built large temporary arrays
(a big mesh, a batch of large configurations) a worker stays hundreds of MB above its resting
size (a freed block of up to 32 MB raises malloc's mmap threshold, so later blocks come from
the heap, where a free in the middle is not returned). :func:`trim_if_grown`, called by the
:class:`~service.api.offload.WorkPool` after each request, asks malloc to return what is free
(``malloc_trim(0)``, a few ms) when the resident size grew by more than :data:`TRIM_GROWTH`
since the last trim; elsewhere (no glibc) it does nothing.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import threading

__all__ = ["rss_bytes", "trim_if_grown", "TRIM_GROWTH"]

#: trim when the resident set grew by this much since the last trim
TRIM_GROWTH = 64 * 1024 * 1024

_PAGE = os.sysconf("SC_PAGE_SIZE") if hasattr(os, "sysconf") else 4096
_lock = threading.Lock()
_after_trim = [0]


def _libc_trim():
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
        trim = libc.malloc_trim
    except (OSError, AttributeError):
        return None
    trim.argtypes = [ctypes.c_size_t]
    trim.restype = ctypes.c_int
    return trim


_trim = _libc_trim()


def rss_bytes() -> int:
    """This process's resident set size (0 where /proc is missing)."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * _PAGE
    except (OSError, ValueError, IndexError):
        return 0


def trim_if_grown() -> bool:
    """``malloc_trim(0)`` when the resident set grew by :data:`TRIM_GROWTH` since the last
    trim; True when it trimmed."""
    if _trim is None:
        return False
    rss = rss_bytes()
    if not rss or rss - _after_trim[0] < TRIM_GROWTH:
        return False
    with _lock:
        _trim(0)
        _after_trim[0] = rss_bytes()
    return True
