"""examples/learn_states.ipynb runs top to bottom (simulate -> label -> learn -> predict), from outside the repository."""

from __future__ import annotations

from pathlib import Path

import pytest

NOTEBOOK = Path(__file__).resolve().parents[2] / "examples" / "learn_states.ipynb"


def test_learn_states_executes(store_path_n5, tmp_path, monkeypatch):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    monkeypatch.setenv("CLOTHSTRATA_DATABASE_URL", str(store_path_n5))
    monkeypatch.chdir(tmp_path)
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    outputs = [o for cell in nb.cells if cell.cell_type == "code" for o in cell.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    texts = [o.get("data", {}).get("text/plain", "") for o in outputs] + [o.get("text", "") for o in outputs]
    assert any(t.startswith("(12,") for t in texts)  # 12 poses written
    assert "True" in texts  # the labels are the mesh distribution's
    assert any("l1_model" in t and "accuracy_constant" in t for t in texts)
    assert any("approximate: True" in t for t in texts)
    assert any("image/png" in o.get("data", {}) for o in outputs)
