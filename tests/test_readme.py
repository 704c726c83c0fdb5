"""The README's Python examples run as written, its statements match the code, its commands match .ci/run."""

from __future__ import annotations

import importlib
import re
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"


def _blocks(language: str) -> list[str]:
    """Every fenced block of ``language`` (a line ```` ```language ```` up to the closing fence)."""
    return re.findall(rf"^```{language}[ \t]*\n(.*?)^```", README.read_text(encoding="utf-8"), flags=re.S | re.M)


def _fences() -> list[str]:
    """The language tag of every opening fence (empty for a plain one)."""
    text = README.read_text(encoding="utf-8")
    tags, inside = [], False
    for line in text.splitlines():
        if line.startswith("```"):
            if not inside:
                tags.append(line[3:].strip())
            inside = not inside
    return tags


PYTHON_BLOCKS = _blocks("python")


def test_every_python_block_is_found():
    # a block spelled ```py or ```Python would not run: every Python fence must be ```python
    tags = _fences()
    assert tags.count("python") == len(PYTHON_BLOCKS) >= 2
    assert not [t for t in tags if t != "python" and t.lower().startswith("py")], tags


@pytest.mark.parametrize("index", range(len(PYTHON_BLOCKS)))
def test_readme_python_block_runs(index, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)  # the examples use paths relative to the repository root
    namespace: dict = {"__name__": f"readme_block_{index}"}
    exec(compile(PYTHON_BLOCKS[index], f"{README}:python block {index + 1}", "exec"), namespace)
    assert capsys.readouterr().out  # every example shows its result


def test_first_example_gives_what_its_comments_say(monkeypatch):
    monkeypatch.chdir(ROOT)
    namespace: dict = {"__name__": "readme_block_0"}
    exec(compile(PYTHON_BLOCKS[0], str(README), "exec"), namespace)
    modes = namespace["modes"]
    assert modes.n_modes == 4
    assert np.all(np.diff(modes.frequencies_hz) > 0)
    assert namespace["dfdp"].shape == (4, 1)
    assert namespace["w"].shape == (2, 4)


def test_fit_example_frequencies_are_the_reference_solvers_as_stated():
    """The README's 'measured' frequencies: the exact solver at Kc = 8e10 N/m with the stated perturbations."""
    from rotor_id.io import load_rotor
    from rotor_id.reference import from_rotor, solve_reference

    block = next(b for b in PYTHON_BLOCKS if "fit_rotor" in b)
    listed = [float(v) for v in re.search(r"f_hz = np\.array\(\[([^\]]*)\]\)", block).group(1).split(",")]
    rotor = load_rotor(ROOT / "measurements" / "rotors" / "225IIP.toml")
    exact = np.asarray(solve_reference(from_rotor(rotor, "branched", 8e10), 4).frequencies_hz)
    perturbed = exact * (1 + np.array([0.4, -0.5, 0.3, -0.2]) / 100)
    np.testing.assert_allclose(listed, perturbed, atol=0.05 + 1e-9)  # rounded to 0.1 Hz in the README


def test_stated_default_element_size_is_the_meshs():
    from rotor_id.fe import mesh
    from rotor_id.models.base import ModelOptions

    stated = (f"shaft length / {mesh.DEFAULT_ELEMENTS_ALONG_SHAFT}, and at most core length / "
              f"{mesh.DEFAULT_MIN_CORE_ELEMENTS}")
    assert stated in " ".join(README.read_text(encoding="utf-8").split())
    assert stated in " ".join(ModelOptions.__doc__.split())
    assert stated in " ".join(mesh.rotor_mesh.__doc__.split())


def _resolves(dotted: str) -> bool:
    """``dotted`` names an importable module, or an attribute chain of one."""
    parts = dotted.split(".")
    for k in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:k]))
        except ImportError:
            continue
        try:
            for name in parts[k:]:
                obj = getattr(obj, name)
        except AttributeError:
            return False
        return True
    return False


def test_resolves_refuses_a_missing_module():
    assert _resolves("rotor_id.paper.reproduce.reproduce")
    assert not _resolves("rotor_id.paper.outputs")
    assert not _resolves("rotor_id.fit.batch.no_such_function")


def test_linked_files_and_named_modules_exist():
    text = README.read_text(encoding="utf-8")
    for target in re.findall(r"\]\(([^)#]+)\)", text):
        if "://" not in target:
            assert (ROOT / target).exists(), f"README links to {target}, which does not exist"
    short = {m for m in re.findall(r"`((?:io|fit|modal|models|report|reference|cli)\.[a-z_]+)`", text)}
    for dotted in set(re.findall(r"`(rotor_id(?:\.[A-Za-z_]+)+)", text)) | {f"rotor_id.{m}" for m in short}:
        assert _resolves(dotted), f"README names {dotted}, which does not exist"
    for path in re.findall(r"`((?:src/rotor_id/|cli/|tests/)[\w/]+\.py)`", text):
        full = ROOT / path if not path.startswith("cli/") else ROOT / "src" / "rotor_id" / path
        assert full.is_file(), f"README names {path}, which does not exist"


def test_readme_commands_use_existing_data_and_the_ci_test_command():
    bash = "\n".join(_blocks("bash"))
    main_cmd = next(line for line in bash.splitlines() if "pip install -e . " in line)
    test_cmd = next(line for line in bash.splitlines() if "'.[test]'" in line)
    for token in bash.split():
        if token.startswith("measurements/") and "{" not in token:
            assert (ROOT / token).is_file(), f"README refers to {token}, which does not exist"
    assert "rotor-id reproduce" in main_cmd
    pytest_cmd = test_cmd.split("&&")[-1].strip()
    assert pytest_cmd == "python -m pytest -q -n 2"
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert pytest_cmd in ci, ".ci/run must run exactly the README's test command"


@pytest.mark.parametrize("code", ["0", "1", "2", "3", "4", "5"])
def test_readme_documents_every_exit_code(code):
    assert re.search(rf"^\| {code} \| ", README.read_text(encoding="utf-8"), flags=re.M)
