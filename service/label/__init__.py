"""Batch labelling of datasets: every frame of mesh files, ``.npz`` or HDF5 trajectories, to
Parquet rows (locally with a process pool, or on a Dask distributed cluster).

See :func:`service.label.run.label` and the ``clothstrata label`` command.
"""

__all__ = ["COLUMNS", "Frames", "label", "read_frames"]


def __getattr__(name: str):
    # lazily: `clothstrata serve` builds the whole parser (the label subcommand's too) and must
    # not import the labelling machinery (numpy, the core, the mesh readers) to do so
    if name in __all__:
        from . import run

        return getattr(run, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
