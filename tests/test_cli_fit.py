"""``rotor-id fit`` and ``rotor-id calibrate``: JSON schema, determinism, status on stderr, exit codes."""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import math
from pathlib import Path

import pytest

import rotor_id
from rotor_id.cli import main
from rotor_id.io import load_rotor
from rotor_id.synthetic import synthesize

ROOT = Path(__file__).resolve().parent.parent
ROTORS = ROOT / "measurements" / "rotors"
MODES = ROOT / "measurements" / "modes_table3.csv"
R225 = ROTORS / "225IIP.toml"
#: Three rotors keep the joint calibration (with its leave-one-out refits) fast.
CALIBRATION_ROTORS = (ROTORS / "225IIP.toml", ROTORS / "355IIP_A.toml", ROTORS / "560IIP.toml")
CALIBRATION_NAMES = ["225IIP", "355IIP(A)", "560IIP"]

FIT_KEYS = {
    "model": str,
    "parameter": dict,
    "value": float,
    "ci95": list,
    "frequencies_hz": list,
    "errors_pct": list,
    "mean_abs_error_pct": float,
    "evaluations": int,
    "converged": bool,
    "status": str,
    "at_bound": list,
    "warnings": list,
    "rotor_id_version": str,
    "inputs": dict,
}
CALIBRATE_KEYS = {
    "model": str,
    "parameter": dict,
    "objective": str,
    "value": float,
    "ci95": list,
    "rotors": list,
    "per_rotor": dict,
    "leave_one_out": dict,
    "evaluations": int,
    "converged": bool,
    "status": str,
    "rotor_id_version": str,
    "inputs": dict,
}


