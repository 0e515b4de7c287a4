"""Read-only access to a built store.

:func:`open_store` opens SQLite with ``file:...?mode=ro`` (nothing can write through it) and
checks, before returning, that the store is servable: the file exists, its schema is the one
this code expects, ``build_info`` is complete, and (``verify=True``, the default) row counts
and the content sha256 agree with ``build_info``. Otherwise it raises :class:`StoreUnavailable`
with a ``kind`` and a reason a service can show in ``/readyz``.

>>> from service.store.read import open_store
>>> open_store("/nonexistent/clothstrata.sqlite")
Traceback (most recent call last):
...
service.store.errors.StoreUnavailable: no store at /nonexistent/clothstrata.sqlite (run `clothstrata build`)
"""

from __future__ import annotations

import json
import os
import sqlite3
from pathlib import Path
from urllib.parse import quote

import numpy as np
from sqlalchemy import create_engine, inspect, select, text
from sqlalchemy.engine import Engine
from sqlalchemy.exc import SQLAlchemyError

from service.core.strata.model import Stratification

from . import models as m
from .compact_read import CompactReads, _array, _points
from .content import ContentHasher
from .errors import StoreUnavailable
from .paths import display_url, resolve_url, sqlite_path

__all__ = ["open_store", "StoreReader", "readonly_sqlite_engine"]


def readonly_sqlite_engine(path: str | os.PathLike) -> Engine:
    """An engine on a SQLite file opened with ``mode=ro``: every write fails.

    Temporary tables and sorts stay in memory (``temp_store=MEMORY``): a reader never writes a
    file, so a read-only root file system (no writable /tmp) serves as well.
    """
    uri = "file:" + quote(Path(path).absolute().as_posix()) + "?mode=ro"

    def connect():
        con = sqlite3.connect(uri, uri=True, check_same_thread=False)
        con.execute("PRAGMA temp_store=MEMORY")
        return con

    # a file URL (not "sqlite://") so SQLAlchemy pools connections as for a file database
    return create_engine("sqlite:///" + Path(path).absolute().as_posix(), creator=connect)


def open_store(url_or_path: str | os.PathLike | None = None, *, verify: bool = True) -> "StoreReader":
    """Open the store read-only; StoreUnavailable if it cannot be served (see module doc).

    ``url_or_path``: a SQLAlchemy URL, a SQLite file path, or None for the default store.
    ``verify=False`` skips the count and sha256 check (:meth:`StoreReader.check` runs it).
    """
    url = resolve_url(url_or_path)
    path = sqlite_path(url)
    if path is not None:
        if not path.is_file():
            raise StoreUnavailable(f"no store at {path} (run `clothstrata build`)", "missing")
        engine = readonly_sqlite_engine(path)
    else:
        try:
            engine = create_engine(url, pool_pre_ping=True)
        except (SQLAlchemyError, ImportError) as exc:
            raise StoreUnavailable(f"cannot use {display_url(url)}: {exc}", "unreachable") from None
    reader = StoreReader(engine, url)
    try:
        reader._open()
        if verify:
            reader.check()
    except BaseException:
        reader.close()
        raise
    return reader


