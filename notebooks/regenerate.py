"""Execute the notebooks and keep their outputs: the one command that regenerates them.

    python notebooks/regenerate.py                 # every notebook in this folder
    python notebooks/regenerate.py fleet_calibration plan_a_test
    python notebooks/regenerate.py --quick-only hammer_to_campbell

Each notebook runs twice, top to bottom, in a fresh kernel whose working folder is a
temporary one (what a notebook writes there is thrown away):

1. in its full mode: the executed cells, outputs and all, are what the committed
   ``.ipynb`` holds, so a reader on a repository page sees the results;
2. in its quick mode (``ROTOR_ID_NOTEBOOK_QUICK=1``, what the test suite runs): only the
   key numbers are kept, in the notebook's metadata ``rotor_id.quick_key_numbers``.

The key numbers are the JSON object printed by the code cell tagged ``key-numbers``
(:func:`key_numbers`); ``tests/test_notebooks.py`` checks that a fresh quick run prints the
stored ones, and that every code cell of a committed notebook has been executed. The
notebook file is replaced whole only after both runs succeeded; a failing cell stops the
command with the cell's error and leaves the file as it was.

``--quick-only`` runs the quick mode alone and refreshes only the stored quick key numbers,
keeping the committed cells' outputs: for a change that touches nothing but the quick mode's
own settings (its branch of the first cell's ``QUICK`` switches), where the full run's outputs
still stand. Any other change (the package's results, a cell's code) needs the full regeneration.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import nbformat
from nbclient import NotebookClient

HERE = Path(__file__).resolve().parent
KEY_TAG = "key-numbers"
TIMEOUT_S = 3600


def key_numbers(nb: nbformat.NotebookNode) -> dict:
    """The JSON object printed (last stdout line) by the code cell tagged ``key-numbers``."""
    cells = [c for c in nb.cells if c.cell_type == "code" and KEY_TAG in c.get("metadata", {}).get("tags", [])]
    if len(cells) != 1:
        raise ValueError(f"a notebook needs exactly one code cell tagged {KEY_TAG!r}, found {len(cells)}")
    text = "".join(o.get("text", "") for o in cells[0].get("outputs", []) if o.get("output_type") == "stream" and o.get("name") == "stdout")
    lines = [line for line in text.splitlines() if line.strip()]
    if not lines:
        raise ValueError(f"the {KEY_TAG!r} cell printed nothing: was the notebook executed?")
    return json.loads(lines[-1])


def execute(path: Path, *, quick: bool) -> nbformat.NotebookNode:
    """The notebook at ``path`` executed in a fresh kernel (full or quick mode), in a temporary folder."""
    nb = nbformat.read(path, as_version=4)
    previous = os.environ.get("ROTOR_ID_NOTEBOOK_QUICK")
    os.environ["ROTOR_ID_NOTEBOOK_QUICK"] = "1" if quick else "0"  # the kernel inherits this environment
    try:
        with tempfile.TemporaryDirectory() as tmp:
            NotebookClient(nb, timeout=TIMEOUT_S, kernel_name="python3", resources={"metadata": {"path": tmp}}).execute()
    finally:
        if previous is None:
            os.environ.pop("ROTOR_ID_NOTEBOOK_QUICK", None)
        else:
            os.environ["ROTOR_ID_NOTEBOOK_QUICK"] = previous
    return nb


def _commit() -> str:
    try:
        out = subprocess.run(["git", "-C", str(HERE), "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=True)
        return out.stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def _replace(path: Path, nb: nbformat.NotebookNode) -> None:
    """Write ``nb`` over ``path`` whole (a temporary file beside it, then renamed)."""
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(nbformat.writes(nb), encoding="utf-8")
    os.replace(tmp, path)


def regenerate(path: Path) -> dict:
    """Run ``path`` full and quick, then replace it whole with the full run and the quick key numbers."""
    t0 = time.perf_counter()
    full = execute(path, quick=False)
    t_full = time.perf_counter() - t0
    quick = execute(path, quick=True)
    meta = full.metadata.setdefault("rotor_id", {})
    meta["quick_key_numbers"] = key_numbers(quick)
    meta["executed"] = {"date": datetime.date.today().isoformat(), "commit": _commit(), "seconds": round(t_full, 1)}
    _replace(path, full)
    return {"notebook": path.name, "full_seconds": round(t_full, 1), "key_numbers": key_numbers(full)}


def refresh_quick(path: Path) -> dict:
    """Run ``path`` in its quick mode only and replace the stored quick key numbers (outputs kept)."""
    t0 = time.perf_counter()
    quick = execute(path, quick=True)
    nb = nbformat.read(path, as_version=4)
    meta = nb.metadata.setdefault("rotor_id", {})
    meta["quick_key_numbers"] = key_numbers(quick)
    meta["quick_executed"] = {"date": datetime.date.today().isoformat(), "commit": _commit(),
                              "seconds": round(time.perf_counter() - t0, 1)}
    _replace(path, nb)
    return {"notebook": path.name, "quick_seconds": meta["quick_executed"]["seconds"], "quick_key_numbers": meta["quick_key_numbers"]}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", help="notebook names without .ipynb (default: all in this folder)")
    ap.add_argument("--quick-only", action="store_true",
                    help="run the quick mode only and refresh its stored key numbers (a change to the quick mode's settings alone)")
    args = ap.parse_args(argv)
    paths = [HERE / f"{n.removesuffix('.ipynb')}.ipynb" for n in args.names] or sorted(HERE.glob("*.ipynb"))
    missing = [p.name for p in paths if not p.is_file()]
    if missing:
        print(f"regenerate: no such notebook: {', '.join(missing)}", file=sys.stderr)
        return 2
    for p in paths:
        print(json.dumps(refresh_quick(p) if args.quick_only else regenerate(p), sort_keys=True), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
