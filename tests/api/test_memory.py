"""Memory comes back after a large request: the work pool trims malloc's heap when a request
grew the process (glibc keeps freed heap blocks otherwise)."""

from __future__ import annotations

import asyncio
import sys

import numpy as np
import pytest

from service.api.memory import rss_bytes
from service.api.offload import WorkPool

MiB = 1 << 20
pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="glibc malloc and /proc")


def _fragment():
    """What a heavy request leaves: 300 MB of 1 MB temporaries freed around small survivors."""
    big = np.ones(16 * MiB // 8)  # freeing it raises malloc's mmap threshold to 16 MB
    del big
    keep, junk = [], []
    for _ in range(300):
        junk.append(np.ones(MiB // 8))
        keep.append(np.ones(200))
    peak = rss_bytes()
    del junk
    return keep, peak


def test_the_pool_returns_a_large_requests_memory():
    sent = []
    state = {}

    async def app(scope, receive, send):
        state["keep"], state["peak"] = _fragment()
        await send({"type": "http.response.start", "status": 200, "headers": []})
        await send({"type": "http.response.body", "body": b"ok"})

    async def receive():
        await asyncio.sleep(3600)

    async def send(message):
        sent.append(message)

    async def scenario():
        pool = WorkPool(1, 4, 30)
        try:
            await pool.run(app, {"type": "http", "path": "/x", "method": "POST"}, b"", receive, send)
        finally:
            pool.close()

    before = rss_bytes()
    asyncio.run(scenario())
    after = rss_bytes()
    assert sent[-1]["body"] == b"ok"
    assert state["peak"] - before > 250 * MiB  # the request did grow the process
    assert after - before < 64 * MiB, f"{(after - before) / MiB:.0f} MiB not returned"
