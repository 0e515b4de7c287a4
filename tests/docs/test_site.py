"""The documentation site builds strictly and offline, and works without the network.

``mkdocs build --strict`` fails on a broken link, a missing anchor, a page left out of the nav,
and a reference (``::: module.name``) that mkdocstrings cannot find. The build runs with every
proxy variable pointing to a closed port, so a plugin that fetched anything would fail it; the
built pages must not load fonts, scripts or stylesheets from anywhere but the site itself.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("site")
    dead = "http://127.0.0.1:9"  # nothing listens on the discard port
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1", "http_proxy": dead, "https_proxy": dead,
           "HTTP_PROXY": dead, "HTTPS_PROXY": dead, "ALL_PROXY": dead, "no_proxy": "", "NO_PROXY": ""}
    run = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(out)],
                         cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout + run.stderr
    return out


def test_every_page_is_built(site):
    for page in ["index", "tutorial", "how-to/softgym", "how-to/mesh-file", "how-to/motion-plan",
                 "how-to/label-dataset", "http-api", "perception", "plans", "meshes", "datasets", "serving",
                 "n7", "benchmarks", "mathematics", "architecture", "reference/python", "cli"]:
        assert (site / f"{page}.html").is_file(), page


def test_the_reference_is_generated_from_docstrings(site):
    html = (site / "reference" / "python.html").read_text()
    for name in ["service.ops.Service", "mesh_distribution", "classify_array", "open_store", "read_mesh", "label"]:
        assert name in html, name
    assert "Every query over a set of stratifications" in html  # Service's own docstring


_EXTERNAL = re.compile(r"""<(?:script|link|img|iframe)\b[^>]*\b(?:src|href)=["'](?:https?:)?//""", re.I)


def test_nothing_is_fetched_from_elsewhere(site):
    for page in site.rglob("*.html"):
        text = page.read_text()
        assert not _EXTERNAL.findall(text), (page, _EXTERNAL.findall(text)[:3])
        assert "fonts.googleapis" not in text and "fonts.gstatic" not in text, page
    for css in site.rglob("*.css"):
        assert "@import url(http" not in css.read_text(errors="replace"), css


def test_no_page_speaks_of_issues():
    for page in [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]:
        text = page.read_text()
        assert not re.search(r"\bissues? ?#?\d+|\bthis issue\b", text, re.I), page


def test_the_files_the_pages_name_exist():
    for page in [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]:
        for path in set(re.findall(r"\b((?:service|tests|benchmarks|scripts|examples|docs)/[\w./-]*\w)", page.read_text())):
            if "<" in path or "*" in path:
                continue
            assert (ROOT / path).exists(), (page.name, path)


def test_every_command_is_in_the_synopses():
    """The CLI's module docstring and the command-line page name every subcommand."""
    import service.cli

    parser = service.cli.build_parser()
    commands = next(a for a in parser._actions if a.dest == "command").choices
    page = (ROOT / "docs" / "cli.md").read_text()
    synopsis = page[page.index("```text") : page.index("```", page.index("```text") + 3)]
    for name in commands:
        assert f"clothstrata {name} " in service.cli.__doc__, name
        assert f"clothstrata {name} " in synopsis, name


def test_the_readme_stays_a_short_guide():
    """The README is what it is, the two commands, a quick start and links (about 200 lines);
    everything else belongs on a page of docs/."""
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) <= 220, f"README.md has {len(lines)} lines: move the details to a page of docs/ and link it"
    for heading in ("## Two commands", "## Quick start", "## Where to read on"):
        assert heading in lines, heading
