"""The ``clothstrata label`` subcommand (its parser and what it runs); see :mod:`service.label.run`."""

from __future__ import annotations

import argparse

__all__ = ["add_label_parser", "cmd_label", "add_simulate_parser", "cmd_simulate"]


def _corners(text: str):
    if text in ("auto", "file"):
        return None if text == "file" else "auto"
    try:
        out = [int(x) for x in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError("corners is auto, file, or 4 comma-separated 0-based indices") from None
    if len(out) != 4:
        raise argparse.ArgumentTypeError("corners needs 4 indices")
    return out


def add_label_parser(sub, db) -> None:
    """Add ``label`` to the subcommands (``db`` adds --database-url)."""
    lp = sub.add_parser("label", help="label every frame of mesh files or trajectories into a Parquet file")
    lp.add_argument("inputs", nargs="+", metavar="INPUT", help="mesh files (obj, ply, stl, off, glb, npz, npy), "
                    ".npz or HDF5 trajectories (T x V x 3)")
    lp.add_argument("--out", required=True, metavar="FILE.parquet")
    lp.add_argument("--kind", action="append", default=None, help="state kind (repeatable; default sn)")
    lp.add_argument("--m", action="append", type=int, choices=(5, 6, 7), default=None, help="subset size (repeatable; default 5)")
    lp.add_argument("--corners", type=_corners, default=None, metavar="auto|file|c1,c2,c3,c4",
                    help="default: the corners the file names, else auto")
    lp.add_argument("--tolerance", type=float, default=None, help="relative to the cloth's size (default 1e-5)")
    lp.add_argument("--up", default=None, choices=("z", "y", "x", "-z", "-y", "-x"))
    lp.add_argument("--row-format", default=None, choices=("xy", "xyz", "xyzw"))
    lp.add_argument("--samples", type=int, default=10_000, help="subsets sampled for m = 7 (seeded by the frame)")
    lp.add_argument("--workers", type=int, default=None, help="processes or Dask workers (default: CPU count)")
    lp.add_argument("--scheduler", default=None, metavar="ADDRESS|local",
                    help="run on a Dask distributed scheduler, or a local Dask cluster (default: a process pool)")
    lp.add_argument("--quiet", action="store_true", help="no progress bar")
    db(lp)


def cmd_label(args) -> int:
    from .run import label

    info = label(
        args.inputs, args.out, kinds=args.kind or ["sn"], ms=args.m or [5], corners=args.corners,
        tolerance=args.tolerance, up=args.up, row_format=args.row_format, samples=args.samples,
        workers=args.workers, scheduler=args.scheduler, database_url=args.database_url, progress=not args.quiet,
    )
    if not args.quiet:
        print(f"wrote {info['rows']} rows to {info['out']} ({info['units']} units labelled now)")
    return 0


def _scenarios(text: str) -> list[str]:
    from .simulate import check_scenarios
    from ..core.errors import InvalidInput

    try:
        return check_scenarios(text)
    except InvalidInput as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _positive(what: str, low: int = 1, high: int | None = None):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{what} must be an integer; got {text!r}") from None
        if value < low or (high is not None and value > high):
            raise argparse.ArgumentTypeError(f"{what} must be from {low} to {high}; got {value}" if high
                                             else f"{what} must be >= {low}; got {value}")
        return value

    return parse


def _grid(text: str) -> list[int]:
    try:
        nx, ny = (int(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"grid is NX,NY (vertices along each side); got {text!r}") from None
    if min(nx, ny) < 3 or nx * ny > 20_000:
        raise argparse.ArgumentTypeError(f"grid needs at least 3 vertices a side and at most 20000 in all; got {nx},{ny}")
    return [nx, ny]


def add_simulate_parser(sub, db) -> None:
    """Add ``simulate`` to the subcommands (``db`` adds --database-url)."""
    sp = sub.add_parser("simulate", help="simulate cloth poses, render depth images and label them into a Parquet file")
    sp.add_argument("--scenario", type=_scenarios, required=True, metavar="drop|corner-fold|half-fold|diagonal-fold|flip|crumple[,...]",
                    help="scenarios, comma-separated; episode e runs the (e mod count)-th")
    sp.add_argument("--episodes", type=_positive("episodes"), required=True, metavar="N")
    sp.add_argument("--seed", type=_positive("seed", 0), default=0, metavar="S")
    sp.add_argument("--size", type=_positive("size (pixels)", 1, 1024), default=64, metavar="PX", help="image side in pixels (default 64)")
    sp.add_argument("--out", required=True, metavar="FILE.parquet")
    sp.add_argument("--frames", type=_positive("frames"), default=None, metavar="K",
                    help="a pose every K simulation steps (default: the settled pose of each episode)")
    sp.add_argument("--kind", action="append", default=None,
                    help="state kind (repeatable; default sn and sigma): the first gives labels, counts and the "
                         "zone image, each other K the columns labels_K, counts_K")
    sp.add_argument("--side", type=float, default=None, metavar="METRES", help="the camera window's side (default 0.8)")
    sp.add_argument("--grid", type=_grid, default=None, metavar="NX,NY",
                    help="the cloth's vertex grid (default 37,17: 629 vertices; coarser simulates faster)")
    sp.add_argument("--workers", type=int, default=None, help="processes or Dask workers (default: CPU count)")
    sp.add_argument("--scheduler", default=None, metavar="ADDRESS|local",
                    help="run on a Dask distributed scheduler, or a local Dask cluster (default: a process pool)")
    sp.add_argument("--quiet", action="store_true", help="no progress bar")
    db(sp)


def cmd_simulate(args) -> int:
    from .simulate import simulate

    info = simulate(args.scenario, args.episodes, args.out, seed=args.seed, size=args.size, frames=args.frames,
                    kinds=args.kind or ["sn", "sigma"], side=args.side,
                    params={"grid": args.grid} if args.grid else None, workers=args.workers, scheduler=args.scheduler,
                    database_url=args.database_url, progress=not args.quiet)
    if not args.quiet:
        print(f"wrote {info['rows']} poses of {info['episodes']} episodes to {info['out']}"
              + (f"; {info['unsettled']} did not settle (marked settled = false)" if info["unsettled"] else ""))
    return 0
