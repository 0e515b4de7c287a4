"""Batch labelling of datasets: every frame of mesh files, ``.npz`` or HDF5 trajectories, to
Parquet rows (locally with a process pool, or on a Dask distributed cluster).

See :func:`service.label.run.label` and the ``clothstrata label`` command.
"""

from .run import COLUMNS, Frames, label, read_frames

__all__ = ["COLUMNS", "Frames", "label", "read_frames"]
