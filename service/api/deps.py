"""Dependencies of the routes, as ``Annotated`` aliases: the loaded service and the settings.

They are ``async`` (they only read ``app.state``): a plain ``def`` dependency would cost every
request an extra hop through the thread pool.
"""

from __future__ import annotations

import asyncio
import gc
import logging
import threading
import time
from typing import Annotated

from fastapi import Depends, Request

from ..ops import Service
from .problems import store_problem
from .settings import Settings

__all__ = ["StoreState", "ServiceDep", "SettingsDep", "get_service", "get_settings"]

log = logging.getLogger("clothstrata.api")


class StoreState:
    """What the server holds of the store: the loaded service, or why there is none.

    Loading happens once at start-up (lifespan). While it is unavailable the server still
    serves (503 with a plain reason) and :meth:`keep_retrying` tries again every
    ``settings.store_retry_seconds`` in the background, so a store built or repaired after the
    server started, or a database that comes back, is picked up without a restart. The reason
    with its details (paths, database errors) is logged, never sent.
    """

    def __init__(self, settings: Settings, service: Service | None = None):
        self.settings = settings
        self.service = service
        self.reason: str | None = None if service else "not loaded yet"
        self.kind: str | None = None if service else "missing"
        self._lock = threading.Lock()
        self._last_try = float("-inf")

    def load(self) -> None:
        from ..store.errors import StoreError, StoreUnavailable

        with self._lock:
            if self.service is not None:
                return
            self._last_try = time.monotonic()
            try:
                self.service = Service.from_store(self.settings.database_url, self.settings.limits())
                self.reason = self.kind = None
                # the loaded atlases are millions of long-lived objects: keep them out of the
                # garbage collector's full passes, which would otherwise stall every thread
                # (the event loop too) for a few hundred ms under allocation-heavy requests
                gc.collect()
                gc.freeze()
                log.info("store loaded: n = %s", self.service.n_values)
            except StoreUnavailable as exc:
                self.reason, self.kind = exc.reason, exc.kind
            except StoreError as exc:
                self.reason, self.kind = str(exc), "error"
            except Exception as exc:  # a corrupt file, a driver error: report it, keep serving /readyz
                self.reason, self.kind = f"{type(exc).__name__}: {exc}", "error"
            if self.service is None:
                log.warning("store unavailable (%s): %s; retrying every %g s", self.kind, self.reason,
                            self.settings.store_retry_seconds, extra={"kind": self.kind})

    async def keep_retrying(self) -> None:
        """Retry loading (in a thread) until the store is loaded; the lifespan runs this as a task."""
        while self.service is None:
            await asyncio.sleep(max(self.settings.store_retry_seconds, 0.05))
            await asyncio.to_thread(self.load)

    def require(self) -> Service:
        if self.service is None:
            raise store_problem(self.kind, self.reason or "not loaded yet")
        return self.service


async def get_store(request: Request) -> StoreState:
    return request.app.state.store


async def get_service(request: Request) -> Service:
    return request.app.state.store.require()


async def get_settings(request: Request) -> Settings:
    return request.app.state.settings


ServiceDep = Annotated[Service, Depends(get_service)]
SettingsDep = Annotated[Settings, Depends(get_settings)]
StoreDep = Annotated[StoreState, Depends(get_store)]
