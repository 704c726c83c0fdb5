"""The one way loops over independent cases run (``rotor_id.parallel``), and the same results on Dask.

Contract: results in input order whatever the executor; the error of the lowest
failing case whatever the executor; nothing on stderr unless asked; and on a Dask
``LocalCluster`` (in-process, no network) exactly the floats of the serial run.
"""

from __future__ import annotations

import dataclasses
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from rotor_id.errors import InputError
from rotor_id.fit import FitOptions
from rotor_id.fit.batch import calibrate_many, fit_many
from rotor_id.models import ModelSpec
from rotor_id.io import load_modes, load_rotor
from rotor_id.parallel import executor_scope, map_cases, run_cases
from rotor_id.synthetic import synthesize

ROOT = Path(__file__).resolve().parent.parent
ROTORS = ROOT / "measurements" / "rotors"


def _fail_on_odd(x: int) -> int:
    if x % 2:
        raise ValueError(f"odd {x}")
    return x * 10


@pytest.mark.parametrize("how", ["serial", "workers", "threads"])
def test_lowest_failing_case_is_raised_whatever_the_executor(how):
    items = [0, 2, 3, 4, 5]
    if how == "threads":
        with ThreadPoolExecutor(max_workers=2) as pool:
            outcomes = run_cases(_fail_on_odd, items, executor=pool)
    else:
        outcomes = run_cases(_fail_on_odd, items, workers=2 if how == "workers" else None)
    assert min(outcomes.failures) == 2
    assert outcomes.results[:2] == [0, 20]
    with pytest.raises(ValueError, match="odd 3") as info:
        outcomes.raise_first()
    assert "(in case 2 of 5)" in info.value.__notes__


def test_results_in_input_order_on_a_pool():
    items = list(range(12))
    assert map_cases(_fail_on_odd, [2 * i for i in items], workers=2) == [20 * i for i in items]


def test_bad_arguments_are_refused():
    with pytest.raises(InputError, match="^workers: must be a positive integer"):
        map_cases(abs, [1], workers=0)
    with pytest.raises(InputError, match="^executor: must be a concurrent.futures.Executor"):
        map_cases(abs, [1], executor="tcp://nowhere")
    with ThreadPoolExecutor(max_workers=1) as pool, pytest.raises(InputError, match="not both"):
        map_cases(abs, [1], executor=pool, workers=2)


def test_the_library_writes_nothing_to_stderr_unless_asked(capfd):
    map_cases(abs, [-1, 2], workers=2)
    with executor_scope(workers=2) as pool:
        map_cases(abs, [-1, 2], executor=pool)
    assert capfd.readouterr().err == ""
    map_cases(abs, [-1, 2], progress=True, desc="cases")
    err = capfd.readouterr().err
    assert "cases:" in err and "0/2" in err  # the bar, drawn at the start and cleared at the end
    assert err.endswith("\r")


@pytest.fixture(scope="module")
def dask_client():
    distributed = pytest.importorskip("distributed")
    # a scheduler and a worker in this process (in-process transport: no network at all); one
    # thread, as BLAS thread limits are per process (the pickling of tasks is tested on process pools)
    cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None)
    with cluster, distributed.Client(cluster) as client:
        yield client


def _fields(result):
    return (result.rotor, result.values.tolist(), result.stderr.tolist(), result.model_hz.tolist(), result.chi2,
            result.converged, result.evaluations)


def test_fit_many_and_calibrate_many_on_dask_equal_the_serial_run(dask_client):
    names = ("225IIP", "355IIP_A", "560IIP")
    rotors = [load_rotor(ROTORS / f"{n}.toml") for n in names]
    cases = []
    for i, (rotor, kc) in enumerate(zip(rotors, (3e10, 1e9, 2e11))):
        data = synthesize(rotor, "branched", {"Kc": kc}, n_modes=4, relative_noise=0.005, seed=300 + i)
        cases.append((rotor, data.modes))
    executor = dask_client.get_executor()
    options = FitOptions(per_mode=False, noise_model="measured")
    serial = fit_many(cases, "branched", fit_options=options)
    on_dask = fit_many(cases, ModelSpec("branched"), executor=executor, fit_options=options)
    assert [_fields(r) for r in on_dask] == [_fields(r) for r in serial]
    assert len({r.values[0] for r in serial}) == 3  # distinct cases: the order is checked

    table3 = load_modes(ROOT / "measurements" / "modes_table3.csv")
    measured = [table3[r.name] for r in rotors]
    a = calibrate_many(rotors, measured, "unbranched", ("lsq", "paper_rule"))
    b = calibrate_many(rotors, measured, "unbranched", ("lsq", "paper_rule"), executor=executor)
    for objective in ("lsq", "paper_rule"):
        x, y = a[objective], b[objective]
        assert (x.value, x.leave_one_out, x.worst_abs_error_pct) == (y.value, y.leave_one_out, y.worst_abs_error_pct)
        assert all(np.array_equal(x.errors_pct[r], y.errors_pct[r]) for r in x.rotors)
        assert len(x.leave_one_out) == 3


def test_calibrate_many_equals_calibrate_on_prebuilt_models():
    """The executor-ready calibration gives calibrate()'s own values and leave-one-out errors (independent path)."""
    from rotor_id.fit import calibrate
    from rotor_id.models import build_model

    rotors = [load_rotor(ROTORS / f"{n}.toml") for n in ("225IIP", "400IIP")]
    table3 = load_modes(ROOT / "measurements" / "modes_table3.csv")
    measured = [table3[r.name] for r in rotors]
    direct = calibrate([build_model(r, "equivalent") for r in rotors], measured, "minimax")
    spread = calibrate_many(rotors, measured, "equivalent", ("minimax",), workers=2)["minimax"]
    assert spread.value == direct.value
    assert spread.leave_one_out == direct.leave_one_out
    assert dataclasses.replace(spread, evaluations=0, leave_one_out=None).to_dict() == \
        dataclasses.replace(direct, evaluations=0, leave_one_out=None).to_dict()


def test_cli_calibrate_on_a_dask_scheduler_prints_the_serial_json(dask_client, capsys):
    from rotor_id.cli import main

    argv = [str(ROTORS / "225IIP.toml"), str(ROTORS / "560IIP.toml"), "--modes", str(ROOT / "measurements" / "modes_table3.csv"),
            "--model", "branched", "--json"]
    assert main(["calibrate", *argv]) == 0
    serial = capsys.readouterr().out
    assert main(["calibrate", *argv, "--scheduler", dask_client.scheduler.address]) == 0
    assert capsys.readouterr().out == serial


def test_cli_workers_and_scheduler_exclude_each_other(capsys):
    from rotor_id.cli import main

    code = main(["calibrate", str(ROTORS / "225IIP.toml"), "--modes", "m.csv", "--model", "branched",
                 "--workers", "2", "--scheduler", "tcp://127.0.0.1:8786"])
    assert code == 2  # a usage error, before anything is read
