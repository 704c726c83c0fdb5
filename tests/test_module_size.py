"""The code standard "no module over 450 lines" (a module owns one idea), checked on every module of the package.

A module's length is its physical lines, docstrings and comments included (as ``wc -l`` counts
them). Nothing is exempt: a module that grows past the limit is split by the ideas it holds.
"""

from __future__ import annotations

from pathlib import Path

import rotor_id

MAX_MODULE_LINES = 450


def _long_modules(root: Path, limit: int) -> list[str]:
    out = []
    for path in sorted(root.rglob("*.py")):
        n = len(path.read_text(encoding="utf-8").splitlines())
        if n > limit:
            out.append(f"{path.relative_to(root)} ({n} lines)")
    return out


def test_the_counter_sees_a_long_module(tmp_path):
    """The check itself: a 451-line module is found (in a subpackage too), a 450-line one is not."""
    (tmp_path / "fine.py").write_text("x = 0\n" * 450, encoding="utf-8")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "long.py").write_text('"""doc"""\n' + "# c\n" * 449 + "y = 1", encoding="utf-8")
    assert _long_modules(tmp_path, MAX_MODULE_LINES) == ["sub/long.py (451 lines)"]


def test_no_module_over_450_lines():
    root = Path(rotor_id.__file__).parent
    assert _long_modules(root, MAX_MODULE_LINES) == []
