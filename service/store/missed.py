"""The ``paper_missed_n<n>.jsonl`` files of an exact build (the adjacencies the paper's test
misses, with their witnesses), written so that a failure never leaves them out of step with
the store: in full to temporary names before the store is renamed into place (or committed),
renamed beside it only after.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from .content import json_default
from .locking import remove_stale_temporaries

__all__ = ["MissedFiles", "write_jsonl"]


def write_jsonl(path: Path, rows: list) -> None:
    with open(path, "w", encoding="utf-8") as f:
        for r in rows:
            f.write(json.dumps(r, separators=(",", ":"), default=json_default) + "\n")
        f.flush()
        os.fsync(f.fileno())


class MissedFiles:
    """The ``paper_missed_n<n>.jsonl`` files of one build: :meth:`prepare` writes each nonempty
    list to a temporary name, :meth:`commit` renames them into place and removes a stale file
    for an n where this build found none or (paper mode) did not compare, :meth:`discard`
    removes the temporary ones. ``written`` is {n: absolute path} after the commit."""

    def __init__(self, out_dir: Path, missed: dict[str, list | None]):
        self.out_dir = Path(out_dir).absolute()
        self.missed = missed
        self.tmp: dict[str, tuple[Path, Path]] = {}
        self.written: dict[str, str] = {}

    def _path(self, n: str) -> Path:
        return self.out_dir / f"paper_missed_n{n}.jsonl"

    def remove_stale(self, store_name: str | None) -> list[tuple[Path, int]]:
        """Remove the temporary files of killed builds (store and paper_missed) here."""
        def ours(name: str) -> bool:
            return name == store_name or (name.startswith("paper_missed_n") and name.endswith(".jsonl"))

        return remove_stale_temporaries(self.out_dir, ours)

    def prepare(self) -> None:
        for n, rows in self.missed.items():
            if not rows:
                continue
            path = self._path(n)
            tmp = path.with_name(f"{path.name}.tmp-{os.getpid()}")
            self.out_dir.mkdir(parents=True, exist_ok=True)
            self.tmp[n] = (tmp, path)
            write_jsonl(tmp, rows)

    def commit(self) -> None:
        for n, (tmp, path) in self.tmp.items():
            os.replace(tmp, path)
            self.written[n] = str(path)
        self.tmp = {}
        for n, rows in self.missed.items():
            if not rows:
                self._path(n).unlink(missing_ok=True)

    def discard(self) -> None:
        for tmp, _ in self.tmp.values():
            tmp.unlink(missing_ok=True)
        self.tmp = {}
