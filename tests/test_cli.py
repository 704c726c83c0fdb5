"""The ``rotor-id`` command line: output formats, exit codes, one-line errors, warnings on stderr."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import rotor_id
from rotor_id import cli
from rotor_id.cli import main

ROTOR_TOML = """\
name = "cli-test"
note = "synthetic test rotor for the CLI tests"

[shaft.material]
youngs_modulus_pa = 2.05e11
poisson_ratio = 0.29
density_kg_m3 = 7850.0

[[shaft.segments]]
length_m = 0.25
outer_diameter_m = 0.065

[[shaft.segments]]
length_m = 0.30
outer_diameter_m = 0.085

[[shaft.segments]]
length_m = 0.25
outer_diameter_m = 0.065

[core]
start_m = 0.28
length_m = 0.24
outer_diameter_m = 0.21
yoke_diameter_m = 0.13
mass_kg = 40.0

[[rings]]
side = "left"
length_m = 0.02
outer_diameter_m = 0.20
mass_kg = 2.0
cg_offset_m = 0.01

[[rings]]
side = "right"
length_m = 0.02
outer_diameter_m = 0.20
mass_kg = 2.0
cg_offset_m = 0.01
"""

BARE_SHAFT_TOML = """\
name = "bare"

[shaft.material]
youngs_modulus_pa = 2.1e11
poisson_ratio = 0.3
density_kg_m3 = 7800.0

