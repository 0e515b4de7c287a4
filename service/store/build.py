"""Building the store: compute every Stratification for n = 3..n_max, verify, write, re-verify.

For SQLite the store is written to ``<name>.tmp-<pid>`` beside the target, in one transaction,
then re-opened read-only and checked (row counts, content sha256, every witness re-checked
with exact integer arithmetic, every array compared with what was built), fsynced and renamed
into place with :func:`os.replace`. Whatever goes wrong, the temporary file is removed and the
previous store is left as it was. For other databases (PostgreSQL) everything, schema
included, is written in one transaction with ``build_info`` last; a reader treats a database
without a complete ``build_info`` as not ready.

The ``paper_missed_n<n>.jsonl`` files are written in full (to temporary names) before the store
is renamed into place or committed, and renamed beside it only after: a failure while writing
them (a full disk) leaves the previous store and its files as they were. A whole build holds
the build lock (:mod:`service.store.locking`), and removes the temporary files of killed builds.

The functions a notebook uses:

- :func:`build_store` -- compute and write (what ``clothstrata build`` runs);
- :func:`compute_stratifications` -- just the core's part, verified;
- :func:`write_store` -- write Stratifications you already have.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import subprocess
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from sqlalchemy import create_engine, delete, event, insert
from sqlalchemy.engine import Connection, Engine
from sqlalchemy.exc import SQLAlchemyError

import service
from service.core.strata.model import Stratification

from . import models as m
from .content import ContentHasher, canonical, content_rows, counts_of, jsonable, orbit_counts_of, tables_from_counts
from .errors import BuildError, StoreError, StoreUnavailable
from .locking import build_lock
from .missed import MissedFiles
from .migrate import upgrade_head
from .paths import display_url, resolve_url, sqlite_path
from .verify import check_witnesses, first_difference

__all__ = [
    "N_MIN",
    "N_MAX",
    "MODES",
    "Progress",
    "build_store",
    "compute_stratifications",
    "compute_orbit_stratifications",
    "FLAT_N_MAX",
    "write_store",
]

N_MIN, N_MAX = 3, 8
#: the largest n stored stratum by stratum (7: compactly); beyond it, by S_n orbits
FLAT_N_MAX = 7
#: the paper's adjacency test (mode "paper") stops at n = 6, as the paper does
PAPER_N_MAX = 6
MODES = ("exact", "paper")

#: progress(stage, done, total), e.g. for a tqdm bar per stage; the stages of one n are
#: named "n=<n> <what>" ("n=6 wall witnesses", "n=6 verify"), then "write", "verify store"
Progress = Callable[[str, int, int], None]
#: notify(message): what a build says while it waits for the lock or cleans up
Notify = Callable[[str], None]


def _noop(stage: str, done: int, total: int) -> None:
    pass


def _quiet(message: str) -> None:
    pass


def _check_parameters(n_max, mode) -> None:
    if isinstance(n_max, bool) or not isinstance(n_max, (int, np.integer)):
        raise StoreError(f"n_max must be an integer from {N_MIN} to {N_MAX}; got {n_max!r}")
    if not N_MIN <= int(n_max) <= N_MAX:
        raise StoreError(f"n_max must be from {N_MIN} to {N_MAX}; got {n_max}")
    if mode not in MODES:
        raise StoreError(f"mode must be one of {', '.join(MODES)}; got {mode!r}")
    if mode == "paper" and int(n_max) > PAPER_N_MAX:
        raise StoreError(f"the paper's adjacency test stops at n = {PAPER_N_MAX}; build n_max={n_max} in exact mode")


# --------------------------------------------------------------------------- computing


def compute_stratifications(
    n_max: int = 6, mode: str = "exact", progress: Progress | None = None
) -> tuple[dict[int, Stratification], dict[str, float]]:
    """Build and verify the Stratification of every n = 3..n_max.

    Returns ``({n: Stratification}, {"build_n<n>": s, "verify_n<n>": s})``. Raises the core's
    ``WitnessError`` if a witness does not re-check.
    """
    _check_parameters(n_max, mode)
    from service.core.build.stratify import build_stratification

    progress = progress or _noop
    strats: dict[int, Stratification] = {}
    timings: dict[str, float] = {}
    for n in range(N_MIN, min(int(n_max), FLAT_N_MAX) + 1):
        t0 = time.perf_counter()
        # build_stratification ends with verify_stratification (exact): the one in-memory check
        s = build_stratification(n, mode=mode, progress=lambda st, d, t, n=n: progress(f"n={n} {st}", d, t))
        progress(f"n={n} verify", 1, 1)
        strats[n] = s
        timings[f"build_n{n}"] = round(time.perf_counter() - t0, 4)
        timings[f"verify_n{n}"] = round(float(s.timings.get("verify", 0.0)), 4)  # inside build_n
    return strats, timings


def compute_orbit_stratifications(n_max: int = 8, progress: Progress | None = None) -> tuple[dict, dict[str, float]]:
    """The n beyond ``FLAT_N_MAX`` up to n_max, each held by its S_n orbits and verified
    (``service.core.build.orbits``): ``({n: OrbitStratification}, {"build_n<n>": s})``."""
    from service.core.build.orbits import build_orbit_stratification

    progress = progress or _noop
    out, timings = {}, {}
    for n in range(FLAT_N_MAX + 1, int(n_max) + 1):
        t0 = time.perf_counter()
        out[n] = build_orbit_stratification(n, progress=lambda st, d, t, n=n: progress(f"n={n} {st}", d, t))
        timings[f"build_n{n}"] = round(time.perf_counter() - t0, 4)
    return out, timings


def build_store(
    url_or_path: str | os.PathLike | None = None,
    n_max: int = 6,
    mode: str = "exact",
    progress: Progress | None = None,
    *,
    missed_dir: str | os.PathLike | None = None,
    wait: bool = True,
    notify: Notify | None = None,
) -> dict:
    """Compute n = 3..n_max in ``mode`` ("exact" or "paper") and write the store.

    ``url_or_path``: a SQLAlchemy URL or a SQLite file path; None is the default store
    (``$CLOTHSTRATA_DATABASE_URL`` or ``./data/clothstrata.sqlite``). Returns the build_info
    dict as stored (plus ``"database_url"`` and ``"paper_missed_files"``, absolute paths).
    While another build of the same store runs, waits for it (``notify`` is told why), or
    raises ``BuildBusy`` with ``wait=False``.
    """
    _check_parameters(n_max, mode)
    url = resolve_url(url_or_path)
    _preflight(url)  # fail fast, before spending the build time
    with build_lock(url, _missed_dir(url, missed_dir), wait=wait, notify=notify):
        t0 = time.perf_counter()
        strats, timings = compute_stratifications(n_max, mode, progress)
        orbit_strats, more = compute_orbit_stratifications(n_max, progress)
        timings.update(more)
        timings["compute"] = round(time.perf_counter() - t0, 4)
        # every witness was just verified by build_stratification: no second check before the
        # write (the written file is still re-verified from disk)
        info = _write_store(
            url, strats, mode=mode, timings=timings, progress=progress, missed_dir=missed_dir, notify=notify,
            checked=True,
            orbit_strats=orbit_strats,
        )
    info["timings"]["total"] = round(time.perf_counter() - t0, 4)  # reported, not stored
    return info


def _missed_dir(url: str, missed_dir) -> Path:
    """Where the paper_missed files go: ``missed_dir``, else beside a SQLite store, else ./data."""
    if missed_dir is not None:
        return Path(missed_dir).absolute()
    target = sqlite_path(url)
    return target.absolute().parent if target is not None else Path("data").absolute()


def _paper_tables() -> tuple[dict, dict]:
    from service.core.build.stratify import PAPER_TABLE1, PAPER_TABLE2

    t1 = {
        str(n): {"strata": a, "adjacencies": b, "degree_set": list(d)}
        for n, (a, b, d) in PAPER_TABLE1.items()
    }
    t2 = {str(n): {"sn": a, "sigma": b} for n, (a, b) in PAPER_TABLE2.items()}
    return t1, t2


def _code_commit() -> str | None:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=Path(__file__).resolve().parent,
            capture_output=True,
            text=True,
            timeout=5,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    if out.returncode != 0:
        return None
    return out.stdout.strip() or None


# --------------------------------------------------------------------------- writing


def _preflight(url: str) -> None:
    """Refuse a target that cannot be written: in-memory SQLite, a directory that cannot be
    created, a database server that does not answer or whose driver is missing."""
    path = sqlite_path(url)
    if path is not None:
        parent = path.absolute().parent
        try:
            parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise StoreError(f"cannot create {parent}: {exc.strerror or exc}") from None
        if path.is_dir():
            raise StoreError(f"{path} is a directory")
        if not os.access(parent, os.W_OK):
            raise StoreError(f"cannot write to {parent}")
        return
    try:
        engine = create_engine(url)
    except (SQLAlchemyError, ImportError) as exc:
        raise StoreUnavailable(f"cannot use {display_url(url)}: {exc}", "unreachable") from None
    try:
        with engine.connect():
            pass
    except SQLAlchemyError as exc:
        msg = str(getattr(exc, "orig", None) or exc).strip().splitlines()
        raise StoreUnavailable(
            f"cannot connect to {display_url(url)}: {msg[0] if msg else type(exc).__name__}", "unreachable"
        ) from None
    finally:
        engine.dispose()


def _sqlite_engine(path: Path) -> Engine:
    engine = create_engine("sqlite:///" + path.as_posix())

    @event.listens_for(engine, "connect")
    def _pragmas(dbapi_conn, _record):  # the temp file is discarded on failure: no journal
        cur = dbapi_conn.cursor()
        cur.execute("PRAGMA journal_mode=MEMORY")
        cur.execute("PRAGMA synchronous=OFF")
        cur.execute("PRAGMA foreign_keys=ON")
        cur.close()

    return engine


def _inserter(conn: Connection, table: str, cols: tuple[str, ...]):
    """A function inserting a list of row tuples with one DB-API executemany.

    The driver's own executemany on plain tuples is several times faster than building
    SQLAlchemy parameter dicts; drivers with another paramstyle go through ``insert()``.
    """
    style = conn.dialect.paramstyle
    q = conn.dialect.identifier_preparer.quote
    if style in ("qmark", "format", "pyformat"):
        mark = "?" if style == "qmark" else "%s"
        sql = (
            f"INSERT INTO {q(table)} ({', '.join(q(c) for c in cols)}) "
            f"VALUES ({', '.join([mark] * len(cols))})"
        )
        return lambda rows: conn.exec_driver_sql(sql, rows)
    t = m.metadata.tables[table]
    return lambda rows: conn.execute(insert(t), [dict(zip(cols, r)) for r in rows])


def _write_content(
    conn: Connection, strats: dict[int, Stratification], progress: Progress, total: int, orbit_strats=None
) -> str:
    """Insert every content row; returns the content sha256 of exactly these rows."""
    inserters = {t: _inserter(conn, t, cols) for t, cols, _ in m.CONTENT_TABLES}
    hasher = ContentHasher()
    done = 0
    progress("write", 0, total)
    spent = {"rows": 0.0, "insert": 0.0, "hash": 0.0}  # where the write's time goes (build_info)
    rows = iter(content_rows(strats, orbit_strats))
    while True:
        t0 = time.perf_counter()
        item = next(rows, None)
        t1 = time.perf_counter()
        spent["rows"] += t1 - t0
        if item is None:
            break
        table, chunk = item
        inserters[table](chunk)
        t2 = time.perf_counter()
        hasher.add_rows(table, chunk)
        spent["hash"] += time.perf_counter() - t2
        spent["insert"] += t2 - t1
        done += len(chunk)
        progress("write", done, total)
    _WRITE_SPLIT.clear()
    _WRITE_SPLIT.update({f"write_{k}": round(v, 4) for k, v in spent.items()})
    return hasher.hexdigest()


#: the split of the last _write_content's time (rows built, inserted, hashed), for build_info
_WRITE_SPLIT: dict[str, float] = {}


def _write_info(conn: Connection, info: dict) -> None:
    rows = [
        {"key": k, "value": json.dumps(jsonable(v), sort_keys=True)}
        for k, v in info.items()
        if k != "complete"
    ]
    conn.execute(insert(m.BuildInfo.__table__), rows)
    # last of all: the marker a reader needs to see before it trusts the rest
    conn.execute(insert(m.BuildInfo.__table__), [{"key": "complete", "value": "true"}])


def _total_rows(counts: dict) -> int:
    return sum(sum(c["rows"].values()) for c in counts.values())


def write_store(
    url_or_path: str | os.PathLike | None,
    strats: dict[int, Stratification],
    *,
    mode: str | None = None,
    timings: dict | None = None,
    progress: Progress | None = None,
    missed_dir: str | os.PathLike | None = None,
    wait: bool = True,
    notify: Notify | None = None,
    orbit_strats: dict | None = None,
) -> dict:
    """Write Stratifications (one per n, same mode) to the store and verify what was written.

    ``orbit_strats``: {n: OrbitStratification} for n above those of ``strats``, stored by orbits.

    Every witness is re-checked (:func:`check_witnesses`) before anything is written, and
    again from the written database. Returns the build_info dict (see :func:`build_store`).
    Holds the build lock meanwhile (``wait``, ``notify``: as for :func:`build_store`).
    """
    url = resolve_url(url_or_path)
    if sqlite_path(url) is not None:
        _preflight(url)
    with build_lock(url, _missed_dir(url, missed_dir), wait=wait, notify=notify):
        return _write_store(
            url, strats, mode=mode, timings=timings, progress=progress, missed_dir=missed_dir, notify=notify,
            orbit_strats=orbit_strats,
        )


def _write_store(url, strats, *, mode, timings, progress, missed_dir, notify, checked: bool = False, orbit_strats=None) -> dict:
    """``checked``: the caller verified every witness of ``strats`` just now (build_store)."""
    t_start = time.perf_counter()
    progress = progress or _noop
    if not strats:
        raise StoreError("nothing to write: no stratifications")
    modes = {s.mode for s in strats.values()}
    if len(modes) != 1 or (mode is not None and modes != {mode}):
        raise StoreError(f"the stratifications must share one mode; got {sorted(modes)}")
    mode = modes.pop()
    for n, s in strats.items():
        if s.n != n:
            raise StoreError(f"stratification for n={n} says n={s.n}")
        if not checked:
            check_witnesses(s)
    t_checked = time.perf_counter()
    target = sqlite_path(url)

    orbit_strats = dict(orbit_strats or {})
    if orbit_strats and min(orbit_strats) <= max(strats):
        raise StoreError("an n held by its orbits must lie above every n stored stratum by stratum")
    counts = counts_of(strats)
    orbit_counts = orbit_counts_of(orbit_strats)
    table1, table2 = tables_from_counts({**counts, **orbit_counts})
    paper1, paper2 = _paper_tables()
    missed = {str(n): s.extra.get("paper_missed") for n, s in strats.items()}
    info = {
        "schema_version": m.SCHEMA_VERSION,
        "code_version": service.__version__,
        "code_commit": _code_commit(),
        "parameters": {
            "n_max": max([*strats, *orbit_strats]), "n_values": sorted(strats), "mode": mode,
            "orbit_n_values": sorted(orbit_strats),
        },
        "counts": counts,
        "orbit_counts": orbit_counts,
        "timings": {
            **(timings or {}),
            "core": {str(n): s.timings for n, s in {**strats, **orbit_strats}.items()},
        },
        "built_at": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "paper_table1": paper1,
        "paper_table2": paper2,
        "table1": table1,
        "table2": table2,
        "extra": {
            str(n): {k: v for k, v in s.extra.items() if k != "paper_missed"}
            for n, s in strats.items()
        },
        "paper_missed": {
            n: {"count": len(v), "file": f"paper_missed_n{n}.jsonl" if v else None}
            for n, v in missed.items()
            if v is not None
        },
    }
    total = _total_rows(counts) + _total_rows(orbit_counts)
    info["timings"]["write_check_witnesses"] = round(t_checked - t_start, 4)
    info["timings"]["write_prepare"] = round(time.perf_counter() - t_checked, 4)
    files = MissedFiles(_missed_dir(url, missed_dir), missed)
    removed = files.remove_stale(target.absolute().name if target is not None else None)
    if removed:
        notify = notify or _quiet
        notify(
            f"removed {len(removed)} temporary file(s) of killed builds "
            f"({sum(size for _, size in removed) / 1e6:.1f} MB): {', '.join(p.name for p, _ in removed)}"
        )
    if target is not None:
        info = _write_sqlite(target, strats, info, progress, total, t_start, files, orbit_strats)
    else:
        info = _write_server(url, strats, info, progress, total, t_start, files, orbit_strats)
    info["database_url"] = display_url(url)
    info["paper_missed_files"] = files.written
    return info


def _finish_info(info: dict, sha: str, t_write: float, t_start: float) -> dict:
    info = dict(info)
    info["content_sha256"] = sha
    info["timings"] = {
        **info["timings"],
        "write": round(t_write, 4),
        **_WRITE_SPLIT,
        "write_store_total": round(time.perf_counter() - t_start, 4),
    }
    info["complete"] = True
    return info


def _verify_written(url: str, strats: dict[int, Stratification], info: dict, progress: Progress, orbit_strats=None) -> float:
    """Re-open what was written read-only and compare everything with what was built."""
    from .read import open_store

    t0 = time.perf_counter()
    ns = sorted(strats)
    reader = open_store(url, verify=True)
    try:
        stored = reader.build_info()
        if stored.get("content_sha256") != info["content_sha256"]:
            raise BuildError("the written content sha256 differs from the computed one")
        for x, n in enumerate(ns):
            progress("verify store", x, len(ns))
            loaded = reader.load(n)
            check_witnesses(loaded)
            diff = first_difference(canonical(strats[n]), loaded)
            if diff is not None:
                raise BuildError(f"n={n}: the stored {diff} differ from what was built")
        progress("verify store", len(ns), len(ns))
        for n, built in sorted((orbit_strats or {}).items()):
            progress(f"verify store n={n}", 0, 1)
            loaded = reader.load_orbits(n)  # re-verified exactly from the stored bytes
            for name, a in built.arrays():
                if not np.array_equal(a, np.asarray(getattr(loaded, name))):
                    raise BuildError(f"n={n}: the stored orbit array {name} differs from what was built")
            progress(f"verify store n={n}", 1, 1)
    finally:
        reader.close()
    return time.perf_counter() - t0


def _fsync(path: Path, directory: bool = False) -> None:
    fd = os.open(path, os.O_RDONLY | (getattr(os, "O_DIRECTORY", 0) if directory else 0))
    try:
        os.fsync(fd)
    except OSError:  # some file systems refuse fsync on directories
        if not directory:
            raise
    finally:
        os.close(fd)


def _write_sqlite(
    target: Path, strats, info: dict, progress: Progress, total: int, t_start: float, files: MissedFiles,
    orbit_strats=None,
) -> dict:
    target = target.absolute()
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_name(f"{target.name}.tmp-{os.getpid()}")
    leftovers = [tmp, tmp.with_name(tmp.name + "-journal")]
    for p in leftovers:
        p.unlink(missing_ok=True)
    engine = None
    try:
        engine = _sqlite_engine(tmp)
        t0 = time.perf_counter()
        with engine.begin() as conn:
            upgrade_head(conn)
            sha = _write_content(conn, strats, progress, total, orbit_strats)
            info = _finish_info(info, sha, time.perf_counter() - t0, t_start)
            _write_info(conn, info)
        engine.dispose()
        engine = None
        t_verify = _verify_written("sqlite:///" + tmp.as_posix(), strats, info, progress, orbit_strats)
        info["timings"]["verify_store"] = round(t_verify, 4)  # reported, not stored
        _fsync(tmp)
        files.prepare()  # in full before the rename: a full disk fails the build here
        os.replace(tmp, target)
        files.commit()  # renames only
        _fsync(target.parent, directory=True)
        return info
    except BaseException:
        if engine is not None:
            engine.dispose()
        for p in leftovers:
            p.unlink(missing_ok=True)
        files.discard()
        raise


def _write_server(
    url: str, strats, info: dict, progress: Progress, total: int, t_start: float, files: MissedFiles,
    orbit_strats=None,
) -> dict:
    try:
        engine = create_engine(url)
    except (SQLAlchemyError, ImportError) as exc:
        raise StoreUnavailable(f"cannot use {display_url(url)}: {exc}", "unreachable") from None
    try:
        try:
            conn = engine.connect()
        except SQLAlchemyError as exc:
            raise StoreUnavailable(
                f"cannot connect to {display_url(url)}: {str(exc).splitlines()[0]}", "unreachable"
            ) from None
        t0 = time.perf_counter()
        try:
            with conn, conn.begin():  # schema and rows in one transaction; build_info last
                upgrade_head(conn)
                for t in reversed(m.metadata.sorted_tables):  # replace a previous build
                    conn.execute(delete(t))
                sha = _write_content(conn, strats, progress, total, orbit_strats)
                info = _finish_info(info, sha, time.perf_counter() - t0, t_start)
                _write_info(conn, info)
                files.prepare()  # in full before the commit
        except BaseException:
            files.discard()
            raise
        try:
            t_verify = _verify_written(url, strats, info, progress, orbit_strats)
        except BaseException:
            files.discard()
            with engine.begin() as conn:  # what was written is wrong: mark it not ready
                conn.execute(delete(m.BuildInfo.__table__))
            raise
        files.commit()
        info["timings"]["verify_store"] = round(t_verify, 4)
        return info
    finally:
        engine.dispose()
