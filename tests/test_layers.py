"""The layers as written: every import of the package, inside functions too, runs down the data flow.

The order is the package docstring's (``src/rotor_id/__init__.py``): a module may import its own
layer and the layers before it, never one after it. ``reference`` (the exact solver) is built
from ``geometry`` alone and must stay independent of the FE code it checks. The imports that
still run up a layer are listed in :data:`KNOWN_UPWARD`, each with the reason it is there; the
list may only shrink: a new upward import fails, and so does an entry that is no longer true
(remove it when its import is gone).
"""

from __future__ import annotations

import ast
import functools
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "rotor_id"

#: Layer ranks, lowest first (the package docstring's order). Equal ranks may import each other.
RANKS = {
    "errors": 0, "_lazy": 0, "text": 0, "parameter": 0, "core_models": 0, "rotor_id": 0, "__version__": 0, "parallel": 0,
    "geometry": 1, "geometry_checks": 1, "value_paths": 1, "geometry_prior": 1, "measured": 3, "io": 4,
    "reference": 5, "fe": 5, "models": 6, "synthetic": 7, "synthetic_frf": 7, "modal": 7,
    "budget": 8, "fit": 9, "discrepancy": 10, "plan": 11,
    "report": 12, "plots": 12, "plots_ema": 12, "plots_plan": 12,
    "paper": 13, "fleet": 14, "export": 15, "cli": 16,
}
#: ``reference`` shares no code with the FE model it is the independent check of.
REFERENCE_MAY_NOT_IMPORT = {"fe", "models", "modal", "fit", "synthetic", "synthetic_frf"}

#: (importing file, imported module) -> why it is still there. Only ever shorter.
KNOWN_UPWARD = {
    # a result's fit_report() is the documented way a user reads it (lmfit's convention; README, notebooks,
    # the CLI's fit and calibrate); the text is report's, so the method imports it on use only
    ("rotor_id/fit/result.py", "rotor_id.report.fit"): "FitResult.fit_report(), imported on use",
    ("rotor_id/fit/joint_result.py", "rotor_id.report.calibration"): "JointResult.fit_report(), imported on use",
}


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "rotor_id"


def _imports(path: Path) -> list[tuple[str, int]]:
    """Every ``rotor_id`` module ``path`` imports, anywhere in it, resolved to absolute names."""
    rel = path.relative_to(SRC.parent).with_suffix("")
    package = ".".join(rel.parts[:-1])
    return _imports_in(path.read_text(encoding="utf-8"), package)


def _imports_in(source: str, package: str) -> list[tuple[str, int]]:
    """``(module, line)`` of every ``rotor_id`` import in ``source`` (a module of ``package``)."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            targets = [target] if node.module else [f"{target}.{a.name}" for a in node.names]
        elif isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        else:
            continue
        found.extend((t, node.lineno) for t in targets if t == "rotor_id" or t.startswith("rotor_id."))
    return found


@functools.cache  # the source tree does not change during a session; parsed once, read by every test
def _edges() -> tuple[tuple[str, str, int], ...]:
    return tuple((str(p.relative_to(SRC.parent)), target, line) for p in sorted(SRC.rglob("*.py")) for target, line in _imports(p))


def test_the_scan_sees_every_kind_of_import():
    """The scanner is not blind to what it must catch: relative, absolute, inside a method."""
    source = (
        "import numpy\nfrom . import mesh\nfrom ..fit import single\nimport rotor_id.modal\n"
        "class A:\n    def f(self):\n        from ..report.fit import format_fit\n"
    )
    assert _imports_in(source, "rotor_id.models") == [
        ("rotor_id.models.mesh", 2), ("rotor_id.fit", 3), ("rotor_id.modal", 4), ("rotor_id.report.fit", 7)]


def test_every_layer_is_ranked():
    unknown = sorted({_layer(t) for _, t, _ in _edges()} | {_layer("rotor_id." + p.stem) for p in SRC.iterdir()
                                                            if p.suffix == ".py" or (p.is_dir() and (p / "__init__.py").exists())})
    unknown = [name for name in unknown if name not in RANKS and name != "__init__"]
    assert not unknown, f"layers without a rank in tests/test_layers.py: {unknown}"


def test_no_import_runs_up_a_layer():
    upward = {}
    for file, target, line in _edges():
        a, b = _layer("rotor_id." + file.split("/", 1)[1].removesuffix(".py").replace("/", ".")), _layer(target)
        if RANKS.get(b, 0) > RANKS.get(a, 0):
            upward.setdefault((file, target), line)
    new = {k: v for k, v in upward.items() if k not in KNOWN_UPWARD}
    gone = [k for k in KNOWN_UPWARD if k not in upward]
    assert not new, "imports that run up a layer: " + "; ".join(f"{f}:{line} imports {t}" for (f, t), line in sorted(new.items()))
    assert not gone, f"listed in KNOWN_UPWARD but no longer there (remove them): {gone}"


@pytest.mark.parametrize("name", sorted(REFERENCE_MAY_NOT_IMPORT))
def test_the_reference_solver_stays_independent(name):
    offending = [f"{f}:{line}" for f, t, line in _edges() if f.startswith("rotor_id/reference/") and _layer(t) == name]
    assert not offending, f"the exact reference imports {name}: {offending}"
