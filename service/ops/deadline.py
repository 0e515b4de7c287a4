"""Cooperative cancellation of one request's work: a deadline and a "client gone" flag.

The API runs each heavy request under a :class:`WorkToken` (a context variable, so it follows
the work into worker threads); operations that loop over many configurations, frames or meshes
call :func:`checkpoint` once per item, which raises :class:`WorkCancelled` when the deadline
has passed or the client has disconnected. Outside a request (notebooks, tests of the ops)
there is no token and :func:`checkpoint` costs one context-variable lookup.
"""

from __future__ import annotations

import time
from contextlib import contextmanager
from contextvars import ContextVar
from typing import Iterator

__all__ = ["WorkCancelled", "WorkToken", "checkpoint", "current_token", "work_token"]


class WorkCancelled(Exception):
    """The request's work was stopped: its deadline passed or its client went away."""

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason  # "deadline" or "disconnected"


class WorkToken:
    """When one request's work must stop: ``deadline`` (``time.monotonic()``), or cancelled."""

    __slots__ = ("deadline", "reason")

    def __init__(self, seconds: float | None = None):
        self.deadline = time.monotonic() + seconds if seconds is not None else float("inf")
        self.reason: str | None = None

    def cancel(self, reason: str) -> None:
        if self.reason is None:
            self.reason = reason

    @property
    def remaining(self) -> float:
        return self.deadline - time.monotonic()

    def check(self) -> None:
        if self.reason is None and time.monotonic() > self.deadline:
            self.reason = "deadline"
        if self.reason is not None:
            raise WorkCancelled(self.reason)


_current: ContextVar[WorkToken | None] = ContextVar("clothstrata_work_token", default=None)


def current_token() -> WorkToken | None:
    return _current.get()


def checkpoint() -> None:
    """Raise :class:`WorkCancelled` if the current request's work must stop (else nothing)."""
    token = _current.get()
    if token is not None:
        token.check()


@contextmanager
def work_token(token: WorkToken) -> Iterator[WorkToken]:
    """Run the block under ``token`` (what the API does around a request's work)."""
    reset = _current.set(token)
    try:
        yield token
    finally:
        _current.reset(reset)
