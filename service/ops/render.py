"""matplotlib's drawing, where it can be stopped: a figure is rendered (``savefig``) in a child
process when the work runs under a deadline (the API), in this process otherwise (notebooks).

``savefig`` is one long call into matplotlib that never reaches a
:func:`~service.ops.deadline.checkpoint`, holds the GIL most of the time (the event loop's
``/livez`` waits for it) and may grow the heap by hundreds of MB that are not given back. Here
the figure, built in the request's thread (cheap), is pickled to a renderer process; while it
draws, the request's thread checks its deadline every 50 ms, and on a deadline or a client gone
the renderer is killed (SIGKILL) and replaced when next needed. A renderer whose resident size
grew beyond :data:`RECYCLE_RSS` is replaced after its answer, so a large picture's memory goes
back to the system; its address space is capped at :data:`MAX_ADDRESS_SPACE` so a runaway
drawing fails in the renderer, not in the server. A renderer dies with its parent (it reads
its pipe: the parent's end closes), including on ``kill -9``.
"""

from __future__ import annotations

import io
import multiprocessing
import pickle
import threading

from .deadline import checkpoint, current_token

__all__ = ["render_figure", "RECYCLE_RSS", "MAX_ADDRESS_SPACE", "shutdown_renderers"]

#: a renderer whose resident set grew beyond this is replaced after its answer
RECYCLE_RSS = 400 * 1024 * 1024
#: the address space of a renderer (matplotlib fails with MemoryError beyond it)
MAX_ADDRESS_SPACE = 3 * 1024 * 1024 * 1024
_POLL = 0.05

_idle: list["_Renderer"] = []
_lock = threading.Lock()


def _savefig(fig, fmt: str, rc: dict, options: dict) -> bytes:
    import matplotlib

    buf = io.BytesIO()
    with matplotlib.rc_context(rc):
        fig.savefig(buf, format=fmt, **options)
    return buf.getvalue()


def _rss() -> int:
    try:
        with open("/proc/self/statm") as f:
            import os

            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return 0


def _child(conn) -> None:  # pragma: no cover - runs in the renderer process
    try:
        import resource

        resource.setrlimit(resource.RLIMIT_AS, (MAX_ADDRESS_SPACE, MAX_ADDRESS_SPACE))
    except (ImportError, ValueError, OSError):
        pass
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.figure  # noqa: F401 - what unpickling a figure needs, loaded before "ready"

    conn.send_bytes(b"ready")
    while True:
        try:
            job = conn.recv_bytes()
        except (EOFError, OSError):  # the parent is gone
            return
        try:
            fig, fmt, rc, options = pickle.loads(job)
            out = ("ok", _savefig(fig, fmt, rc, options), _rss())
        except MemoryError:
            out = ("memory", "the picture needs more memory than a renderer may use", 0)
        except Exception as exc:  # noqa: BLE001 - the parent raises it as a bug
            out = ("error", f"{type(exc).__name__}: {exc}", 0)
        try:
            conn.send_bytes(pickle.dumps(out))
        except (EOFError, OSError):
            return


class _Renderer:
    def __init__(self):
        ctx = multiprocessing.get_context("spawn")
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_child, args=(child,), name="clothstrata-render", daemon=True)
        self.proc.start()
        child.close()
        self.ready = False

    def wait_ready(self) -> None:
        """Until the renderer has imported matplotlib (seconds on a busy machine), checking the
        deadline: a job is only sent to a renderer that reads it at once."""
        while not self.conn.poll(_POLL):
            checkpoint()
            if not self.proc.is_alive():
                raise RuntimeError("the renderer process died while starting")
        if self.conn.recv_bytes() != b"ready":
            raise RuntimeError("the renderer process did not start")
        self.ready = True

    def kill(self) -> None:
        try:
            self.proc.kill()
            self.proc.join(1)
        except (OSError, ValueError, AssertionError):
            pass
        self.conn.close()


def _take() -> _Renderer:
    with _lock:
        while _idle:
            r = _idle.pop()
            if r.proc.is_alive():
                return r
            r.kill()
    return _Renderer()


def _give(r: _Renderer) -> None:
    with _lock:
        _idle.append(r)


def shutdown_renderers() -> None:
    """Stop the idle renderers (the app's shutdown)."""
    with _lock:
        while _idle:
            _idle.pop().kill()


def render_figure(fig, fmt: str, rc: dict, options: dict) -> bytes:
    """``fig.savefig`` into bytes: in a renderer process under a request's deadline (stopped
    when the deadline passes or the client leaves), in this process otherwise."""
    if current_token() is None:
        return _savefig(fig, fmt, rc, options)
    checkpoint()
    job = pickle.dumps((fig, fmt, rc, options), protocol=pickle.HIGHEST_PROTOCOL)
    r = _take()
    try:
        if not r.ready:
            r.wait_ready()
        r.conn.send_bytes(job)
        while not r.conn.poll(_POLL):
            checkpoint()
            if not r.proc.is_alive():
                raise RuntimeError("the renderer process died")
        kind, value, rss = pickle.loads(r.conn.recv_bytes())
    except BaseException:
        r.kill()
        raise
    if kind == "ok" and rss <= RECYCLE_RSS:
        _give(r)
    else:
        r.kill()
    if kind == "memory":
        from ..core.errors import PayloadTooLarge

        raise PayloadTooLarge(value)
    if kind == "error":
        raise RuntimeError(f"the renderer failed: {value}")
    return value
