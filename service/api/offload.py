"""Request bodies under limits, and heavy requests off the event loop.

:class:`BodyGate` (ASGI middleware) reads every request body before the app sees it:

- a declared ``Content-Length`` above ``max_body_bytes`` is refused (413) before a byte is read;
- while the body streams, its size and its number of JSON arrays (``[``, counted at C speed
  on each chunk) are checked: a body holding more arrays than the route can accept points or
  vertices is refused (413) before it is parsed;
- the whole body must arrive within ``body_timeout`` seconds, with no pause longer than
  ``body_idle_timeout`` (408 and the connection is closed);
- small bodies of the routes that are cheap for their size (``inline_paths``) are handled on the
  event loop; every other request with a body runs in :class:`WorkPool`: JSON parsing,
  validation, the work and the serialisation all happen in a worker thread, so the event loop
  keeps answering ``/livez`` and light routes.

:class:`WorkPool` runs the rest of the ASGI app for one request in a worker thread that owns a
private event loop. Plain ``def`` routes run right in that thread (:func:`run_sync`), and the
answer's start and first body part reach the main loop in one hand-off. The request carries a
:class:`~service.ops.deadline.WorkToken`: past ``request_timeout`` the client gets 504 and
the work's next :func:`~service.ops.deadline.checkpoint` stops it; when the client disconnects,
the work is stopped the same way and nothing is sent. With ``max_pending`` heavy requests queued
or running, the next one is refused at once with 503 and ``Retry-After`` (before its body is
read).

Draining (:meth:`WorkPool.drain`, on SIGTERM, see :mod:`service.api.drain`): the requests in
flight keep running until their own deadline or the drain deadline, whichever comes first;
those the drain deadline cuts answer 503 ``shutting-down`` (their work stops at its next
checkpoint), and a request that arrives meanwhile is refused with the same 503 at once.
"""

from __future__ import annotations

import asyncio
import contextvars
import json
import logging
import queue
import threading
import time
from typing import Any

from ..ops.deadline import WorkCancelled, WorkToken, _current as _token_var
from .memory import trim_if_grown
from .problems import PROBLEM_JSON, deadline_response, problem_body

__all__ = ["BodyGate", "WorkPool", "replay", "run_sync", "SHUTDOWN_DETAIL"]

log = logging.getLogger("clothstrata.api")

_NO_BODY = frozenset({"GET", "HEAD", "OPTIONS", "DELETE", "TRACE"})

#: ``inline`` is True in WorkPool threads, whose event loop serves one request at a time
_worker = threading.local()


def run_sync(default):
    """A replacement for ``run_in_threadpool`` (what FastAPI runs a plain ``def`` route with):
    in a WorkPool thread the route is called right there, as that thread's loop has nothing else
    to do; elsewhere ``default`` (anyio's thread pool) as before. Saves two thread hand-offs a
    request."""

    async def run(func, *args, **kwargs):
        if getattr(_worker, "inline", False):
            return func(*args, **kwargs)
        return await default(func, *args, **kwargs)

    return run


async def send_problem(scope, send, slug: str, detail: str, status: int | None = None, headers=(), close=False, **extra):
    """Send a problem+json answer from ASGI middleware."""
    problem = problem_body(scope, slug, detail, status, **extra)
    body = json.dumps(problem).encode()
    head = [(b"content-type", PROBLEM_JSON.encode()), (b"content-length", str(len(body)).encode()), *headers]
    if close:
        head.append((b"connection", b"close"))
    await send({"type": "http.response.start", "status": problem["status"], "headers": head})
    await send({"type": "http.response.body", "body": body})


class _Job:
    """One request handed to a worker thread."""

    __slots__ = ("app", "scope", "body", "send", "loop", "token", "context", "future", "lock", "sending",
                 "abandoned", "body_given", "head", "complete")

    def __init__(self, app, scope, body: bytes, send, loop, token: WorkToken, future: asyncio.Future):
        self.app, self.scope, self.body, self.send, self.loop = app, scope, body, send, loop
        self.token, self.future = token, future
        self.context = contextvars.copy_context()
        self.context.run(_token_var.set, token)
        self.lock = threading.Lock()
        self.sending = False  # the worker has started the response
        self.abandoned = False  # the main loop answered (504) or the client left: drop what the worker sends
        self.body_given = False
        self.head = None  # the response start, sent with the first body message
        self.complete = False  # the whole answer has been sent (the server then reports a "disconnect")

    # the ASGI receive and send of the app inside the worker (run on the worker's own loop)
    async def receive(self) -> dict:
        if not self.body_given:
            self.body_given = True
            return {"type": "http.request", "body": self.body, "more_body": False}
        while self.token.reason is None:
            await asyncio.sleep(0.05)
        return {"type": "http.disconnect"}

    async def forward(self, message: dict) -> None:
        if message["type"] == "http.response.start":  # held: one hand-off for start and body
            self.head = message
            return
        with self.lock:
            if self.abandoned:
                return
            self.sending = True
        messages, self.head = ([self.head, message] if self.head is not None else [message]), None
        asyncio.run_coroutine_threadsafe(self._send_all(messages), self.loop).result()

    async def _send_all(self, messages: list[dict]) -> None:
        for message in messages:
            await self.send(message)
            if message["type"] == "http.response.body" and not message.get("more_body", False):
                self.complete = True


