"""Every code example of the README and the documentation runs as written.

Each page's fenced blocks run in order, in a fresh directory that holds what a fresh clone
has after ``scripts/serve`` (``data/clothstrata.sqlite``, the n <= 6 store of the test session,
and the repository's ``examples/``):

- ``python`` blocks run in one namespace per page (a later block uses an earlier block's
  names); a block's ``#> ...`` lines are what its prints must write, line for line;
- ``bash`` blocks run with ``bash -euo pipefail``, the project's commands on the PATH, and a
  real server behind ``localhost:8000`` (a ``curl`` on the PATH sends it to the test server and
  fails on an answer that is not 2xx);
- any other block must say what it is (``text`` for an answer or a listing), and a ``bash`` or
  ``python`` block that cannot run here (it serves forever, needs Docker or PostgreSQL) says
  why in a ``<!-- not run: ... -->`` comment right above it.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
RUN = ("bash", "python")
SHOWN = ("text",)

_FENCE = re.compile(r"^(\s*)```(\S*)\s*$")
_NOT_RUN = re.compile(r"^\s*<!-- not run: (\S.*?) -->\s*$")


def blocks(path: Path) -> list[dict]:
    """The fenced blocks of a Markdown file: lang, code, line, and the reason it is not run (or None)."""
    lines = path.read_text().split("\n")
    out, i = [], 0
    while i < len(lines):
        m = _FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        indent, lang, start = m.group(1), m.group(2), i
        j = i + 1
        while j < len(lines) and not re.match(rf"^{indent}```\s*$", lines[j]):
            j += 1
        assert j < len(lines), f"{path.name}:{start + 1}: a fence that is never closed"
        code = "\n".join(x[len(indent):] for x in lines[i + 1 : j])
        k = start - 1
        while k >= 0 and not lines[k].strip():
            k -= 1
        reason = _NOT_RUN.match(lines[k]) if k >= 0 else None
        out.append({"lang": lang, "code": code, "line": start + 1, "skip": reason.group(1) if reason else None})
        i = j + 1
    return out


def test_every_block_says_what_it_is():
    for page in PAGES:
        for b in blocks(page):
            where = f"{page.relative_to(ROOT)}:{b['line']}"
            assert b["lang"] in RUN + SHOWN, f"{where}: a ```{b['lang']} block: say bash, python or text"
            assert b["skip"] is None or b["lang"] in RUN, f"{where}: only bash and python blocks are run"


def test_the_pages_have_examples_to_run():
    ran = {p.relative_to(ROOT).as_posix(): sum(b["lang"] in RUN and not b["skip"] for b in blocks(p)) for p in PAGES}
    for page in ["README.md", "docs/tutorial.md", "docs/how-to/softgym.md", "docs/how-to/mesh-file.md",
                 "docs/how-to/motion-plan.md", "docs/how-to/label-dataset.md"]:
        assert ran[page] >= 2, (page, ran[page])


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def server(store_path_n6):
    """A real server (one worker) on the session's n <= 6 store."""
    port = _free_port()
    env = {k: v for k, v in os.environ.items() if not k.startswith("CLOTHSTRATA_")}
    proc = subprocess.Popen(
        [sys.executable, "-c", "import sys; from service.api.server import run, settings_for; "
         "run(settings_for('127.0.0.1', int(sys.argv[1]), sys.argv[2], workers=1))", str(port), str(store_path_n6)],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )
    base = f"127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 60
        while True:
            assert proc.poll() is None, "the server exited"
            try:
                if httpx.get(f"http://{base}/readyz", timeout=1).status_code == 200:
                    break
            except httpx.TransportError:
                pass
            assert time.monotonic() < deadline, "the server did not become ready"
            time.sleep(0.2)
        yield base
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


_CURL = """#!/usr/bin/env bash
# the examples' curl: localhost:8000 is the test server; a non-2xx answer fails the example
args=()
for a in "$@"; do args+=("${a//localhost:8000/%s}"); done
exec %s --fail-with-body --show-error "${args[@]}"
"""


@pytest.fixture
def workdir(tmp_path, store_path_n6, server, monkeypatch):
    """A directory laid out as a fresh clone after `scripts/serve`, with `curl` aimed at the test server."""
    (tmp_path / "data").mkdir()
    shutil.copyfile(store_path_n6, tmp_path / "data" / "clothstrata.sqlite")
    if (ROOT / "examples").is_dir():
        (tmp_path / "examples").symlink_to(ROOT / "examples")
    (tmp_path / ".venv").symlink_to(sys.prefix)  # `.venv/bin/python`, `.venv/bin/clothstrata`
    shim = tmp_path / ".bin"
    shim.mkdir()
    curl = shutil.which("curl")
    assert curl, "the examples need curl (apt-get install curl)"
    (shim / "curl").write_text(_CURL % (server, curl))
    (shim / "curl").chmod(0o755)
    monkeypatch.setenv("PATH", f"{shim}:{Path(sys.executable).parent}:{os.environ['PATH']}")
    monkeypatch.delenv("CLOTHSTRATA_DATABASE_URL", raising=False)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def _expected(code: str) -> list[str]:
    return [line.strip()[3:] for line in code.split("\n") if line.strip().startswith("#> ")]


@pytest.mark.parametrize("page", [p for p in PAGES if any(b["lang"] in RUN and not b["skip"] for b in blocks(p))],
                         ids=lambda p: p.relative_to(ROOT).as_posix())
def test_examples_run(page, workdir):
    namespace: dict = {"__name__": "__main__"}
    for b in blocks(page):
        if b["lang"] not in RUN or b["skip"]:
            continue
        where = f"{page.relative_to(ROOT)}:{b['line']}"
        if b["lang"] == "bash":
            run = subprocess.run(["bash", "-euo", "pipefail", "-c", b["code"]], cwd=workdir, capture_output=True,
                                 text=True, timeout=300)
            assert run.returncode == 0, f"{where}: exit status {run.returncode}\n{run.stdout[-2000:]}\n{run.stderr[-2000:]}"
            continue
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            try:
                exec(compile(b["code"], where, "exec"), namespace)
            except Exception as exc:
                raise AssertionError(f"{where}: {type(exc).__name__}: {exc}") from exc
        want = _expected(b["code"])
        if want:
            assert out.getvalue().rstrip("\n").split("\n") == want, f"{where}: printed\n{out.getvalue()}"
