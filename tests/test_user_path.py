"""The whole path as a user runs it: subprocesses in a fresh temporary folder.

- every ``--help`` (the top level and each subcommand's);
- every bash block of the README, as written, except its set-up steps (``python -m venv``,
  activating it, ``pip install``: the test's own environment is that set-up) and the test
  command itself (``python -m pytest``: this suite; tests/test_readme.py checks it is .ci/run's);
- the chain a modal-test engineer runs: impact-test FRFs (``rotor_impact_test`` from the exact,
  mesh-free reference solver, no FE code: 225IIP's branched rotor at Kc = 2e10 N/m, 13 stations,
  0.5 % noise, 1 % damping) -> ``rotor-id modal`` -> ``fit --shapes`` -> ``diagnose --shapes``
  -> ``export-ross`` -> ROSS's modal analysis (its dense solve, as ``run_modal(..., sparse=False)``; skipped
  without ROSS). ``modal`` and ``export-ross`` run as subprocesses; ``fit`` and ``diagnose``, which the
  README's blocks above already run as subprocesses, and ROSS's modal analysis of the export run in this
  process (each command's output still read back from the file or text a user gets).

Each step must exit 0 with no traceback and no internal error, and each output must be accepted
by the next command. The truth's Kc is used only to judge the fit.
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from readme_blocks import BLOCKS, MAIN_JOB, RUN_BLOCKS, ROOT, user_steps as _user_steps, run as _run
from rotor_id import cli

ROTOR = "225IIP"
TRUTH_KC = 2e10


# ------------------------------------------------------------------ 1. every --help
@pytest.mark.parametrize("command", [None, *cli.SUBCOMMANDS])
def test_every_help(command, tmp_path):
    done = _run(["rotor-id", "--help"] if command is None else ["rotor-id", command, "--help"], tmp_path, timeout=120)
    assert done.stdout.startswith("usage: rotor-id" + ("" if command is None else f" {command}"))
    assert done.stderr == ""


# ------------------------------------------------------------------ 2. every README bash block
def test_the_readme_blocks_are_found():
    assert len(BLOCKS) >= 6 and all("rotor-id" in b or "pytest" in b for b in BLOCKS)
    assert sum(1 for b in BLOCKS if not _user_steps(b)) == 1  # only the test command's block is all set-up


def test_the_main_job_is_the_first_block_and_tests_test_reproduce_runs_it():
    """The first block (``rotor-id reproduce``, about a minute) runs once, as written, in
    tests/test_reproduce.py's fixture, whose tests read what it wrote; here the other blocks run."""
    assert MAIN_JOB == _user_steps(RUN_BLOCKS[0]) and "rotor-id reproduce" in MAIN_JOB


@pytest.mark.slow  # seconds to tens of seconds each
@pytest.mark.parametrize("index", range(1, len(RUN_BLOCKS)))
def test_readme_bash_block_runs_as_written(index, tmp_path):
    commands = _user_steps(RUN_BLOCKS[index])
    shutil.copytree(ROOT / "measurements", tmp_path / "measurements")  # a clone's data, in a fresh folder
    done = _run(commands, tmp_path, shell=True)
    assert done.stdout.strip(), commands


# ------------------------------------------------------------------ 3. FRF -> modal -> fit -> diagnose -> ROSS
@pytest.fixture(scope="module")
def chain_dir(tmp_path_factory) -> Path:
    from rotor_id.io import load_rotor
    from rotor_id.synthetic_frf import grid_datasets, rotor_impact_test, uff_bytes

    work = tmp_path_factory.mktemp("user_path")
    rotor_path = work / f"{ROTOR}.toml"
    shutil.copy(ROOT / "measurements" / "rotors" / f"{ROTOR}.toml", rotor_path)
    rotor = load_rotor(rotor_path)
    x = np.linspace(0.0, rotor.shaft_length_m, 13)
    freq, H, true_hz = rotor_impact_test(rotor, "branched", {"Kc": TRUTH_KC}, positions_m=x, f_max_hz=4000.0, seed=7)
    nodes = list(range(1, 14))
    (work / "test.uff").write_bytes(uff_bytes(grid_datasets(freq, H, response_nodes=nodes, reference_nodes=[1],
                                                            binary=True, positions_m=dict(zip(nodes, x)))))
    np.save(work / "true_hz.npy", true_hz)
    return work