def run(*argv: object) -> tuple[int, str, str]:
    """``main(argv)`` with stdout and stderr captured (usable from module-scoped fixtures)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in argv])
    return code, out.getvalue(), err.getvalue()


def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def assert_types(data: dict, spec: dict) -> None:
    for key, kind in spec.items():
        assert key in data, f"missing key {key!r}"
        assert isinstance(data[key], kind), f"{key}: {type(data[key]).__name__}, expected {kind.__name__}"


def assert_interval(ci: list, value: float, on_bound: bool) -> None:
    """A [low, high] pair around ``value``; an end may be null only for a value on a bound."""
    assert isinstance(ci, list) and len(ci) == 2
    if not on_bound:
        assert all(isinstance(x, float) for x in ci), ci
    low, high = ci
    assert low is None or low <= value
    assert high is None or value <= high


def assert_one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("rotor-id: error: ")
    return lines[0]


# ======================================================================= fit
@pytest.fixture(scope="module")
def fit_run() -> tuple[int, str, str]:
    return run("fit", R225, MODES, "--model", "unbranched", "--json")


def test_fit_json_has_the_documented_keys_and_types(fit_run):
    code, out, err = fit_run
    assert code == 0, err
    data = json.loads(out)
    assert_types(data, FIT_KEYS)
    assert data["model"] == "unbranched" and data["rotor"] == "225IIP"
    assert data["parameter"] == {"name": "E_core", "unit": "Pa"}
    assert data["rotor_id_version"] == rotor_id.__version__
    assert data["at_bound"] == [None] and data["converged"] is True
    assert_interval(data["ci95"], data["value"], on_bound=False)
    f = data["frequencies_hz"]
    assert len(f) == len(data["errors_pct"]) == 4  # the four measured modes of 225IIP
    assert all(isinstance(x, float) and x > 0 for x in f) and f == sorted(f)
    assert data["mean_abs_error_pct"] == pytest.approx(sum(abs(e) for e in data["errors_pct"]) / 4)
    assert data["evaluations"] > 0


def test_fit_json_records_the_inputs_hashes(fit_run):
    data = json.loads(fit_run[1])
    assert data["inputs"] == {
        "rotor": {"path": str(R225), "sha256": sha256(R225)},
        "modes": {"path": str(MODES), "sha256": sha256(MODES)},
    }
    assert data["options"] == {"element_length_m": None, "noise_model": "budget", "repeatability_pct": 0.3,
                               "shape_repeatability_pct": None, "ceiling_draws": 10}


def test_fit_json_is_one_sorted_object_without_nan(fit_run):
    out = fit_run[1]
    data = json.loads(out, parse_constant=lambda c: pytest.fail(f"non-JSON constant {c} in the output"))
    assert out == json.dumps(data, indent=2, sort_keys=True, allow_nan=False) + "\n"


def test_fit_json_is_byte_identical_across_runs(fit_run):
    assert run("fit", R225, MODES, "--model", "unbranched", "--json") == fit_run


def test_fit_human_report():
    code, out, err = run("fit", R225, MODES, "--model", "equivalent")
    assert code == 0, err
    assert out.startswith("[[Fit]] rotor 225IIP, model equivalent")
    assert "mean |error| (paper's criterion)" in out
    # an interior, converged optimum: the warnings are that the residual-scaled interval (reduced
    # chi-square in the hundreds on this reconstruction) is cut at the bounds, and that modes 1 and 2
    # lie above the reconstruction's physical ceiling; under the budget (the default) also that the
    # model fails the noise test (lack of fit: chi-square in the hundreds on 3 dof)
    assert all("95 % interval of pt reaches past its bounds" in line or "physical ceiling" in line
               or line.startswith("rotor-id: warning: lack of fit") for line in err.splitlines()), err
    assert any(line.startswith("rotor-id: warning: lack of fit") for line in err.splitlines()), err
    assert "status flags: lack_of_fit" in out and "[[Error budget]]" in out and "Birge-scaled 95%" in out
    code, out, err = run("fit", R225, MODES, "--model", "equivalent", "--noise-model", "measured")
    assert code == 0 and "lack of fit" not in err and "[[Error budget]]" not in out
    assert all("95 % interval of pt reaches past its bounds" in line or "physical ceiling" in line
               for line in err.splitlines()), err


def test_fit_on_a_bound_is_a_result_with_its_status_on_stderr():
    """225IIP's branched optimum runs to the Kc upper bound: exit 0, the JSON says so, the report warns."""
    code, out, err = run("fit", R225, MODES, "--model", "branched", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["at_bound"] == ["upper"]
    assert any("upper bound" in w for w in data["warnings"])
    assert_interval(data["ci95"], data["value"], on_bound=True)

    code, out, err = run("fit", R225, MODES, "--model", "branched")
    assert code == 0
    warnings = [line for line in err.splitlines() if "upper bound" in line]
    assert len(warnings) == 1 and warnings[0].startswith("rotor-id: warning: Kc sits on its upper bound")
    assert "ON UPPER BOUND" in out


def test_fit_selects_the_rotor_in_a_multi_rotor_file_and_accepts_a_file_without_rotor_column(tmp_path, fit_run):
    single = tmp_path / "225.csv"
    single.write_text("mode,frequency_hz\n1,688\n2,1203\n3,2597\n4,3039\n")
    code, out, err = run("fit", R225, single, "--model", "unbranched", "--json")
    assert code == 0, err
    a, b = json.loads(out), json.loads(fit_run[1])
    assert a["inputs"]["modes"]["sha256"] == sha256(single)
    for key in ("value", "ci95", "frequencies_hz", "errors_pct"):
        assert a[key] == b[key]


@pytest.mark.slow  # 32 s of a worker under load 9 (the suite 4.7x its quiet time: ~7 s)
def test_fit_with_ipopt_agrees_with_scipy(fit_run):
    code, out, err = run("fit", R225, MODES, "--model", "unbranched", "--solver", "ipopt", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["solver"] == "ipopt"
    # under the budget (the default) the two agree to 1.2e-5 as run (each solver's own stopping
    # point, then the budget at it): 1e-4
    assert data["value"] == pytest.approx(json.loads(fit_run[1])["value"], rel=1e-4)
    ipopt, scipy_ = (json.loads(run("fit", R225, MODES, "--model", "unbranched", "--solver", s, "--json",
                                    "--noise-model", "measured")[1])["value"] for s in ("ipopt", "scipy"))
    assert ipopt == pytest.approx(scipy_, rel=1e-5)


@pytest.mark.parametrize(("model", "name", "truth"), [("equivalent", "pt", 0.40), ("unbranched", "E_core", 2.0e10)])
def test_fit_round_trip_on_synthetic_data_covers_the_truth(tmp_path, model, name, truth):
    """A truth unlike the fitted model (finer mesh, other shear formula), 0.5 % noise, through a CSV file.

    The truth's model-form difference biases these fits by about 1.5 % (equivalent)
    and 4 % (unbranched) against 95 % half-widths of about 4 % and 7 %, so the
    interval covers the truth for most seeds, not all: the seed is fixed (0).
    """
    rotor = load_rotor(R225)
    data = synthesize(rotor, model, {name: truth}, n_modes=4, relative_noise=0.005, seed=0)
    modes = data.modes
    csv = tmp_path / "synthetic.csv"
    rows = [
        f"{rotor.name},{k},{float(f)!r},{float(s)!r}"
        for k, f, s in zip(modes.labels, modes.frequencies_hz, modes.std_hz)
    ]
    csv.write_text("rotor,mode,frequency_hz,std_hz\n" + "\n".join(rows) + "\n")

    code, out, err = run("fit", R225, csv, "--model", model, "--json")
    assert code == 0, err
    result = json.loads(out)
    assert result["uncertainty_basis"] == "data"  # the std_hz column was used
    budget = result["error_budget"]
    assert [m["measurement_hz"] for m in budget["modes"]] == pytest.approx(list(modes.std_hz))
    assert result["std_hz"] == pytest.approx(budget["total_hz"])  # the budget's total is the sigma
    low, high = result["ci95"]
    assert low <= truth <= high, (low, result["value"], high)
    assert low < high and math.isfinite(high)


def test_fit_with_shapes_pairs_by_mac_and_hashes_the_shapes_file(tmp_path):
    rotor = load_rotor(R225)
    length = rotor.shaft_length_m
    positions = [0.0, length / 4, length / 2, 3 * length / 4, length]
    data = synthesize(rotor, "branched", {"Kc": 5e10}, relative_noise=0.005, seed=0, positions_m=positions)
    modes, shapes = tmp_path / "modes.csv", tmp_path / "shapes.csv"
    m = data.modes
    modes.write_text(
        "mode,frequency_hz,std_hz\n"
        + "".join(f"{k},{float(f)!r},{float(s)!r}\n" for k, f, s in zip(m.labels, m.frequencies_hz, m.std_hz))
    )
    shapes.write_text(
        "mode,position_m,amplitude\n"
        + "".join(
            f"{k},{float(x)!r},{float(a)!r}\n"
            for k, xs, amps in zip(data.shapes.labels, data.shapes.positions_m, data.shapes.amplitudes)
            for x, a in zip(xs, amps)
        )
    )
    code, out, err = run("fit", R225, modes, "--model", "branched", "--shapes", shapes, "--json")
    assert code == 0, err
    result = json.loads(out)
    assert result["pairing"]["method"] == "mac"
    assert result["inputs"]["shapes"] == {"path": str(shapes), "sha256": sha256(shapes)}
    # the shapes enter the residual, with the sigma estimated at a frequency-only base fit
    assert result["uses_shapes"] is True and result["shape_sigma_basis"] == "estimated_at_frequency_fit"
    assert result["chi2"] == pytest.approx(result["chi2_frequencies"] + result["chi2_shapes"], rel=1e-9)
    assert len(result["mac"]) == len(m.labels) and all(0.9 < v <= 1.0 for v in result["mac"])
    assert result["dof"] == len(m.labels) + len(positions) * len(m.labels) - 1 - len(m.labels)
    code, _, err = run("fit", R225, modes, "--model", "branched", "--shapes", shapes)
    assert code == 0
    # every pairing warning of the result is repeated on stderr, one line each
    for warning in result["pairing"]["warnings"]:
        assert f"rotor-id: warning: {warning}" in err.splitlines()


def test_fit_with_amplitude_std_and_without_shapes_json_keys(tmp_path):
    rotor = load_rotor(R225)
    positions = [f * rotor.shaft_length_m for f in (0.02, 0.25, 0.5, 0.75, 0.98)]
    data = synthesize(rotor, "branched", {"Kc": 5e10}, relative_noise=0.005, seed=1, positions_m=positions,
                      shape_noise=0.02)
    modes, shapes = tmp_path / "modes.csv", tmp_path / "shapes.csv"
    m = data.modes
    modes.write_text("mode,frequency_hz,std_hz\n"
                     + "".join(f"{k},{float(f)!r},{float(s)!r}\n" for k, f, s in zip(m.labels, m.frequencies_hz, m.std_hz)))
    shapes.write_text("mode,position_m,amplitude,amplitude_std\n" + "".join(
        f"{k},{float(x)!r},{float(a)!r},0.02\n"
        for k, xs, amps in zip(data.shapes.labels, data.shapes.positions_m, data.shapes.amplitudes)
        for x, a in zip(xs, amps)))
    code, out, err = run("fit", R225, modes, "--model", "branched", "--shapes", shapes, "--json")
    assert code == 0, err
    result = json.loads(out)
    # under the budget (the default) the shapes' sigma is their budget's total, amplitude_std its measurement part
    assert result["uses_shapes"] is True and result["shape_sigma_basis"] == "budget"
    assert result["chi2_shapes"] > 0 and len(result["mac"]) == 4
    budget = result["shape_error_budget"]
    assert [m["label"] for m in budget["modes"]] == [1, 2, 3, 4] and budget["repeatability_pct"] == 1.0
    for mode in budget["modes"]:
        assert mode["measurement"] == [0.02] * 5 and len(mode["total"]) == 5
        assert all(t >= 0.02 for t in mode["total"])
    assert result["options"]["shape_repeatability_pct"] == 1.0
    code, out, err = run("fit", R225, modes, "--model", "branched", "--shapes", shapes, "--json", "--noise-model", "measured")
    assert code == 0, err
    stated = json.loads(out)
    assert stated["shape_sigma_basis"] == "amplitude_std" and stated["shape_error_budget"] is None
    code, out, err = run("fit", R225, modes, "--model", "branched", "--shapes", shapes, "--noise-model", "measured",
                         "--shape-repeatability-pct", "2")
    assert code == 3 and "--shape-repeatability-pct" in assert_one_error_line(err)
    code, out, err = run("fit", R225, modes, "--model", "branched", "--json")
    assert code == 0, err
    plain = json.loads(out)
    assert plain["uses_shapes"] is False and plain["chi2_shapes"] is None and plain["mac"] == [None] * 4
    assert plain["chi2_frequencies"] == pytest.approx(plain["chi2"])


# ------------------------------------------------------------ fit errors
def test_fit_missing_modes_file_is_an_input_error(tmp_path):
    code, out, err = run("fit", R225, tmp_path / "absent.csv", "--model", "branched", "--json")
    assert code == 3 and out == ""
    assert "absent.csv" in assert_one_error_line(err)


def test_fit_missing_rotor_file_is_an_input_error(tmp_path):
    code, out, err = run("fit", tmp_path / "absent.toml", MODES, "--model", "branched")
    assert code == 3 and out == ""
    assert "absent.toml" in assert_one_error_line(err)


def test_fit_rotor_absent_from_the_modes_file_is_an_input_error(tmp_path):
    other = tmp_path / "other.csv"
    other.write_text("rotor,mode,frequency_hz\n250IVP,1,612\n250IVP,2,928\n")
    code, out, err = run("fit", R225, other, "--model", "branched")
    assert code == 3 and out == ""
    line = assert_one_error_line(err)
    assert "'225IIP'" in line and "other.csv" in line


@pytest.mark.parametrize("model", ["shaft", "api684", "nonsense"])
def test_fit_wrong_model_is_a_usage_error(model):
    code, out, err = run("fit", R225, MODES, "--model", model)
    assert code == 2 and out == ""
    errors = [line for line in err.splitlines() if "error:" in line]
    assert len(errors) == 1 and "--model" in errors[0]  # argparse's usage lines, then one error line
    assert err.strip().splitlines()[-1] == errors[0]


# ================================================================= calibrate
@pytest.fixture(scope="module")
def calibrate_run() -> tuple[int, str, str]:
    return run("calibrate", *CALIBRATION_ROTORS, "--modes", MODES, "--model", "unbranched", "--json")


def test_calibrate_json_has_the_documented_keys_and_types(calibrate_run):
    code, out, err = calibrate_run
    assert code == 0, err
    data = json.loads(out)
    assert_types(data, CALIBRATE_KEYS)
    assert data["objective"] == "lsq" and data["model"] == "unbranched"
    assert data["parameter"] == {"name": "E_core", "unit": "Pa"}
    assert data["rotors"] == CALIBRATION_NAMES
    for table in ("per_rotor", "leave_one_out", "leave_one_out_values"):
        assert list(data[table]) == CALIBRATION_NAMES
        assert all(isinstance(v, float) and v > 0 for v in data[table].values())
    assert_interval(data["ci95"], data["value"], on_bound=data["at_bound"] is not None)
    assert data["inputs"] == {
        "rotors": [{"path": str(p), "sha256": sha256(p)} for p in CALIBRATION_ROTORS],
        "modes": {"path": str(MODES), "sha256": sha256(MODES)},
    }
    assert out == json.dumps(data, indent=2, sort_keys=True, allow_nan=False) + "\n"


def test_calibrate_json_is_byte_identical_on_a_process_pool(calibrate_run):
    again = run("calibrate", *CALIBRATION_ROTORS, "--modes", MODES, "--model", "unbranched", "--json", "--workers", "2")
    assert again == calibrate_run


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_calibrate_progress_bar_only_on_a_terminal_and_not_with_quiet():
    argv = ["calibrate", *CALIBRATION_ROTORS[:2], "--modes", MODES, "--model", "equivalent"]

    def on_terminal(*args):
        out, err = io.StringIO(), _Terminal()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main([str(a) for a in args])
        return code, out.getvalue(), err.getvalue()

    code, out, err = on_terminal(*argv)
    assert code == 0
    assert "0/3" in err  # the bar: the calibration on both rotors and one without each (cleared when done)
    piped = run(*argv)  # stderr not a terminal: no bar
    assert "/3" not in piped[2]
    for quiet in (["--quiet", *argv], [*argv, "--quiet"]):
        assert on_terminal(*quiet) == piped  # --quiet before or after the subcommand: exactly the piped output
    assert piped[1] == out


def test_calibrate_human_table(calibrate_run):
    code, out, err = run("calibrate", *CALIBRATION_ROTORS, "--modes", MODES, "--model", "unbranched")
    assert code == 0, err
    data = json.loads(calibrate_run[1])
    lines = out.splitlines()
    assert lines[0] == "model unbranched, objective lsq, 3 rotors"
    assert lines[1].startswith("E_core = ") and " Pa  95% [" in lines[1]
    for name in CALIBRATION_NAMES:
        row = next(line for line in lines if line.startswith(name + " "))
        cells = row.split()
        assert float(cells[1]) == pytest.approx(data["per_rotor"][name], abs=0.006)
        assert float(cells[2]) == pytest.approx(data["leave_one_out"][name], abs=0.006)
    assert any(line.startswith("converged: True (") for line in lines)


def test_calibrate_minimax_has_no_interval_and_says_so():
    argv = ["calibrate", *CALIBRATION_ROTORS[:2], "--modes", MODES, "--model", "equivalent", "--objective", "minimax"]
    code, out, err = run(*argv)
    assert code == 0, err
    assert "(no interval for objective minimax)" in out.splitlines()[1]


# ------------------------------------------------------------ calibrate errors
def test_calibrate_rotor_without_rows_names_the_rotor(tmp_path):
    partial = tmp_path / "partial.csv"
    partial.write_text(MODES.read_text().replace("355IIP(A)", "355IIP(X)"))
    code, out, err = run("calibrate", *CALIBRATION_ROTORS, "--modes", partial, "--model", "equivalent", "--json")
    assert code == 3 and out == ""
    line = assert_one_error_line(err)
    assert "'355IIP(A)'" in line and "355IIP_A.toml" in line and "partial.csv" in line


def test_calibrate_needs_a_rotor_column_for_several_rotors(tmp_path):
    plain = tmp_path / "plain.csv"
    plain.write_text("mode,frequency_hz\n1,688\n2,1203\n")
    code, out, err = run("calibrate", *CALIBRATION_ROTORS[:2], "--modes", plain, "--model", "equivalent")
    assert code == 3 and out == ""
    assert "'rotor' column" in assert_one_error_line(err)


def test_calibrate_refuses_a_duplicate_rotor_name():
    code, out, err = run("calibrate", R225, R225, "--modes", MODES, "--model", "equivalent")
    assert code == 3 and out == ""
    assert "duplicate rotor name '225IIP'" in assert_one_error_line(err)


def test_calibrate_missing_modes_file_is_an_input_error(tmp_path):
    code, out, err = run("calibrate", R225, "--modes", tmp_path / "absent.csv", "--model", "equivalent")
    assert code == 3 and out == ""
    assert "absent.csv" in assert_one_error_line(err)


@pytest.mark.parametrize(
    "argv",
    [
        ["calibrate", R225, "--model", "equivalent"],  # --modes missing
        ["calibrate", R225, "--modes", MODES, "--model", "shaft"],
        ["calibrate", R225, "--modes", MODES, "--model", "equivalent", "--objective", "median"],
        ["calibrate", "--modes", MODES, "--model", "equivalent"],  # no rotor
    ],
)
def test_calibrate_usage_errors_exit_2(argv):
    code, out, err = run(*argv)
    assert code == 2 and out == ""
    assert len([line for line in err.splitlines() if "error:" in line]) == 1


def test_fit_reports_the_physical_ceiling_and_the_modes_above_it(fit_run):
    """225IIP's measured modes 1 and 2 lie above its bonded-steel ceiling (the ceiling itself is checked
    against every core model in tests/test_core_limits.py); the JSON names them, the report flags them."""
    code, out, _ = fit_run
    data = json.loads(out)
    assert code == 0 and data["beyond_ceiling"] == [1, 2]
    assert len(data["ceiling_hz"]) >= 4 and all(c > f for c, f in zip(data["ceiling_hz"], data["floor_hz"]))
    code, out, err = run("fit", ROTORS / "225IIP.toml", MODES, "--model", "unbranched")
    assert code == 0 and out.count("ABOVE THE CEILING") == 2 and "physical ceiling" in err
    # the dead-mass column is a reference, not a lower bound (a core on a soft link has modes of its own)
    assert "dead-mass Hz" in out and "not a lower bound" in out and "floor Hz" not in out


def test_fit_within_the_ceiling_names_no_mode(tmp_path):
    rotor = load_rotor(ROTORS / "560IIP.toml")
    data = synthesize(rotor, "branched", {"Kc": 3e10}, n_modes=4, relative_noise=0.003, seed=2)
    csv = tmp_path / "m.csv"
    csv.write_text("mode,frequency_hz,std_hz\n" + "".join(
        f"{m},{float(f)!r},{float(s)!r}\n" for m, f, s in zip(data.modes.labels, data.modes.frequencies_hz, data.modes.std_hz)))
    code, out, _ = run("fit", ROTORS / "560IIP.toml", csv, "--model", "branched", "--json")
    assert code == 0 and json.loads(out)["beyond_ceiling"] == []
