"""Draining on SIGTERM (and SIGINT), as orchestrators expect.

uvicorn, on the signal, stops accepting at once (it closes the listening sockets on its next
tick, 0.1 s) and then waits for the open requests up to ``timeout_graceful_shutdown``, which
:func:`service.api.server.run` sets a little beyond ``Settings.shutdown_timeout``, so uvicorn
itself never cancels a request. :func:`install` chains the app's own step in front of
uvicorn's signal handler: the :class:`~service.api.offload.WorkPool` starts draining
(:meth:`~service.api.offload.WorkPool.drain`): requests in flight run on until their deadline
or ``shutdown_timeout``, and those cut by the latter answer 503 ``shutting-down`` (problem+json
with the request id). An idle server exits at once.

The handler is installed from the lifespan, on the main thread only (a test client runs the
lifespan elsewhere and has no signals), and only over a callable handler (uvicorn's).
"""

from __future__ import annotations

import asyncio
import logging
import signal
import threading

__all__ = ["install"]

log = logging.getLogger("clothstrata.api")

_SIGNALS = (signal.SIGTERM, signal.SIGINT)


def install(pool, seconds: float) -> bool:
    """Make SIGTERM and SIGINT start the pool's drain of ``seconds``, then run the handler that
    was there (uvicorn's). True when installed."""
    if threading.current_thread() is not threading.main_thread():
        return False
    loop = asyncio.get_running_loop()
    installed = False
    for sig in _SIGNALS:
        previous = signal.getsignal(sig)
        if not callable(previous):
            continue

        def handler(signum, frame, previous=previous):
            try:
                loop.call_soon_threadsafe(pool.drain, seconds)
            except RuntimeError:  # the loop is closed already
                pass
            previous(signum, frame)

        signal.signal(sig, handler)
        installed = True
    return installed
