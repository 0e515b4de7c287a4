"""Reading what users have: mesh files (trimesh), ``.npz``/``.npy`` arrays, simulator particles.

See :func:`service.io.meshes.read_mesh`.
"""

from .meshes import FORMATS, MEDIA_TYPES, MeshData, format_of, read_mesh

__all__ = ["FORMATS", "MEDIA_TYPES", "MeshData", "format_of", "read_mesh"]
