"""What the benchmark scripts share: the repository on ``sys.path``, and a store to measure.

Imported first by a script run as ``python benchmarks/<name>.py`` (its folder is on the path).
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

__all__ = ["ROOT", "store_url"]


def store_url(url: str | None) -> str:
    """``url`` when it names a database or an existing file; otherwise the n <= 6 store is built
    at that path (or in a new temporary directory) first, and its path is returned."""
    if url and ("://" in url or Path(url).is_file()):
        return url
    from service.store.build import build_store

    path = Path(url) if url else Path(tempfile.mkdtemp(prefix="clothstrata-bench-")) / "clothstrata.sqlite"
    print(f"building the n <= 6 store at {path} ...", flush=True)
    t = time.perf_counter()
    build_store(path, n_max=6, missed_dir=path.parent)
    print(f"  built in {time.perf_counter() - t:.1f} s", flush=True)
    return str(path)