[[shaft.segments]]
length_m = 1.0
outer_diameter_m = 0.05
"""

ALL_MODELS = ("shaft", "equivalent", "api684", "unbranched", "branched")


@pytest.fixture
def rotor_file(tmp_path: Path) -> Path:
    path = tmp_path / "rotor.toml"
    path.write_text(ROTOR_TOML)
    return path


def run(capsys, *argv: str) -> tuple[int, str, str]:
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def run_json(capsys, *argv: str) -> dict:
    code, out, err = run(capsys, *argv, "--json")
    assert code == 0, err
    return json.loads(out)


def assert_one_line_error(err: str) -> None:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("rotor-id: error: ")
    assert "Traceback" not in err


# ------------------------------------------------------------------ success
@pytest.mark.parametrize("model", ALL_MODELS)
def test_json_has_the_documented_keys(capsys, rotor_file, model):
    data = run_json(capsys, "modes", rotor_file, "--model", model)
    for key in ("model", "parameter", "frequencies_hz", "rotor", "n_dof", "total_mass_kg", "rotor_id_version"):
        assert key in data
    assert data["model"] == model
    assert data["rotor"] == "cli-test"
    assert data["rotor_id_version"] == rotor_id.__version__
    f = data["frequencies_hz"]
    assert len(f) == 4
    assert all(x > 0 for x in f)
    assert f == sorted(f)
    assert isinstance(data["n_dof"], int) and data["n_dof"] > 0
    assert "positions_m" not in data and "shapes" not in data
    if model in ("shaft", "api684"):
        assert data["parameter"] is None
    else:
        assert set(data["parameter"]) == {"name", "value", "unit"}
    if model != "shaft":  # every core model carries the whole rotor's mass
        assert data["total_mass_kg"] == pytest.approx(rotor_file_mass(), rel=1e-9)


def rotor_file_mass() -> float:
    from rotor_id.io import loads_rotor

    return loads_rotor(ROTOR_TOML).total_mass_kg


@pytest.mark.parametrize(
    ("model", "name", "value", "unit"),
    [("equivalent", "pt", 0.312, "1"), ("unbranched", "E_core", 12.0e9, "Pa"), ("branched", "Kc", 5.1e10, "N/m")],
)
def test_default_parameter_is_the_table5_average(capsys, rotor_file, model, name, value, unit):
    data = run_json(capsys, "modes", rotor_file, "--model", model)
    assert data["parameter"] == {"name": name, "value": pytest.approx(value), "unit": unit}


@pytest.mark.parametrize(
    ("model", "low", "high"), [("branched", "1e8", "1e12"), ("unbranched", "1e9", "1e11"), ("equivalent", "0.05", "0.5")]
)
def test_larger_parameter_gives_higher_first_frequency(capsys, rotor_file, model, low, high):
    f_low = run_json(capsys, "modes", rotor_file, "--model", model, "--param", low)
    f_high = run_json(capsys, "modes", rotor_file, "--model", model, "--param", high)
    assert f_low["parameter"]["value"] == float(low)
    assert f_high["frequencies_hz"][0] > f_low["frequencies_hz"][0]


def test_positions_give_normalised_shapes(capsys, rotor_file):
    positions = ["0", "0.2", "0.4", "0.8"]
    data = run_json(capsys, "modes", rotor_file, "--model", "branched", "--n-modes", "3", "--positions", *positions)
    assert data["positions_m"] == [float(x) for x in positions]
    assert len(data["frequencies_hz"]) == 3
    assert len(data["shapes"]) == 3
    for row in data["shapes"]:
        assert len(row) == len(positions)
        assert max(abs(v) for v in row) == pytest.approx(1.0)


def test_human_table(capsys, rotor_file):
    code, out, err = run(capsys, "modes", rotor_file, "--model", "branched", "--positions", "0", "0.4")
    assert code == 0 and err == ""
    assert "model branched: Kc = 5.1e+10 N/m" in out
    assert "cli-test" in out
    assert "w(x=0.4 m)" in out
    rows = [line.split() for line in out.splitlines() if line.strip()[:1].isdigit() and len(line.split()) == 4]
    assert [int(r[0]) for r in rows] == [1, 2, 3, 4]
    assert [float(r[1]) for r in rows] == sorted(float(r[1]) for r in rows)


def test_element_length_refines_the_mesh(capsys, rotor_file):
    coarse = run_json(capsys, "modes", rotor_file, "--model", "shaft")
    fine = run_json(capsys, "modes", rotor_file, "--model", "shaft", "--element-length", "0.005")
    assert fine["n_dof"] > coarse["n_dof"]
    assert fine["frequencies_hz"][0] == pytest.approx(coarse["frequencies_hz"][0], rel=1e-3)


def test_version(capsys):
    code, out, _ = run(capsys, "--version")
    assert code == 0
    assert out.strip() == f"rotor-id {rotor_id.__version__}"


def test_implausible_value_warns_on_stderr_only(capsys, tmp_path):
    path = tmp_path / "grams.toml"
    path.write_text(BARE_SHAFT_TOML.replace("density_kg_m3 = 7800.0", "density_kg_m3 = 7.8"))
    code, out, err = run(capsys, "modes", path, "--model", "shaft", "--json")
    assert code == 0
    json.loads(out)  # stdout is still exactly one JSON object
    lines = err.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("rotor-id: warning: ")
    assert "density_kg_m3" in lines[0]


# ------------------------------------------------------------------- errors
def test_missing_file_is_bad_input(capsys, tmp_path):
    code, out, err = run(capsys, "modes", tmp_path / "absent.toml", "--model", "branched")
    assert code == 3
    assert out == ""
    assert_one_line_error(err)
    assert "absent.toml" in err


def test_toml_syntax_error_is_bad_input(capsys, tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text(ROTOR_TOML.replace("mass_kg = 40.0", "mass_kg = = 40.0"))
    code, out, err = run(capsys, "modes", path, "--model", "branched", "--json")
    assert code == 3
    assert out == ""
    assert_one_line_error(err)
    assert "broken.toml" in err


def test_invalid_value_is_bad_input_naming_the_key(capsys, tmp_path):
    path = tmp_path / "negative.toml"
    path.write_text(ROTOR_TOML.replace("length_m = 0.24", "length_m = -0.24"))
    code, _, err = run(capsys, "modes", path, "--model", "branched")
    assert code == 3
    assert_one_line_error(err)
    assert "core.length_m" in err


def test_core_model_on_a_rotor_without_core_is_bad_input(capsys, tmp_path):
    path = tmp_path / "bare.toml"
    path.write_text(BARE_SHAFT_TOML)
    code, _, err = run(capsys, "modes", path, "--model", "branched")
    assert code == 3
    assert_one_line_error(err)


def test_position_off_the_shaft_is_bad_input(capsys, rotor_file):
    code, out, err = run(capsys, "modes", rotor_file, "--model", "shaft", "--positions", "0.1", "5.0")
    assert code == 3 and out == ""
    assert_one_line_error(err)
    assert "--positions" in err


@pytest.mark.parametrize(
    ("model", "param"), [("branched", "1e20"), ("branched", "-1"), ("unbranched", "1e3"), ("equivalent", "1.5")]
)
def test_param_out_of_bounds_is_a_model_error(capsys, rotor_file, model, param):
    code, out, err = run(capsys, "modes", rotor_file, "--model", model, "--param", param)
    assert code == 4 and out == ""
    assert_one_line_error(err)
    assert "bounds" in err


def test_bounds_are_printed_as_a_person_reads_them(capsys, rotor_file):
    # the branched model's Kc range is 1e6 to 1e15 N/m (rotor_id.models.branched)
    code, _, err = run(capsys, "modes", rotor_file, "--model", "branched", "--param", "1e20")
    assert code == 4
    assert "Kc = 1e+20 N/m is outside its bounds 1e+06 .. 1e+15 N/m" in err
    assert "1000000.0" not in err


def test_a_segment_is_named_from_1_as_in_uncertainty_paths(capsys, tmp_path):
    path = tmp_path / "r.toml"
    path.write_text(BARE_SHAFT_TOML.replace("length_m = ", "length_m = -", 1))
    code, _, err = run(capsys, "modes", path, "--model", "shaft")
    assert code == 3 and "shaft.segments.1.length_m: must be positive" in err


@pytest.mark.parametrize("model", ["shaft", "api684"])
def test_param_for_a_parameter_free_model_is_a_model_error(capsys, rotor_file, model):
    code, out, err = run(capsys, "modes", rotor_file, "--model", model, "--param", "0.3")
    assert code == 4 and out == ""
    assert_one_line_error(err)
    assert "no free parameter" in err


@pytest.mark.parametrize(
    "argv",
    [
        [],
        ["modes"],
        ["modes", "r.toml"],
        ["modes", "r.toml", "--model", "nonsense"],
        ["modes", "r.toml", "--model", "branched", "--param", "abc"],
        ["modes", "r.toml", "--model", "branched", "--n-modes", "0"],
        ["modes", "r.toml", "--model", "branched", "--element-length", "-1"],
        ["frobnicate"],
    ],
)
def test_usage_errors_exit_2(capsys, argv):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert "usage:" in err
    assert "Traceback" not in err


def test_debug_shows_the_traceback(capsys, rotor_file):
    code, _, err = run(capsys, "--debug", "modes", rotor_file, "--model", "branched", "--param", "1e20")
    assert code == 4
    assert "Traceback" in err
    assert err.strip().splitlines()[-1].startswith("rotor-id: error: ")


def test_unexpected_exception_is_an_internal_error(capsys, rotor_file, monkeypatch):
    def boom(*args, **kwargs):
        raise RuntimeError("simulated bug\nover two lines")

    import rotor_id.modal.table

    monkeypatch.setattr(rotor_id.modal.table, "modes_table", boom)
    code, out, err = run(capsys, "modes", rotor_file, "--model", "branched")
    assert code == 1 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err
    assert lines[0].startswith("rotor-id: internal error: RuntimeError: simulated bug over two lines")


def test_cli_choices_match_the_library():
    """The CLI keeps its choices as constants (so --version needs no CasADi); they must be the library's."""
    from rotor_id.cli import _common, calibrate as cal_cmd, fit as fit_cmd
    from rotor_id.fit.joint import OBJECTIVES
    from rotor_id.fit.single import SOLVERS
    from rotor_id.models import MODEL_NAMES

    assert _common.MODEL_CHOICES == MODEL_NAMES
    assert set(_common.FIT_MODEL_CHOICES) == {n for n in MODEL_NAMES if n not in ("shaft", "api684")}
    assert tuple(fit_cmd.SOLVER_CHOICES) == tuple(SOLVERS)
    assert tuple(cal_cmd.OBJECTIVE_CHOICES) == tuple(OBJECTIVES)