class WorkPool:
    """``threads`` worker threads, each with its own event loop, running heavy requests."""

    def __init__(self, threads: int, max_pending: int, timeout: float, retry_after: int = 1):
        self.threads = threads
        self.max_pending = max_pending
        self.timeout = timeout
        self.retry_after = retry_after
        self.pending = 0  # queued or running; only touched on the main event loop
        self.draining = False
        self._cuts: set[asyncio.Future] = set()  # one per request in flight: set when the drain cuts it
        self._queue: queue.SimpleQueue = queue.SimpleQueue()
        self._workers: list[threading.Thread] = []
        self._start_lock = threading.Lock()

    @property
    def full(self) -> bool:
        return self.pending >= self.max_pending

    def _start(self) -> None:
        with self._start_lock:
            while len(self._workers) < self.threads:
                t = threading.Thread(target=self._work, name=f"clothstrata-work-{len(self._workers)}", daemon=True)
                t.start()
                self._workers.append(t)

    def close(self, wait: float = 5.0) -> None:
        """Stop the worker threads, waiting at most ``wait`` seconds in all (they are daemons:
        one stuck in work that never reaches a checkpoint does not hold the process)."""
        for _ in self._workers:
            self._queue.put(None)
        end = time.monotonic() + wait
        for t in self._workers:
            t.join(timeout=max(end - time.monotonic(), 0))
        self._workers.clear()

    def drain(self, seconds: float) -> None:
        """Refuse new work; cut what is still running after ``seconds`` (call on the main loop)."""
        if self.draining:
            return
        self.draining = True
        log.info("draining: %d heavy requests in flight get up to %g s", self.pending, seconds)
        asyncio.get_running_loop().call_later(seconds, self._cut_all)

    def _cut_all(self) -> None:
        for cut in list(self._cuts):
            if not cut.done():
                cut.set_result(None)

    def _work(self) -> None:
        loop = asyncio.new_event_loop()
        asyncio.set_event_loop(loop)
        _worker.inline = True  # sync routes run right here (see run_sync)
        try:
            while True:
                job = self._queue.get()
                if job is None:
                    return
                error: BaseException | None = None
                if job.token.reason is None:
                    try:
                        coro = job.app(job.scope, job.receive, job.forward)
                        loop.run_until_complete(loop.create_task(coro, context=job.context))
                    except BaseException as exc:  # handed to the main loop, which answers or logs
                        error = exc
                    trim_if_grown()  # a large request's freed heap goes back to the system
                try:
                    job.loop.call_soon_threadsafe(self._finished, job, error)
                except RuntimeError:  # the request's loop is closed (shutdown): nobody waits for it
                    log.debug("work finished after its event loop closed", extra={"path": job.scope.get("path")})
        finally:
            loop.close()

    def _finished(self, job: _Job, error: BaseException | None) -> None:
        self.pending -= 1
        if not job.future.done():
            job.future.set_result(error)

    async def run(self, app, scope, body: bytes, receive, send) -> None:
        """Run ``app`` for this request in a worker; 504 past the deadline; stop if the client leaves."""
        if not self._workers:
            self._start()
        loop = asyncio.get_running_loop()
        future = loop.create_future()
        token = WorkToken(self.timeout)
        job = _Job(app, scope, body, send, loop, token, future)
        self.pending += 1
        self._queue.put(job)
        gone = loop.create_task(_disconnected(receive))
        cut = loop.create_future()
        self._cuts.add(cut)
        try:
            done, _ = await asyncio.wait((future, gone, cut), timeout=max(token.remaining, 0),
                                         return_when=asyncio.FIRST_COMPLETED)
            if future in done:
                error = future.result()
                if error is None:
                    return
                if isinstance(error, WorkCancelled) and not job.sending:
                    return await deadline_response(scope)(scope, receive, send)
                raise error
            reason = "disconnected" if gone in done else "shutdown" if cut in done else "deadline"
            if reason == "disconnected" and job.complete:
                # not a client that left: once the answer is complete the server's receive()
                # says "disconnect" at once, often before the worker thread has reported back
                error = await future
                if error is not None and not isinstance(error, WorkCancelled):
                    raise error
                return
            with job.lock:
                committed = job.sending
                job.abandoned = not committed or reason == "disconnected"
            token.cancel(reason)
            log.warning("work stopped: %s", _STOPPED[reason], extra={"path": scope.get("path"), "reason": reason})
            if reason != "disconnected":
                if committed:  # the answer is already on its way: let it finish
                    error = await future
                    if error is not None and not isinstance(error, WorkCancelled):
                        raise error
                    return
                if reason == "shutdown":
                    return await send_problem(scope, send, "shutting-down", SHUTDOWN_DETAIL, close=True)
                await deadline_response(scope)(scope, receive, send)
        finally:
            gone.cancel()
            self._cuts.discard(cut)


