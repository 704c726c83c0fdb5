"""The notebooks run top to bottom on the bundled data (their own asserts check their claims).

They run in their quick mode (``ROTOR_ID_NOTEBOOK_QUICK=1``, read in each notebook's first
code cell): fewer rotors, the same code paths; the notebooks' text states the full-run figures.
"""

from __future__ import annotations

from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))
NOTEBOOK_TIMEOUT_S = 900


def test_there_are_notebooks():
    assert any(p.name == "paper_reproduction.ipynb" for p in NOTEBOOKS)


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_executes(path, tmp_path, monkeypatch):
    nb = nbformat.read(path, as_version=4)
    # a notebook that needs an optional extra names it in its metadata: {"rotor_id": {"requires": {"ross": "ross"}}}
    for module, extra in nb.metadata.get("rotor_id", {}).get("requires", {}).items():
        pytest.importorskip(module, reason=f"{path.name} needs the optional extra: pip install 'rotor_id[{extra}]'")
    first_code = next(c for c in nb.cells if c.cell_type == "code")
    assert "ROTOR_ID_NOTEBOOK_QUICK" in first_code.source  # every notebook has a quick mode for CI
    monkeypatch.setenv("ROTOR_ID_NOTEBOOK_QUICK", "1")  # the kernel inherits this process's environment
    client = NotebookClient(nb, timeout=NOTEBOOK_TIMEOUT_S, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors
