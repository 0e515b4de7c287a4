"""examples/quickstart.ipynb runs top to bottom, from outside the repository (nbclient)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

NOTEBOOK = Path(__file__).resolve().parents[2] / "examples" / "quickstart.ipynb"
from example_meshes import MESHES  # noqa: E402  (examples/meshes of the repository)


def test_quickstart_executes(store_path_n6, tmp_path, monkeypatch):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    monkeypatch.setenv("CLOTHSTRATA_DATABASE_URL", str(store_path_n6))
    monkeypatch.chdir(tmp_path)  # a kernel usually starts outside the repository
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    outputs = [o for cell in nb.cells if cell.cell_type == "code" for o in cell.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    texts = [o.get("data", {}).get("text/plain", "") for o in outputs]
    assert any("[0, 612, 628, 16]" in t for t in texts)  # corners "auto" found the file's corners
    assert any(t.startswith("(195000,") for t in texts)  # m = 6: every pair
    assert any("image/svg+xml" in o.get("data", {}) for o in outputs)
    assert os.environ["CLOTHSTRATA_DATABASE_URL"] == str(store_path_n6)
