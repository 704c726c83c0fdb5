"""The code standard "no function over about 60 lines without a reason", checked on the package.

A function's length is its body's lines, the docstring left out (Returns/Examples sections are
wanted there). Nothing is exempt (:data:`EXEMPT_DIRS` names a folder and the reason, if ever needed).
"""

from __future__ import annotations

import ast
from pathlib import Path

import rotor_id

MAX_BODY_LINES = 60
EXEMPT_DIRS: dict[str, str] = {}


def _long_functions(root: Path, limit: int) -> list[str]:
    out = []
    for path in sorted(root.rglob("*.py")):
        if EXEMPT_DIRS.keys() & set(path.relative_to(root).parts):
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            body = node.body
            if len(body) > 1 and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
                    and isinstance(body[0].value.value, str):
                body = body[1:]
            n = node.end_lineno - body[0].lineno + 1
            if n > limit:
                out.append(f"{path.relative_to(root)}:{node.lineno} {node.name} ({n} lines)")
    return out


def test_the_counter_sees_a_long_function(tmp_path):
    """The check itself: a 61-line body is found, a 60-line one and a long docstring are not."""
    doc = '    """' + "\n".join("doc" for _ in range(100)) + '"""\n'
    (tmp_path / "m.py").write_text(
        "def long():\n" + doc + "    x = 0\n" * 61
        + "def fine():\n" + doc + "    x = 0\n" * 60, encoding="utf-8")
    assert _long_functions(tmp_path, MAX_BODY_LINES) == ["m.py:1 long (61 lines)"]


def test_no_function_over_sixty_lines():
    root = Path(rotor_id.__file__).parent
    assert _long_functions(root, MAX_BODY_LINES) == []
