"""Pool workers that die with their parent, even when it is killed with ``kill -9``.

A ``ProcessPoolExecutor`` worker blocked on its call queue outlives a parent killed without a
chance to clean up. :func:`die_with_parent` (the pool's ``initializer``) asks Linux to SIGKILL
the worker when its parent dies (``prctl(PR_SET_PDEATHSIG)``) and, everywhere, starts a daemon
thread that exits the worker within :data:`WATCH_SECONDS` once the parent process is gone.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time

__all__ = ["die_with_parent", "WATCH_SECONDS"]

WATCH_SECONDS = 0.5
_PR_SET_PDEATHSIG = 1


def _gone(pid: int) -> bool:
    if os.getppid() != pid:
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:
        return False
    return False


def die_with_parent(parent: int) -> None:
    """End this process when process ``parent`` ends (call it first thing in the child)."""
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (OSError, AttributeError):
            pass
    if _gone(parent):  # it died before prctl took effect
        os._exit(1)

    def watch():
        while not _gone(parent):
            time.sleep(WATCH_SECONDS)
        os._exit(1)

    threading.Thread(target=watch, name="clothstrata-parent-watch", daemon=True).start()
