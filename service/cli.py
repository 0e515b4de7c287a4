"""The ``clothstrata`` command: a thin layer over ``service.store`` (and ``service.api``).

    clothstrata build [--n-max 6] [--adjacency exact|paper] [--database-url URL] [--quiet] [--no-wait]
    clothstrata tables [--database-url URL]
    clothstrata export strata|adjacencies --n N [--database-url URL]
    clothstrata serve [--host 127.0.0.1] [--port 8000] [--workers N] [--database-url URL]
    clothstrata label INPUT... --out FILE.parquet [--kind K]... [--m 5|6|7]... [--corners ...] [--workers N]
    clothstrata simulate --scenario NAME[,...] --episodes N --out FILE.parquet [--seed S] [--size PX]
    clothstrata learn --data DATA.parquet --out MODEL [--test-fraction F] [--seed S]

`clothstrata COMMAND --help` gives every option of a command.

The database defaults to ``$CLOTHSTRATA_DATABASE_URL``, else ``data/clothstrata.sqlite`` under
the current directory. Errors are one line on stderr, ``clothstrata: error: ...``; the exit
status is 2 for bad arguments (and for `serve` on a port already in use) and 1 when the work
itself fails (missing store, unreachable database, a witness that does not check). `serve` on a
store it cannot open (corrupt, PostgreSQL down) still serves: 503 with the reason, and it retries.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence

__all__ = ["main", "format_tables", "build_parser"]

PROG = "clothstrata"


class _UsageError(Exception):
    pass


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage block) raised instead of printed."""

    def error(self, message: str):  # noqa: D401 - argparse API
        raise _UsageError(message)


