"""Errors of the store. The CLI turns them into one-line messages, the API into problem+json."""

from __future__ import annotations

__all__ = ["StoreError", "StoreUnavailable", "BuildError", "BuildBusy"]


class StoreError(Exception):
    """Base class of every error the store raises on purpose (bad target, bad parameters...)."""


class StoreUnavailable(StoreError):
    """The store cannot be served: ``kind`` says why, ``reason`` says it in words.

    kinds: ``missing`` (no file / empty database), ``unreachable`` (cannot connect),
    ``schema`` (another schema version), ``incomplete`` (build_info missing or partial),
    ``counts`` (row counts differ from build_info), ``sha256`` (content hash differs),
    ``corrupt`` (SQLite's integrity check of the file fails).
    """

    KINDS = ("missing", "unreachable", "schema", "incomplete", "counts", "sha256", "corrupt")

    def __init__(self, reason: str, kind: str = "missing"):
        super().__init__(reason)
        self.reason = reason
        self.kind = kind


class BuildError(StoreError):
    """The build failed after computing (verification of what was written, I/O)."""


class BuildBusy(StoreError):
    """Another build of the same store is running (raised when the build was told not to wait)."""