def test_version_imports_no_heavy_library():
    """``rotor-id --version`` and ``--help`` import none of the numerical libraries (not even NumPy)."""
    import subprocess

    code = ("import sys, rotor_id.cli as c; c.build_parser(); "
            "print(sorted(m for m in ('numpy', 'casadi', 'scipy', 'cvxpy', 'pandas', 'matplotlib', 'tqdm', 'distributed') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_calibrate_plan_and_reproduce_import_neither_cvxpy_nor_scipy_stats_nor_pandas():
    """cvxpy (the minimax objective's, imported when it runs) and scipy.stats cost about 1 s of a ``calibrate``'s
    or a ``plan``'s start (benchmarks/bench_cli_start.py), pandas (the paper tables' DataFrame view's) about
    0.5 s of a ``reproduce``'s: the modules these commands load import none of them."""
    import subprocess

    code = ("import sys, rotor_id.cli.calibrate, rotor_id.cli.plan, rotor_id.fit.budgeted_joint, rotor_id.fit.joint, "
            "rotor_id.plan, rotor_id.paper.reproduce; "
            "print(sorted(m for m in ('cvxpy', 'scipy.stats', 'pandas') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


@pytest.mark.parametrize(
    ("error", "code"),
    [
        (rotor_id.InputError("x", file="r.toml"), 3),
        (rotor_id.ModelError("x"), 4),
        (rotor_id.SolverError("x"), 5),
        (rotor_id.RotorIdError("x"), 1),  # an error outside the three documented kinds is a bug
        (KeyError("x"), 1),
    ],
)
def test_each_error_kind_maps_to_its_documented_exit_code(error, code):
    """The codes of the README's table (tests/test_readme.py checks the table lists them)."""
    assert cli.exit_code_for(error) == code


# --------------------------------------------------------------- subprocess
def _console_command() -> list[str]:
    """The installed ``rotor-id`` script next to this interpreter, else ``python -m rotor_id.cli``."""
    script = Path(sys.executable).parent / "rotor-id"
    if script.exists():
        return [str(script)]
    found = shutil.which("rotor-id")
    return [found] if found else [sys.executable, "-m", "rotor_id.cli"]


def test_console_script_json_and_error(rotor_file, tmp_path):
    env = {**os.environ, "PYTHONWARNINGS": ""}
    ok = subprocess.run(
        [*_console_command(), "modes", str(rotor_file), "--model", "branched", "--json"],
        capture_output=True, text=True, timeout=300, env=env, stdin=subprocess.DEVNULL,
    )
    assert ok.returncode == 0, ok.stderr
    data = json.loads(ok.stdout)
    assert data["model"] == "branched" and len(data["frequencies_hz"]) == 4
    bad = subprocess.run(
        [sys.executable, "-m", "rotor_id.cli", "modes", str(tmp_path / "absent.toml"), "--model", "branched"],
        capture_output=True, text=True, timeout=300, env=env, stdin=subprocess.DEVNULL,
    )
    assert bad.returncode == 3
    assert bad.stdout == ""
    assert_one_line_error(bad.stderr)


@pytest.mark.parametrize("flag", ["--help", "-h"])
def test_top_level_help_lists_every_subcommand(flag):
    """``rotor-id --help`` as a user runs it (a ``%`` in a subcommand's help once crashed argparse here)."""
    env = {**os.environ, "PYTHONWARNINGS": ""}
    done = subprocess.run([*_console_command(), flag], capture_output=True, text=True, timeout=120, env=env,
                          stdin=subprocess.DEVNULL)
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr and done.stderr == ""
    assert done.stdout.startswith("usage: rotor-id")
    for name in cli.SUBCOMMANDS:
        assert name in done.stdout
    assert "50 % and 95 %" in done.stdout  # the literal % is printed as written, not doubled


def test_a_librarys_deprecation_is_not_shown_to_the_user_ours_are(monkeypatch, capsys):
    import warnings

    import rotor_id.cli as cli
    import rotor_id.cli.modes as modes_command

    def run(args):
        warnings.warn_explicit("'parseString' deprecated", DeprecationWarning, "pyparsing/core.py", 1, module="pyparsing.core")
        warnings.warn_explicit("old keyword", DeprecationWarning, "rotor_id/fit/single.py", 1, module="rotor_id.fit.single")
        warnings.warn_explicit("a library's own warning", UserWarning, "matplotlib/x.py", 1, module="matplotlib.x")
        return 0

    monkeypatch.setattr(modes_command, "run", run)
    assert cli.main(["modes", "r.toml", "--model", "shaft"]) == 0
    err = capsys.readouterr().err
    assert "parseString" not in err
    assert "old keyword" in err and "a library's own warning" in err
