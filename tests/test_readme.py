"""The README's Python example runs as written, and its commands match .ci/run."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"


def _blocks(language: str) -> list[str]:
    return re.findall(rf"^```{language}\n(.*?)^```", README.read_text(encoding="utf-8"), flags=re.S | re.M)


def test_readme_python_example_runs(monkeypatch, capsys):
    blocks = _blocks("python")
    assert len(blocks) == 1, "the README should hold exactly one ```python example"
    monkeypatch.chdir(ROOT)  # the example uses paths relative to the repository root
    namespace: dict = {"__name__": "readme_example"}
    exec(compile(blocks[0], str(README), "exec"), namespace)
    modes = namespace["modes"]
    assert modes.n_modes == 4
    assert np.all(np.diff(modes.frequencies_hz) > 0)
    assert namespace["dfdp"].shape == (4, 1)
    assert namespace["w"].shape == (2, 4)
    assert "FEModel('branched'" in capsys.readouterr().out


def test_readme_commands_use_existing_data_and_the_ci_test_command():
    bash = "\n".join(_blocks("bash"))
    main_cmd = next(line for line in bash.splitlines() if "pip install -e . " in line)
    test_cmd = next(line for line in bash.splitlines() if "'.[test]'" in line)
    for token in main_cmd.split():
        if token.startswith("measurements/"):
            assert (ROOT / token).is_file(), f"README refers to {token}, which does not exist"
    pytest_cmd = test_cmd.split("&&")[-1].strip()
    assert pytest_cmd == "python -m pytest -q"
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert pytest_cmd in ci, ".ci/run must run exactly the README's test command"


@pytest.mark.parametrize("code", ["0", "1", "2", "3", "4", "5"])
def test_readme_documents_every_exit_code(code):
    assert re.search(rf"^\| {code} \| ", README.read_text(encoding="utf-8"), flags=re.M)
