"""The notebooks run top to bottom on the bundled data (their own asserts check their claims).

They run in their quick mode (``ROTOR_ID_NOTEBOOK_QUICK=1``, read in each notebook's first
code cell): fewer rotors, the same code paths. The committed notebooks hold the outputs of
their full run (``python notebooks/regenerate.py``), so a reader sees the results, and the
key numbers of a quick run in their metadata: a fresh quick run must print the same ones.
"""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))
NOTEBOOK_TIMEOUT_S = 900
#: Key numbers agree within this relative difference: they come from fits converged to a relative
#: step of 1e-8 or finer, so another machine's rounding moves them by orders of magnitude less;
#: a change of the code's results (a value, a verdict, a count) moves them by far more.
KEY_RTOL = 1e-6

_spec = importlib.util.spec_from_file_location("regenerate", NOTEBOOKS[0].parent / "regenerate.py")
regenerate = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(regenerate)


def _same(a, b) -> bool:
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, float) or isinstance(b, float):
        return isinstance(a, (int, float)) and isinstance(b, (int, float)) and math.isclose(a, b, rel_tol=KEY_RTOL, abs_tol=1e-12)
    return a == b


def test_there_are_notebooks():
    assert any(p.name == "paper_reproduction.ipynb" for p in NOTEBOOKS)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_committed_notebooks_show_their_results(path):
    """Every code cell executed, in order, with the key numbers of the full run and of a quick run kept."""
    nb = nbformat.read(path, as_version=4)
    counts = [c.get("execution_count") for c in nb.cells if c.cell_type == "code"]
    assert None not in counts, f"{path.name}: cells without outputs; run python notebooks/regenerate.py {path.stem}"
    assert counts == sorted(counts), f"{path.name}: cells executed out of order"
    regenerate.key_numbers(nb)  # the full run's, printed by the tagged cell
    assert "quick_key_numbers" in nb.metadata.get("rotor_id", {}), f"{path.name}: no quick key numbers stored"


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_executes(path, tmp_path, monkeypatch):
    nb = nbformat.read(path, as_version=4)
    # a notebook that needs an optional extra names it in its metadata: {"rotor_id": {"requires": {"ross": "ross"}}};
    # looked up, not imported: the kernel imports it (ROSS's import is seconds of CPU, here for nothing)
    for module, extra in nb.metadata.get("rotor_id", {}).get("requires", {}).items():
        if importlib.util.find_spec(module) is None:
            pytest.skip(f"{path.name} needs the optional extra: pip install 'rotor_id[{extra}]'")
    first_code = next(c for c in nb.cells if c.cell_type == "code")
    assert "ROTOR_ID_NOTEBOOK_QUICK" in first_code.source  # every notebook has a quick mode for CI
    monkeypatch.setenv("ROTOR_ID_NOTEBOOK_QUICK", "1")  # the kernel inherits this process's environment
    client = NotebookClient(nb, timeout=NOTEBOOK_TIMEOUT_S, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors
    stored, fresh = nb.metadata["rotor_id"]["quick_key_numbers"], regenerate.key_numbers(nb)
    assert _same(fresh, stored), f"{path.name}: a quick run printed {fresh}, the notebook stores {stored}: regenerate it"
