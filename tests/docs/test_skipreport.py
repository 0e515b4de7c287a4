"""Every run ends with a loud list of what it skipped and why (tests/skipreport.py)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

TESTS = Path(__file__).resolve().parents[1]


def test_a_run_says_loudly_what_it_skipped(tmp_path):
    (tmp_path / "conftest.py").write_text("from skipreport import pytest_terminal_summary  # noqa: F401\n")
    (tmp_path / "test_some.py").write_text(
        "import pytest\n"
        "def test_runs():\n    pass\n"
        "@pytest.mark.skipif(True, reason='the example meshes are missing')\n"
        "def test_a():\n    pass\n"
        "@pytest.mark.skipif(True, reason='the example meshes are missing')\n"
        "def test_b():\n    pass\n"
        "def test_c():\n    pytest.skip('no PostgreSQL server')\n"
    )
    env = {**os.environ, "PYTHONPATH": str(TESTS)}
    run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(tmp_path)],
                         cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    out = run.stdout
    assert run.returncode == 0, out + run.stderr
    assert "SKIPPED 3 tests: not checked in this run" in out
    assert "   2 x the example meshes are missing  (test_some.py)" in out
    assert "   1 x no PostgreSQL server  (test_some.py)" in out
    quiet = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-k", "runs", str(tmp_path)],
                           cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert "SKIPPED" not in quiet.stdout
