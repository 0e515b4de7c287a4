"""Geometry of points in the plane: sign vectors, exact orientation, frames, chirotopes, cells.

The lowest layer of the core: imports only :mod:`service.core.errors` besides numpy and the
standard library.
"""
