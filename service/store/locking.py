"""What keeps builds from harming each other: the build lock and stale temporary files.

- :func:`build_lock` is held for the whole of a build. For SQLite it is an ``flock`` on
  ``.clothstrata-build.lock`` in the store's directory (the ``paper_missed_n<n>.jsonl`` files
  are per directory, so two stores in one directory are serialised too); for PostgreSQL it is
  a session advisory lock on the database (``pg_advisory_lock``), plus the same file lock on
  the directory the ``paper_missed`` files go to. A second build waits, after saying so, or
  (``wait=False``) raises :class:`~service.store.errors.BuildBusy`. The lock file holds the
  holder's pid and is removed by its holder when the build ends.
- :func:`remove_stale_temporaries` removes the ``<name>.tmp-<pid>`` files (and their
  ``-journal``) that a killed build left behind, those whose pid is no longer running.
"""

from __future__ import annotations

import errno
import fcntl
import hashlib
import os
import re
from collections.abc import Callable, Iterator
from contextlib import ExitStack, contextmanager
from pathlib import Path

from .errors import BuildBusy, StoreError, StoreUnavailable
from .paths import display_url, resolve_url, sqlite_path

__all__ = ["LOCK_NAME", "PG_LOCK_KEY", "build_lock", "directory_lock", "remove_stale_temporaries", "pid_alive"]

#: the lock file a build holds in the directory it writes to
LOCK_NAME = ".clothstrata-build.lock"
#: the PostgreSQL advisory lock key of a build (a fixed 63-bit number)
PG_LOCK_KEY = int.from_bytes(hashlib.sha256(b"clothstrata build").digest()[:8], "big") >> 1

Notify = Callable[[str], None]
_TMP = re.compile(r"\.tmp-(\d+)(?:-journal)?$")


def _quiet(message: str) -> None:
    pass


def pid_alive(pid: int) -> bool:
    """Whether a process with this pid exists (one we may not signal counts as alive)."""
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _holder(fd: int, default: str) -> tuple[str, str]:
    """(pid, what) the lock file's holder wrote: ``"<pid> <what it builds>"``."""
    try:
        pid, _, what = os.pread(fd, 4096, 0).decode("utf-8", "replace").strip().partition(" ")
    except OSError:
        pid, what = "", ""
    return (pid if pid.isdigit() else "unknown"), (what or default)


@contextmanager
def directory_lock(directory: Path, what: str, *, wait: bool = True, notify: Notify | None = None) -> Iterator[None]:
    """Hold an exclusive ``flock`` on ``directory/.clothstrata-build.lock`` (see module doc);
    ``what`` (the store being built) is written into it for the message a waiter sees."""
    notify = notify or _quiet
    path = Path(directory).absolute() / LOCK_NAME
    while True:
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
        except OSError as exc:
            raise StoreError(f"cannot create the build lock {path}: {exc.strerror or exc}") from None
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError as exc:
                if exc.errno not in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                    raise
                pid, theirs = _holder(fd, what)
                message = f"another build of {theirs} is running (pid {pid}, lock {path})"
                if not wait:
                    raise BuildBusy(message + "; try again when it has finished") from None
                notify(message + "; waiting for it to finish")
                fcntl.flock(fd, fcntl.LOCK_EX)
            # a finishing holder unlinks the file: the one locked must still be the one named
            try:
                current = os.stat(path)
            except FileNotFoundError:
                current = None
            mine = os.fstat(fd)
            if current is not None and (current.st_dev, current.st_ino) == (mine.st_dev, mine.st_ino):
                break
        except BaseException:
            os.close(fd)
            raise
        os.close(fd)
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()} {what}\n".encode(), 0)
        yield
    finally:
        try:
            os.unlink(path)  # still holding it: a waiter sees the file gone and retries
        except OSError:
            pass
        os.close(fd)


@contextmanager
def _pg_lock(url: str, *, wait: bool, notify: Notify) -> Iterator[None]:
    from sqlalchemy import create_engine, text
    from sqlalchemy.exc import SQLAlchemyError

    engine = create_engine(url)
    try:
        try:
            conn = engine.connect().execution_options(isolation_level="AUTOCOMMIT")
        except SQLAlchemyError as exc:
            msg = str(getattr(exc, "orig", None) or exc).strip().splitlines()
            raise StoreUnavailable(
                f"cannot connect to {display_url(url)}: {msg[0] if msg else type(exc).__name__}", "unreachable"
            ) from None
        with conn:
            key = {"k": PG_LOCK_KEY}
            if not conn.execute(text("SELECT pg_try_advisory_lock(:k)"), key).scalar():
                pid = conn.execute(
                    text(
                        "SELECT pid FROM pg_locks WHERE locktype = 'advisory' AND granted "
                        "AND ((classid::bigint << 32) | objid::bigint) = :k LIMIT 1"
                    ),
                    key,
                ).scalar()
                message = (
                    f"another build of {display_url(url)} is running "
                    f"(PostgreSQL backend pid {pid if pid is not None else 'unknown'})"
                )
                if not wait:
                    raise BuildBusy(message + "; try again when it has finished")
                notify(message + "; waiting for it to finish")
                conn.execute(text("SELECT pg_advisory_lock(:k)"), key)
            try:
                yield
            finally:
                try:
                    conn.execute(text("SELECT pg_advisory_unlock(:k)"), key)
                except SQLAlchemyError:
                    pass  # the lock goes with the session anyway
    finally:
        engine.dispose()


@contextmanager
def build_lock(
    url: str | os.PathLike, missed_dir: Path | None = None, *, wait: bool = True, notify: Notify | None = None
) -> Iterator[None]:
    """Hold the build lock of ``url`` (a URL or a SQLite file path), and of ``missed_dir`` (the
    paper_missed files' directory) when it differs from the store's. See the module doc."""
    notify = notify or _quiet
    url = resolve_url(url)
    target = sqlite_path(url)
    with ExitStack() as stack:
        dirs = []
        if target is None:
            stack.enter_context(_pg_lock(url, wait=wait, notify=notify))
        else:
            dirs.append(target.absolute().parent)
        if missed_dir is not None:
            dirs.append(Path(missed_dir).absolute())
        for d in dict.fromkeys(dirs):
            try:
                d.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise StoreError(f"cannot create {d}: {exc.strerror or exc}") from None
            stack.enter_context(directory_lock(d, display_url(url) if target is None else str(target), wait=wait, notify=notify))
        yield


def remove_stale_temporaries(directory: Path, names: Callable[[str], bool]) -> list[tuple[Path, int]]:
    """Remove ``<name>.tmp-<pid>`` (and ``-journal``) files in ``directory`` whose pid is gone
    and whose ``<name>`` satisfies ``names``. Returns [(path, size in bytes)] of those removed."""
    removed = []
    try:
        entries = sorted(os.scandir(directory), key=lambda e: e.name)
    except OSError:
        return removed
    for e in entries:
        m = _TMP.search(e.name)
        if m is None or not names(e.name[: m.start()]) or not e.is_file(follow_symlinks=False):
            continue
        pid = int(m.group(1))
        if pid == os.getpid() or pid_alive(pid):
            continue
        try:
            size = e.stat(follow_symlinks=False).st_size
            os.unlink(e.path)
        except OSError:
            continue
        removed.append((Path(e.path), size))
    return removed
