"""The house's layers (pyproject.toml's import-linter contracts) and no import circle anywhere.

grimp, which import-linter builds on, reads every import statement, those inside functions too,
so an import that dodges a circle by being lazy still counts.
"""

import os
import subprocess
import sys
from pathlib import Path

import grimp
import networkx as nx

ROOT = Path(__file__).resolve().parents[1]


def _graph() -> nx.DiGraph:
    sys.path.insert(0, str(ROOT))  # this checkout, whatever the venv installed
    try:
        g = grimp.build_graph("service", cache_dir=None)
    finally:
        sys.path.remove(str(ROOT))
    d = nx.DiGraph()
    for m in g.modules:
        d.add_node(m)
        for t in g.find_modules_directly_imported_by(m):
            d.add_edge(m, t)
    return d


def test_no_module_takes_part_in_an_import_circle():
    d = _graph()
    circles = [sorted(c) for c in nx.strongly_connected_components(d) if len(c) > 1]
    assert circles == [], [nx.find_cycle(d.subgraph(c)) for c in circles]


def test_the_cycle_check_sees_a_lazy_import(tmp_path):
    # the check itself: a circle closed by an import inside a function is found
    pkg = tmp_path / "circ"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from . import b\n")
    (pkg / "b.py").write_text("def f():\n    from . import a\n")
    sys.path.insert(0, str(tmp_path))
    try:
        g = grimp.build_graph("circ", cache_dir=None)
    finally:
        sys.path.remove(str(tmp_path))
    assert g.find_modules_directly_imported_by("circ.b") == {"circ.a"}
    assert g.find_modules_directly_imported_by("circ.a") == {"circ.b"}


def test_layers_hold():
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    r = subprocess.run([str(Path(sys.executable).with_name("lint-imports")), "--no-cache"], cwd=ROOT,
                       capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-2000:]
    assert "3 kept, 0 broken" in r.stdout, r.stdout[-3000:]