def _in_process(args, cwd: Path) -> str:
    """``rotor-id ARGS`` in this process with relative paths from ``cwd``: its stdout, checked as :func:`_run` checks."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.chdir(cwd), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli.main([str(a) for a in args])
    assert code == 0, f"rotor-id {' '.join(map(str, args))}: exit {code}\n{err.getvalue()[-3000:]}"
    for bad in ("Traceback", "internal error"):
        assert bad not in err.getvalue(), f"rotor-id {' '.join(map(str, args))}: {bad}\n{err.getvalue()[-3000:]}"
    return out.getvalue()


@pytest.mark.slow  # modal, fit, diagnose, and ROSS imported twice (the export, this process)
def test_frf_to_modes_to_fit_to_diagnosis_to_ross(chain_dir):
    work, rotor = chain_dir, f"{ROTOR}.toml"
    true_hz = np.load(work / "true_hz.npy")
    modal = _run(["rotor-id", "modal", "test.uff", "--rotor", rotor, "--out", "modes.csv", "--shapes-out",
                  "shapes.csv"], work)
    assert "written: modes.csv, shapes.csv" in modal.stdout
    fit = json.loads(_in_process(["fit", rotor, "modes.csv", "--model", "branched", "--shapes", "shapes.csv", "--json"], work))
    (work / "fit.json").write_text(json.dumps(fit))
    print(f"\nfit: Kc {fit['value']:.4g} N/m (truth {TRUTH_KC:.3g}), flags {fit['flags']}, "
          f"modes {np.round(fit['frequencies_hz'], 1).tolist()} Hz vs truth {np.round(true_hz, 1).tolist()}")
    assert fit["pairing"]["method"] == "mac" and fit["pairing"]["model_modes"] == [1, 2, 3, 4]
    # the default-mesh FE model's bias in Kc against the exact truth is a few % (tests/test_fit_single.py)
    assert abs(fit["value"] / TRUTH_KC - 1) < 0.1 and "at_bound" not in fit["flags"]
    # the text report of the same command
    text = _in_process(["fit", rotor, "modes.csv", "--model", "branched", "--shapes", "shapes.csv"], work)
    assert "[[MAC]]" in text and text[text.index("[[MAC]]"):].count("*") >= 4  # a pair marked per mode
    diagnosis = _in_process(["diagnose", rotor, "modes.csv", "--shapes", "shapes.csv", "--no-heldout"], work)
    assert "[[Mode shapes]]" in diagnosis and "cross-MAC" in diagnosis
    if importlib.util.find_spec("ross") is None:
        pytest.skip("ROSS is not installed (pip install -e '.[ross]'): export and ROSS modal analysis not run")
    export = _run(["rotor-id", "export-ross", rotor, "--model", "branched", "--fit", "fit.json", "--out",
                   "rotor_ross.json"], work)
    assert export.stdout.startswith("wrote rotor_ross.json") and "REFPROP" not in export.stdout + export.stderr
    # ROSS's modal analysis of the exported file, in this process (the export ran as a subprocess)
    from rotor_id.export.ross import lateral_frequencies_hz, load_ross

    ross_hz = lateral_frequencies_hz(load_ross(work / "rotor_ross.json"), 4)
    diff = ross_hz / np.array(fit["frequencies_hz"]) - 1
    print(f"ROSS free-free (sparse=False) {np.round(ross_hz, 1).tolist()} Hz, vs the fit's model {np.round(100 * diff, 3).tolist()} %")
    assert ross_hz.size == 4 and np.all(np.abs(diff) < 0.01)  # the export's stated agreement (docs/ross_export.md)