_STOPPED = {"disconnected": "the client disconnected", "deadline": "deadline exceeded",
            "shutdown": "the server is shutting down and the drain time is over"}
#: the detail of a request cut by the drain
SHUTDOWN_DETAIL = "the server is shutting down and could not finish this request in its drain time; retry it"


async def _disconnected(receive) -> None:
    while True:
        message = await receive()
        if message["type"] == "http.disconnect":
            return


class BodyGate:
    """ASGI middleware: body size, array count and time limits; heavy requests to a :class:`WorkPool`."""

    def __init__(
        self,
        app,
        pool: WorkPool,
        max_body_bytes: int,
        body_timeout: float,
        body_idle_timeout: float,
        inline_body_bytes: int = 0,
        inline_paths: frozenset[str] = frozenset(),
        max_arrays: dict[str, tuple[int, str]] | None = None,
    ):
        self.app = app
        self.pool = pool
        self.max_body_bytes = max_body_bytes
        self.body_timeout = body_timeout
        self.body_idle_timeout = body_idle_timeout
        self.inline_body_bytes = inline_body_bytes
        self.inline_paths = inline_paths
        self.max_arrays = max_arrays or {}

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http" or scope["method"] in _NO_BODY:
            return await self.app(scope, receive, send)
        declared = None
        for name, value in scope["headers"]:
            if name == b"content-length":
                try:
                    declared = int(value)
                except ValueError:
                    declared = None
                break
        if declared is not None and declared > self.max_body_bytes:
            return await self._too_large(scope, send, declared)
        path = scope.get("path", "")
        if self.pool.draining:
            return await send_problem(scope, send, "shutting-down", "the server is shutting down; retry the request",
                                      headers=[(b"retry-after", b"1")], close=True)
        inline = path in self.inline_paths and declared is not None and declared <= self.inline_body_bytes
        if not inline and self.pool.full:
            log.warning("overloaded: %d heavy requests pending", self.pool.pending, extra={"path": path})
            return await send_problem(
                scope, send, "overloaded",
                f"{self.pool.pending} heavy requests are queued or running; retry in {self.pool.retry_after} s",
                headers=[(b"retry-after", str(self.pool.retry_after).encode())], close=True,
            )
        body = await self._read(scope, receive, send, path)
        if body is None:
            return
        if inline:
            return await self.app(scope, replay(body, receive), send)
        await self.pool.run(self.app, scope, body, receive, send)

    async def _read(self, scope, receive, send, path: str) -> bytes | None:
        """The whole body, or None after answering (413, 408) or when the client left."""
        limit = self.max_arrays.get(path)
        chunks: list[bytes] = []
        size = arrays = 0
        started = time.monotonic()
        while True:
            wait = min(self.body_idle_timeout, self.body_timeout - (time.monotonic() - started))
            try:
                async with asyncio.timeout(max(wait, 0)):
                    message = await receive()
            except TimeoutError:
                log.warning("body too slow: %d bytes after %.1f s", size, time.monotonic() - started, extra={"path": path})
                await send_problem(
                    scope, send, "request-timeout",
                    f"the body did not arrive in time ({size} bytes after {time.monotonic() - started:.1f} s; "
                    f"the whole body within {self.body_timeout:g} s, no pause over {self.body_idle_timeout:g} s)",
                    close=True,
                )
                return None
            if message["type"] == "http.disconnect":
                return None
            chunk = message.get("body", b"")
            size += len(chunk)
            if size > self.max_body_bytes:
                await self._too_large(scope, send, size, streamed=True)
                return None
            if limit is not None:
                arrays += chunk.count(b"[")
                if arrays > limit[0]:
                    await send_problem(
                        scope, send, "payload-too-large",
                        f"the body holds more than {limit[0]:,} JSON arrays: {limit[1]}; split it into smaller requests",
                        close=True, limit=limit[0],
                    )
                    return None
            chunks.append(chunk)
            if not message.get("more_body", False):
                return chunks[0] if len(chunks) == 1 else b"".join(chunks)

    async def _too_large(self, scope, send, size: int, streamed: bool = False):
        await send_problem(
            scope, send, "payload-too-large",
            f"the body has {'at least ' if streamed else ''}{size} bytes; the limit is {self.max_body_bytes}",
            close=True, limit=self.max_body_bytes,
        )


def replay(body: bytes, receive):
    """An ASGI ``receive`` that gives ``body`` (already read) as one message, then defers to ``receive``."""
    given = False

    async def replay() -> dict[str, Any]:
        nonlocal given
        if not given:
            given = True
            return {"type": "http.request", "body": body, "more_body": False}
        return await receive()

    return replay
