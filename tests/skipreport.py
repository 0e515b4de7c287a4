"""A loud summary of every skipped test and why, at the end of each pytest run.

A skip is a hole in what was checked: on a fresh clone only the PostgreSQL tests (no server could
be started) and the Docker smoke (no engine) may skip. ``tests/conftest.py`` installs the hook;
``scripts/test`` therefore ends every run with the list, grouped by reason, and the files.
"""

from __future__ import annotations

from collections import defaultdict

__all__ = ["pytest_terminal_summary", "skip_summary"]


def skip_summary(reports) -> list[str]:
    """The lines of the summary: one per reason, with how many tests and which files."""
    by_reason: dict[str, list[str]] = defaultdict(list)
    for report in reports:
        longrepr = report.longrepr
        if isinstance(longrepr, tuple) and len(longrepr) == 3:
            path, _line, reason = longrepr
        else:
            path, reason = report.nodeid.split("::")[0], str(longrepr)
        reason = reason.removeprefix("Skipped: ")
        by_reason[reason].append(str(report.nodeid.split("::")[0] or path))
    lines = []
    for reason, files in sorted(by_reason.items(), key=lambda kv: (-len(kv[1]), kv[0])):
        shown = sorted(set(files))
        lines.append(f"{len(files):4d} x {reason}  ({', '.join(shown[:3])}{', ...' if len(shown) > 3 else ''})")
    return lines


def pytest_terminal_summary(terminalreporter, exitstatus, config):  # noqa: ARG001 - pytest's hook signature
    skipped = [r for r in terminalreporter.stats.get("skipped", []) if getattr(r, "when", "") in ("setup", "call")]
    if not skipped:
        return
    tr = terminalreporter
    tr.write_sep("!", f"SKIPPED {len(skipped)} test{'s' if len(skipped) > 1 else ''}: not checked in this run", red=True, bold=True)
    for line in skip_summary(skipped):
        tr.write_line(line, yellow=True, bold=True)
    tr.write_line("a skip from a missing file or package is a set-up fault, not a pass: fix the set-up "
                  "(only PostgreSQL without a server and Docker without an engine may skip)", yellow=True)