class StoreReader(CompactReads):
    """A verified, read-only view of one store. Thread-safe (one pooled engine)."""

    def __init__(self, engine: Engine, url: str):
        self.engine = engine
        self.url = url
        self._info: dict | None = None

    # ------------------------------------------------------------------ opening, checking

    def _open(self) -> None:
        where = display_url(self.url)
        try:
            with self.engine.connect() as conn:
                names = set(inspect(conn).get_table_names())
                if "alembic_version" not in names:
                    kind = "missing" if not names else "schema"
                    raise StoreUnavailable(f"{where} holds no clothstrata store (no schema)", kind)
                versions = [r[0] for r in conn.execute(text("SELECT version_num FROM alembic_version"))]
                if versions != [m.SCHEMA_VERSION]:
                    raise StoreUnavailable(
                        f"{where} has schema version {', '.join(versions) or 'none'}; "
                        f"this code needs {m.SCHEMA_VERSION} (rebuild the store)",
                        "schema",
                    )
                rows = conn.execute(select(m.BuildInfo.key, m.BuildInfo.value)).all()
        except StoreUnavailable:
            raise
        except SQLAlchemyError as exc:
            raise StoreUnavailable(
                f"cannot read {where}: {str(exc.orig if hasattr(exc, 'orig') else exc).splitlines()[0]}",
                "unreachable",
            ) from None
        info = {}
        for k, v in rows:
            try:
                info[k] = json.loads(v)
            except ValueError:
                raise StoreUnavailable(f"build_info[{k!r}] of {where} is not JSON", "incomplete") from None
        missing = [k for k in m.REQUIRED_INFO_KEYS if k not in info]
        if missing or info.get("complete") is not True:
            raise StoreUnavailable(
                f"the build of {where} is incomplete (build_info lacks {', '.join(missing) or 'complete'})",
                "incomplete",
            )
        if info["schema_version"] != m.SCHEMA_VERSION:
            raise StoreUnavailable(
                f"{where} was built for schema {info['schema_version']}; this code needs {m.SCHEMA_VERSION}",
                "schema",
            )
        self._info = info

    def check(self) -> None:
        """SQLite's ``quick_check`` of the file, then row counts per n and table, and the content
        sha256, against build_info."""
        info = self.build_info()
        where = display_url(self.url)
        if self.engine.dialect.name == "sqlite":
            self._quick_check(where)
        expected = {}
        for n, c in {**info["counts"], **info.get("orbit_counts", {})}.items():
            rows = c.get("rows") or {  # stores written before the compact layout
                "strata": c["strata"],
                "adjacencies": c["adjacencies"],
                "states": sum(c["states"].values()),
                "state_members": c["state_members"],
                "state_adjacencies": c["state_adjacencies"],
            }
            expected.update({(int(n), t): k for t, k in rows.items() if k})
        actual = {key: 0 for key in expected}
        queries = {
            "strata": "SELECT n, COUNT(*) FROM strata GROUP BY n",
            "adjacencies": "SELECT n, COUNT(*) FROM adjacencies GROUP BY n",
            "states": "SELECT n, COUNT(*) FROM states GROUP BY n",
            "state_members": "SELECT n, COUNT(*) FROM state_members GROUP BY n",
            "state_adjacencies": "SELECT s.n, COUNT(*) FROM state_adjacencies a "
            "JOIN states s ON s.id = a.state_a GROUP BY s.n",
            "orbit_witnesses": "SELECT n, COUNT(*) FROM orbit_witnesses GROUP BY n",
            "wall_witnesses": "SELECT n, COUNT(*) FROM wall_witnesses GROUP BY n",
            "arrays": "SELECT n, COUNT(*) FROM arrays GROUP BY n",
        }
        hasher = ContentHasher()
        arrays: dict[int, dict[str, np.ndarray]] = {}
        try:
            with self._connect() as conn:
                for table, q in queries.items():
                    for n, c in conn.execute(text(q)):
                        if int(c):
                            actual[(int(n), table)] = int(c)
                bad = sorted(k for k in set(actual) | set(expected) if actual.get(k) != expected.get(k))
                if bad:
                    n, table = bad[0]
                    raise StoreUnavailable(
                        f"{where}: {table} for n={n} has {actual.get((n, table), 0)} rows, "
                        f"build_info says {expected.get((n, table), 0)}",
                        "counts",
                    )
                for table, cols, order in m.CONTENT_TABLES:
                    q = f"SELECT {', '.join(cols)} FROM {table} ORDER BY {', '.join(order)}"
                    result = conn.exec_driver_sql(q)
                    try:  # the DB-API cursor's plain tuples: no Row objects for 150k rows
                        while chunk := result.cursor.fetchmany(20_000):
                            chunk = [tuple(r) for r in chunk]
                            hasher.add_rows(table, chunk)
                            if table == "arrays":  # kept: load() then uses exactly the hashed bytes
                                for n, _idx, name, dt, shape, data in chunk:
                                    arrays.setdefault(int(n), {})[name] = _array(dt, shape, data)
                    finally:
                        result.close()
        except StoreUnavailable:
            raise
        except SQLAlchemyError as exc:
            raise StoreUnavailable(f"cannot read {where}: {exc}", "unreachable") from None
        if hasher.hexdigest() != info["content_sha256"]:
            raise StoreUnavailable(
                f"{where}: content sha256 {hasher.hexdigest()[:12]}... differs from build_info's "
                f"{str(info['content_sha256'])[:12]}... (the store was modified; rebuild it)",
                "sha256",
            )
        self.__dict__.setdefault("_arrays", {}).update(arrays)

    def _quick_check(self, where: str) -> None:
        """Every page of the file is a well-formed part of its b-trees (a zeroed or torn page
        fails), in one pass over the file; the sha256 check reads only the content rows."""
        try:
            with self.engine.connect() as conn:
                problems = [r[0] for r in conn.exec_driver_sql("PRAGMA quick_check(3)")]
        except SQLAlchemyError as exc:
            problems = [str(getattr(exc, "orig", None) or exc).splitlines()[0]]
        if problems != ["ok"]:
            raise StoreUnavailable(
                f"{where} is corrupt (SQLite integrity check: {'; '.join(problems)}); rebuild it", "corrupt"
            )

    def _connect(self):
        conn = self.engine.connect()
        if self.engine.dialect.name == "postgresql":  # one snapshot for all the queries
            conn = conn.execution_options(isolation_level="REPEATABLE READ")
        return conn

    def close(self) -> None:
        self.engine.dispose()

    def __enter__(self) -> "StoreReader":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ whole stratifications

    def build_info(self) -> dict:
        """The build_info table, JSON-decoded (a copy)."""
        return json.loads(json.dumps(self._info))

    def n_values(self) -> list[int]:
        """The n stored, ascending."""
        return [int(n) for n in self._info["parameters"]["n_values"]]

    def orbit_n_values(self) -> list[int]:
        """The n stored by their S_n orbits (n = 8 with ``clothstrata build --n-max 8``)."""
        return [int(n) for n in self._info["parameters"].get("orbit_n_values", [])]

    def load_orbits(self, n: int, complete: bool = True):
        """The :class:`~service.core.build.orbits.OrbitStratification` of n, re-verified exactly
        (every witness, wall, relabelling and both counts; with ``complete`` also the orbit list
        re-derived from n - 1) the first time it is loaded."""
        from service.core.errors import WitnessError
        from service.core.build.orbits import OrbitStratification, verify_orbit_stratification

        from .content import ORBIT_PREFIX

        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or int(n) not in self.orbit_n_values():
            raise KeyError(f"n={n!r} is not stored by its orbits in this store (build it with `clothstrata build --n-max 8`)")
        n = int(n)
        cache = self.__dict__.setdefault("_orbit_strats", {})
        if n not in cache:
            arrays = {k[len(ORBIT_PREFIX):]: v for k, v in self._compact_arrays(n).items() if k.startswith(ORBIT_PREFIX)}
            c = self._info["orbit_counts"][str(n)]
            try:
                o = OrbitStratification.from_arrays(n, arrays, c["strata_by_extension"], c.get("refuted_flips", 0))
                verify_orbit_stratification(o, complete=complete)
            except (ValueError, WitnessError) as exc:
                raise StoreUnavailable(f"the orbit arrays of n={n} do not verify ({exc})", "incomplete") from None
            cache[n] = o
        return cache[n]

    def _require(self, n: int) -> int:
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or int(n) not in self.n_values():
            raise KeyError(f"n={n!r} is not in this store (n = {self.n_values()})")
        return int(n)

    def is_compact(self, n: int) -> bool:
        """Whether n is stored compactly (orbit witnesses and arrays, see ``service.store.models``)."""
        n = self._require(n)
        return self._info["counts"][str(n)].get("layout") == "compact"

    def load(self, n: int) -> Stratification:
        """The Stratification of n points, arrays exactly as built (edges by (a, b)).

        A compact n (n = 7) comes back with its witnesses held per orbit
        (:class:`~service.core.strata.model.Transported`), as it was built."""
        n = self._require(n)
        if self.is_compact(n):
            cache = self.__dict__.setdefault("_compact", {})
            if n not in cache:
                cache[n] = self._load_compact(n)
            return cache[n]
        info = self._info
        with self._connect() as conn:
            strata = conn.execute(
                text("SELECT code, witness FROM strata WHERE n = :n ORDER BY code"), {"n": n}
            ).all()
            adj = conn.execute(
                text(
                    "SELECT code_a, code_b, triple_pos, middle, wall_witness FROM adjacencies "
                    "WHERE n = :n ORDER BY code_a, code_b"
                ),
                {"n": n},
            ).all()
            members = conn.execute(
                text(
                    "SELECT s.kind, m.code, s.label, s.id FROM state_members m "
                    "JOIN states s ON s.id = m.state_id WHERE s.n = :n ORDER BY s.id, m.code"
                ),
                {"n": n},
            ).all()
        codes = np.asarray([r[0] for r in strata], dtype=np.int64)
        witnesses = _points([r[1] for r in strata], n)
        ca = np.asarray([r[0] for r in adj], dtype=np.int64)
        cb = np.asarray([r[1] for r in adj], dtype=np.int64)
        states: dict[str, np.ndarray] = {}
        if members:
            kinds = [r[0] for r in members]
            order = list(dict.fromkeys(kinds))  # by first state id: build order
            kind_ix = np.asarray([order.index(k) for k in order], dtype=np.int64)
            lookup = {k: i for i, k in enumerate(order)}
            kix = np.fromiter((lookup[k] for k in kinds), dtype=np.int64, count=len(kinds))
            mc = np.searchsorted(codes, np.asarray([r[1] for r in members], dtype=np.int64))
            ml = np.asarray([r[2] for r in members], dtype=np.int64)
            for i in kind_ix.tolist():
                sel = kix == i
                lab = np.full(codes.shape[0], -1, dtype=np.int64)
                lab[mc[sel]] = ml[sel]
                states[order[i]] = lab
        extra = dict(info.get("extra", {}).get(str(n), {}))
        return Stratification(
            n=n,
            mode=info["parameters"]["mode"],
            codes=codes,
            witnesses=witnesses,
            edge_a=np.searchsorted(codes, ca).astype(np.int64),
            edge_b=np.searchsorted(codes, cb).astype(np.int64),
            edge_triple=np.asarray([r[2] for r in adj], dtype=np.int64),
            edge_middle=np.asarray([r[3] - 1 for r in adj], dtype=np.int64),
            edge_witness=_points([r[4] for r in adj], n),
            states=states,
            timings=dict(info.get("timings", {}).get("core", {}).get(str(n), {})),
            extra=extra,
        )

    # ------------------------------------------------------------------ lookups

    def stratum(self, n: int, code: int) -> dict | None:
        """One stratum: ``{"n", "code", "signs", "minus_count", "degree", "witness",
        "states": {kind: {"id", "label", "label_signs", "size"}}}``, or None."""
        n = self._require(n)
        if self.is_compact(n):
            return self._compact_stratum(n, code)
        with self._connect() as conn:
            row = conn.execute(
                text(
                    "SELECT code, signs, minus_count, degree, witness FROM strata "
                    "WHERE n = :n AND code = :code"
                ),
                {"n": n, "code": int(code)},
            ).first()
            if row is None:
                return None
            st = conn.execute(
                text(
                    "SELECT s.kind, s.id, s.label, s.label_signs, s.size FROM state_members m "
                    "JOIN states s ON s.id = m.state_id WHERE m.n = :n AND m.code = :code "
                    "ORDER BY s.id"
                ),
                {"n": n, "code": int(code)},
            ).all()
        return {
            "n": n,
            "code": int(row[0]),
            "signs": row[1],
            "minus_count": int(row[2]),
            "degree": int(row[3]),
            "witness": json.loads(row[4]),
            "states": {
                k: {"id": int(i), "label": int(lab), "label_signs": ls, "size": int(sz)}
                for k, i, lab, ls, sz in st
            },
        }

    def neighbours(self, n: int, code: int) -> list[dict]:
        """Every stratum adjacent to ``code``, by code: ``{"code", "signs", "triple": (i, j, k)
        1-based, "triple_pos", "middle" (1-based), "witness": [[x, y], ...]}``."""
        n = self._require(n)
        if self.is_compact(n):
            return self._compact_neighbours(n, code)
        q = text(
            "SELECT a.code_b, s.signs, a.triple, a.triple_pos, a.middle, a.wall_witness "
            "FROM adjacencies a JOIN strata s ON s.n = a.n AND s.code = a.code_b "
            "WHERE a.n = :n AND a.code_a = :code "
            "UNION ALL "
            "SELECT a.code_a, s.signs, a.triple, a.triple_pos, a.middle, a.wall_witness "
            "FROM adjacencies a JOIN strata s ON s.n = a.n AND s.code = a.code_a "
            "WHERE a.n = :n AND a.code_b = :code "
            "ORDER BY 1"
        )
        with self._connect() as conn:
            rows = conn.execute(q, {"n": n, "code": int(code)}).all()
        return [
            {
                "code": int(c),
                "signs": signs,
                "triple": tuple(int(x) for x in tri.split(",")),
                "triple_pos": int(pos),
                "middle": int(mid),
                "witness": json.loads(w),
            }
            for c, signs, tri, pos, mid, w in rows
        ]

    def states(self, n: int, kind: str) -> list[dict]:
        """The states of one kind, by label: ``{"id", "label", "label_signs", "size"}``."""
        n = self._require(n)
        with self._connect() as conn:
            rows = conn.execute(
                text(
                    "SELECT id, label, label_signs, size FROM states "
                    "WHERE n = :n AND kind = :kind ORDER BY label"
                ),
                {"n": n, "kind": kind},
            ).all()
        return [
            {"id": int(i), "label": int(lab), "label_signs": ls, "size": int(sz)}
            for i, lab, ls, sz in rows
        ]

    def state_kinds(self, n: int) -> list[str]:
        """The state kinds stored for n, in build order."""
        n = self._require(n)
        with self._connect() as conn:
            rows = conn.execute(
                text("SELECT kind, MIN(id) FROM states WHERE n = :n GROUP BY kind ORDER BY 2"),
                {"n": n},
            ).all()
        return [r[0] for r in rows]

    def state_adjacencies(self, n: int, kind: str) -> list[dict]:
        """Adjacent states of one kind (label_a <= label_b; equal labels are self-loops) with the
        number of stratum adjacencies between them: ``{"a", "b", "count"}`` (label codes)."""
        n = self._require(n)
        if self.is_compact(n):
            a = self._compact_arrays(n).get(f"state_adjacencies:{kind}")
            return [] if a is None else [{"a": int(x), "b": int(y), "count": int(c)} for x, y, c in a.tolist()]
        with self._connect() as conn:
            rows = conn.execute(
                text(
                    "SELECT sa.label, sb.label, x.count FROM state_adjacencies x "
                    "JOIN states sa ON sa.id = x.state_a JOIN states sb ON sb.id = x.state_b "
                    "WHERE sa.n = :n AND sa.kind = :kind ORDER BY sa.label, sb.label"
                ),
                {"n": n, "kind": kind},
            ).all()
        return [{"a": int(a), "b": int(b), "count": int(c)} for a, b, c in rows]
