"""Where the tests find cloth meshes: the repository's own ``examples/meshes`` (always there, so
no test skips for want of them) and, for comparisons only, ``shared/meshes`` beside the
repository when it exists (``SHARED``, None otherwise)."""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MESHES = ROOT / "examples" / "meshes"
SHARED = (ROOT.parent / "shared" / "meshes") if (ROOT.parent / "shared" / "meshes").is_dir() else None