def _n_points(value: str) -> int:
    try:
        n = int(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer from 3 to 8; got {value!r}") from None
    if not 3 <= n <= 8:
        raise argparse.ArgumentTypeError(f"must be from 3 to 8; got {n}")
    return n


def _port(value: str) -> int:
    try:
        p = int(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer; got {value!r}") from None
    if not 0 <= p <= 65535:
        raise argparse.ArgumentTypeError(f"must be from 0 to 65535; got {p}")
    return p


def _workers(value: str) -> int:
    try:
        w = int(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer; got {value!r}") from None
    if not 1 <= w <= 64:
        raise argparse.ArgumentTypeError(f"must be from 1 to 64; got {w}")
    return w


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog=PROG, description="Certified stratification of Conf_n(R^2) for cloth states.")
    from service import __version__

    p.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    def db(sp):
        sp.add_argument(
            "--database-url",
            metavar="URL",
            default=None,
            help="SQLAlchemy URL or SQLite file (default: $CLOTHSTRATA_DATABASE_URL or "
            "data/clothstrata.sqlite)",
        )

    b = sub.add_parser("build", help="compute, verify and write the store")
    b.add_argument("--n-max", type=_n_points, default=6, metavar="N", help="largest n, 3..8 (default 6; 7 takes minutes and is stored compactly; 8 is stored by its S_n orbits)")
    b.add_argument(
        "--adjacency",
        choices=("exact", "paper"),
        default="exact",
        help="exact: every realisable wall (default); paper: the paper's Algorithm 1",
    )
    b.add_argument("--quiet", action="store_true", help="print nothing but errors")
    b.add_argument(
        "--no-wait", action="store_true", help="fail at once if another build of the store is running (default: wait)"
    )
    db(b)

    t = sub.add_parser("tables", help="print Tables 1 and 2 from an existing store")
    db(t)

    e = sub.add_parser("export", help="write strata or adjacencies of one n as JSON lines")
    e.add_argument("what", choices=("strata", "adjacencies"))
    e.add_argument("--n", type=_n_points, required=True, help="number of points, 3..7")
    db(e)

    s = sub.add_parser("serve", help="serve the HTTP API (builds the store first if missing)")
    s.add_argument("--host", default=None, help="address to listen on (default: $CLOTHSTRATA_HOST or 127.0.0.1)")
    s.add_argument("--port", type=_port, default=None, help="port (default: $CLOTHSTRATA_PORT or 8000)")
    s.add_argument(
        "--workers",
        type=_workers,
        default=None,
        metavar="N",
        help="worker processes (default: $CLOTHSTRATA_WORKERS, else one per CPU, at most 4)",
    )
    db(s)
    from service.label.cli import add_label_parser, add_simulate_parser

    add_label_parser(sub, db)
    add_simulate_parser(sub, db)
    from service.learn.cli import add_learn_parser

    add_learn_parser(sub)
    return p


# ------------------------------------------------------------------------------ output


def format_tables(info: dict) -> str:
    """Tables 1 and 2 of a build_info beside the paper's, each row marked match/differs."""
    ours1, paper1 = info["table1"], info["paper_table1"]
    ours2, paper2 = info["table2"], info["paper_table2"]
    mode = info["parameters"]["mode"]
    lines = [f"Table 1 (adjacency: {mode})", ""]
    head = f"{'n':>2}  {'strata':>13}  {'adjacencies':>13}  {'degree set':<42}  "
    lines += [head + "vs paper", "-" * (len(head) + 8)]
    for n in sorted(ours1, key=int):
        o, p = ours1[n], paper1.get(n)
        deg = ",".join(map(str, o["degree_set"]))
        if p is None:
            lines.append(f"{n:>2}  {o['strata']:>13}  {o['adjacencies']:>13}  {deg:<42}  (no paper value)")
            continue
        pdeg = ",".join(map(str, p["degree_set"]))
        same = o["strata"] == p["strata"] and o["adjacencies"] == p["adjacencies"] and o["degree_set"] == p["degree_set"]
        lines.append(
            f"{n:>2}  {str(o['strata']) + ' / ' + str(p['strata']):>13}  "
            f"{str(o['adjacencies']) + ' / ' + str(p['adjacencies']):>13}  "
            f"{deg + ' / ' + pdeg:<42}  {'match' if same else 'differs'}"
        )
    lines += ["", "Table 2", ""]
    head = f"{'n':>2}  {'S_n-states':>11}  {'sigma*-states':>13}  "
    lines += [head + "vs paper", "-" * (len(head) + 8)]
    for n in sorted(ours2, key=int):
        o, p = ours2[n], paper2.get(n)
        if p is None:
            sigma = "-" if o.get("sigma") is None else o["sigma"]
            lines.append(f"{n:>2}  {o['sn']:>11}  {sigma:>13}  (no paper value)")
            continue
        same = o["sn"] == p["sn"] and o["sigma"] == p["sigma"]
        lines.append(
            f"{n:>2}  {str(o['sn']) + ' / ' + str(p['sn']):>11}  "
            f"{str(o['sigma']) + ' / ' + str(p['sigma']):>13}  {'match' if same else 'differs'}"
        )
    lines += ["", "(ours / paper's)"]
    for n, c in sorted(info.get("orbit_counts", {}).items(), key=lambda kv: int(kv[0])):
        same = "agrees" if c["strata"] == c["strata_by_extension"] else "DIFFERS"
        lines += [
            "",
            f"n = {n} by its S_n orbits: {c['orbits']} orbits; strata {c['strata']} (sum of {n}!/|stabiliser|), "
            f"{c['strata_by_extension']} by extending n = {int(n) - 1} ({same}); adjacencies {c['adjacencies']} "
            f"(from {c['flips']} certified flips of the representatives; {c['refuted_flips']} refuted)",
            "strata by degree: " + ", ".join(f"{d}: {k}" for d, k in sorted(c["degree_counts"].items(), key=lambda kv: int(kv[0]))),
        ]
    missed = {n: v for n, v in info.get("paper_missed", {}).items() if v.get("count")}
    if missed:
        lines.append(
            "adjacencies the paper's test misses: "
            + ", ".join(f"n={n}: {v['count']}" for n, v in sorted(missed.items(), key=lambda kv: int(kv[0])))
        )
    return "\n".join(lines)


class _Bars:
    """Build progress on stderr: one bar per n, one for writing, one for re-verifying the file.

    On a terminal each is a tqdm bar that stays when done (a handful of lines); otherwise (a
    log, a container) each prints one line when it is done.
    """

    _DONE = {"write": "store written", "verify store": "store re-verified as written"}

    def __init__(self, enabled: bool, tty: bool | None = None):
        self.enabled = enabled
        self.tty = sys.stderr.isatty() if tty is None else tty
        self.group = None
        self.bar = None
        self.t0 = 0.0

    def __call__(self, stage: str, done: int, total: int) -> None:
        if not self.enabled:
            return
        group = stage.split(" ", 1)[0] if stage.startswith("n=") else stage
        if group != self.group:
            self.close()
            self.group, self.t0 = group, time.perf_counter()
        if not self.tty:
            return
        if self.bar is None:
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc=stage, unit="", leave=True, file=sys.stderr, dynamic_ncols=True)
        elif self.bar.total != total:
            self.bar.reset(total=total)
        self.bar.set_description_str(stage, refresh=False)
        self.bar.n = done
        self.bar.refresh()

    def close(self) -> None:
        if self.group is None:
            return
        if self.bar is not None:
            self.bar.close()
            self.bar = None
        else:
            what = self._DONE.get(self.group, f"{self.group} computed and verified")
            print(f"{PROG}: {what} ({time.perf_counter() - self.t0:.1f} s)", file=sys.stderr, flush=True)
        self.group = None

    def notify(self, message: str) -> None:
        if self.enabled:
            self.close()
            print(f"{PROG}: {message}", file=sys.stderr, flush=True)


# ------------------------------------------------------------------------------ commands


def _cmd_build(args) -> int:
    from service.store.build import build_store

    bars = _Bars(enabled=not args.quiet)
    try:
        info = build_store(
            args.database_url, n_max=args.n_max, mode=args.adjacency, progress=bars,
            wait=not args.no_wait, notify=bars.notify,
        )
    finally:
        bars.close()
    if args.quiet:
        return 0
    print(
        f"built {info['database_url']} in {info['timings']['total']:.1f} s "
        f"(sha256 {info['content_sha256'][:16]}...)"
    )
    for n, path in sorted(info["paper_missed_files"].items(), key=lambda kv: int(kv[0])):
        print(f"adjacencies the paper's test misses for n={n}: {path}")
    print()
    print(format_tables(info))
    return 0


def _cmd_tables(args) -> int:
    from service.store.read import open_store

    with open_store(args.database_url) as store:
        print(format_tables(store.build_info()))
    return 0


def _rows(witnesses):
    """(index, witness as lists) of every item, materialised a block at a time (n = 7 holds
    its witnesses per orbit: one witness per stratum or adjacency is still printed)."""
    from service.core.strata.model import blocks

    for lo, _hi, w in blocks(witnesses, 20_000):
        yield from enumerate(w.tolist(), start=lo)


def _cmd_export(args) -> int:
    import numpy as np

    from service.core.geometry.signs import decode_many, to_string
    from service.store.read import open_store

    with open_store(args.database_url) as store:
        if args.n in store.orbit_n_values():
            raise _RunError(f"n={args.n} is held by its S_n orbits in this store: there is no per-stratum export of it")
        if args.n not in store.n_values():
            raise _RunError(f"n={args.n} is not in this store (n = {store.n_values()}); rebuild with --n-max {args.n}")
        s = store.load(args.n)
    signs = [to_string(v) for v in decode_many(s.codes, s.n)]
    out = sys.stdout
    dumps = json.JSONEncoder(separators=(",", ":")).encode
    if args.what == "strata":
        labels = {k: {int(c): to_string(v) for c, v in zip(np.unique(lab), decode_many(np.unique(lab), s.n))} for k, lab in s.states.items()}
        for i, w in _rows(s.witnesses):
            out.write(
                dumps(
                    {
                        "signs": signs[i],
                        "witness": w,
                        "states": {k: labels[k][int(lab[i])] for k, lab in s.states.items()},
                    }
                )
                + "\n"
            )
    else:
        from service.core.geometry.signs import triples

        tr = triples(s.n)
        for e, w in _rows(s.edge_witness):
            i, j, k = tr[int(s.edge_triple[e])]
            out.write(
                dumps(
                    {
                        "a": signs[int(s.edge_a[e])],
                        "b": signs[int(s.edge_b[e])],
                        "triple": [i + 1, j + 1, k + 1],
                        "witness": w,
                    }
                )
                + "\n"
            )
    out.flush()
    return 0


def _cmd_serve(args) -> int:
    from service.store.errors import StoreUnavailable
    from service.store.paths import resolve_url
    from service.store.read import open_store

    try:
        from service.api.server import ServeError, bind, run, settings_for
    except ImportError as exc:
        raise _RunError(f"the HTTP service is not available ({exc})") from None
    url = resolve_url(args.database_url)
    settings = settings_for(args.host, args.port, url, workers=args.workers)
    try:
        sock = bind(settings.host, settings.port)  # first: a port in use is one line and status 2
    except ServeError as exc:
        raise _UsageError(str(exc)) from None
    build = False
    try:
        open_store(url, verify=False).close()
    except StoreUnavailable as exc:
        build = exc.kind == "missing"
        if not build:  # corrupt, unreachable, another schema: serve anyway (503 with the reason) and retry
            print(f"{PROG}: warning: the store is unavailable ({exc.kind}); serving 503 and retrying", file=sys.stderr)
    except Exception as exc:  # noqa: BLE001 - whatever a corrupt store raises, the server handles it
        print(f"{PROG}: warning: the store cannot be opened ({type(exc).__name__}); serving 503 and retrying",
              file=sys.stderr)
    if build:
        print(f"{PROG}: no store yet; building it (exact, n <= 6)", file=sys.stderr)
        from service.store.build import build_store

        bars = _Bars(enabled=True)
        try:
            build_store(url, n_max=6, mode="exact", progress=bars, notify=bars.notify)
        except BaseException:
            sock.close()
            raise
        finally:
            bars.close()
    run(settings, sock)
    return 0


class _RunError(Exception):
    pass


def _cmd_label(args) -> int:
    from service.label.cli import cmd_label

    return cmd_label(args)


def _cmd_simulate(args) -> int:
    from service.label.cli import cmd_simulate

    return cmd_simulate(args)


def _cmd_learn(args) -> int:
    from service.learn.cli import cmd_learn

    return cmd_learn(args)


_COMMANDS = {"build": _cmd_build, "tables": _cmd_tables, "export": _cmd_export, "serve": _cmd_serve, "label": _cmd_label,
             "simulate": _cmd_simulate, "learn": _cmd_learn}


def _fail(message: str, status: int) -> int:
    message = " ".join(str(message).split())  # one line, whatever the exception said
    print(f"{PROG}: error: {message}", file=sys.stderr)
    return status


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit status (the console script exits with it)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except _UsageError as exc:
        return _fail(exc, 2)
    from sqlalchemy.exc import SQLAlchemyError

    from service.core.errors import ClothstrataError
    from service.store.errors import StoreError

    try:
        return _COMMANDS[args.command](args)
    except _UsageError as exc:
        return _fail(exc, 2)
    except KeyboardInterrupt:
        return _fail("interrupted", 130)
    except BrokenPipeError:  # e.g. `clothstrata export strata --n 6 | head`
        try:
            sys.stdout = open("/dev/null", "w")  # noqa: SIM115 - silence the flush at exit
        except OSError:
            pass
        return 0
    except (StoreError, ClothstrataError, _RunError) as exc:
        return _fail(exc, 1)
    except SQLAlchemyError as exc:
        return _fail(f"database error: {str(getattr(exc, 'orig', exc) or exc).splitlines()[0]}", 1)
    except ImportError as exc:  # e.g. a database driver that is not installed
        return _fail(f"{exc} (is the database driver installed?)", 1)
    except OSError as exc:
        return _fail(f"{exc.strerror or exc}: {exc.filename}" if exc.filename else str(exc), 1)


if __name__ == "__main__":
    sys.exit(main())
