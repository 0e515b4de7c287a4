"""uvicorn's httptools protocol with a deadline for the request line and headers.

uvicorn closes idle keep-alive connections (``timeout_keep_alive``) but waits forever for the
first request of a new connection, and for headers sent a byte at a time. Here a connection must
complete each request's headers within ``config.header_timeout`` seconds of being opened (first
request) or of the request's first byte (later requests); otherwise it is closed. Body timeouts
are the app's (:class:`service.api.offload.BodyGate`, which answers 408).

Idle connections must not lock out the probes: uvicorn answers every request 503 once
``limit_concurrency`` connections are open, and sockets that never send a byte count until
their header deadline. Here ``GET /livez`` and ``/readyz`` are exempt from that limit (they are
answered on the event loop and cost microseconds), and one client address may hold at most
``config.max_client_connections`` connections (``Settings.max_client_connections``): a new
connection beyond it closes that client's oldest idle one (no request under way), or itself
when none is idle, so one host that keeps opening sockets cannot hold them all, while a fresh
connection (a probe from the same host) still gets in.
"""

from __future__ import annotations

import asyncio
import logging
from collections import OrderedDict

from uvicorn.protocols.http.httptools_impl import HttpToolsProtocol

__all__ = ["GuardedHttpToolsProtocol", "PROBES"]

log = logging.getLogger("clothstrata.api")

#: request paths answered whatever the number of open connections
PROBES = (b"/livez", b"/readyz")


_evictions = {"count": 0, "logged": 0.0}


def _note_eviction(peer: str) -> None:
    """One log line per 10 s at most, with the count since the last (a flood is thousands)."""
    import time

    _evictions["count"] += 1
    now = time.monotonic()
    if now - _evictions["logged"] >= 10.0:
        log.warning("too many connections from one client: %d closed (oldest idle first)", _evictions["count"],
                    extra={"client": peer})
        _evictions["count"] = 0
        _evictions["logged"] = now


class GuardedHttpToolsProtocol(HttpToolsProtocol):
    def __init__(self, config, server_state, app_state, _loop=None):
        super().__init__(config, server_state, app_state, _loop)
        self.header_timeout: float = getattr(config, "header_timeout", 10.0)
        self.max_client_connections: int = getattr(config, "max_client_connections", 0) or 0
        self._header_timer: asyncio.TimerHandle | None = None
        self._peer: str | None = None
        # client address -> its open connections, oldest first; shared by this server's connections
        if not hasattr(server_state, "clothstrata_per_client"):
            server_state.clothstrata_per_client = {}
        self._per_client: dict[str, OrderedDict] = server_state.clothstrata_per_client

    def _arm(self) -> None:
        if self._header_timer is None:
            self._header_timer = self.loop.call_later(self.header_timeout, self._headers_too_slow)

    def _disarm(self) -> None:
        if self._header_timer is not None:
            self._header_timer.cancel()
            self._header_timer = None

    def _headers_too_slow(self) -> None:
        self._header_timer = None
        if not self.transport.is_closing():
            self.transport.close()

    def connection_made(self, transport) -> None:  # type: ignore[override]
        super().connection_made(transport)
        if self.max_client_connections and self.client:
            peer = self.client[0]
            mine = self._per_client.setdefault(peer, OrderedDict())
            if len(mine) >= self.max_client_connections:
                oldest = next((c for c in mine if c._idle()), None)
                _note_eviction(peer)
                if oldest is None:
                    transport.abort()
                    return
                oldest._forget()
                oldest.transport.abort()
            mine[self] = None
            self._peer = peer
        self._arm()

    def _idle(self) -> bool:
        return self.cycle is None or self.cycle.response_complete

    def _forget(self) -> None:
        if self._peer is not None:
            mine = self._per_client.get(self._peer)
            if mine is not None:
                mine.pop(self, None)
                if not mine:
                    del self._per_client[self._peer]
            self._peer = None

    def on_message_begin(self) -> None:
        super().on_message_begin()
        self._arm()

    def on_headers_complete(self) -> None:
        self._disarm()
        limit = self.limit_concurrency
        if limit is not None and self.url.split(b"?", 1)[0] in PROBES:
            self.limit_concurrency = None  # a probe is answered however many connections are open
            try:
                super().on_headers_complete()
            finally:
                self.limit_concurrency = limit
            return
        super().on_headers_complete()

    def connection_lost(self, exc) -> None:
        self._disarm()
        self._forget()
        super().connection_lost(exc)
