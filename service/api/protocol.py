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
``config.max_client_connections`` connections (``Settings.max_client_connections``; beyond it a
new connection is closed at once), so one host that keeps opening sockets cannot hold them all.
"""

from __future__ import annotations

import asyncio
import logging
from collections import Counter

from uvicorn.protocols.http.httptools_impl import HttpToolsProtocol

__all__ = ["GuardedHttpToolsProtocol", "PROBES"]

log = logging.getLogger("clothstrata.api")

#: request paths answered whatever the number of open connections
PROBES = (b"/livez", b"/readyz")


class GuardedHttpToolsProtocol(HttpToolsProtocol):
    def __init__(self, config, server_state, app_state, _loop=None):
        super().__init__(config, server_state, app_state, _loop)
        self.header_timeout: float = getattr(config, "header_timeout", 10.0)
        self.max_client_connections: int = getattr(config, "max_client_connections", 0) or 0
        self._header_timer: asyncio.TimerHandle | None = None
        self._peer: str | None = None
        # connections per client address, shared by the connections of this server
        if not hasattr(server_state, "clothstrata_per_client"):
            server_state.clothstrata_per_client = Counter()
        self._per_client: Counter = server_state.clothstrata_per_client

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
            if self._per_client[peer] >= self.max_client_connections:
                log.warning("too many connections from one client: closed", extra={"client": peer})
                transport.abort()
                return
            self._per_client[peer] += 1
            self._peer = peer
        self._arm()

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
        if self._peer is not None:
            left = self._per_client[self._peer] - 1
            if left > 0:
                self._per_client[self._peer] = left
            else:
                del self._per_client[self._peer]
            self._peer = None
        super().connection_lost(exc)
