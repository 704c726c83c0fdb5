"""Parallel fitting of many rotors (``rotor_id.fit.batch.fit_many``).

Four small synthetic cases (225IIP and variants with shaft diameters scaled
by a few per cent), fitted with the branched model. Contract tested:
the same floats whatever ``workers`` or executor is, results in input order, silence on
stderr by default, and a failing case makes the whole call raise
:class:`~rotor_id.fit.batch.FitCaseError` naming the lowest failing index.
"""

from __future__ import annotations

import dataclasses
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from rotor_id.errors import InputError, RotorIdError
from rotor_id.fit import FitOptions, fit_rotor
from rotor_id.fit.batch import FitCaseError, fit_many
from rotor_id.io import load_rotor
from rotor_id.io.modes_csv import MeasuredModes
from rotor_id.models import ModelOptions, ModelSpec, build_model
from rotor_id.synthetic import synthesize

ROTOR_FILE = Path(__file__).resolve().parent.parent / "measurements" / "rotors" / "225IIP.toml"
MODEL = "branched"
FIT_OPTIONS = FitOptions(per_mode=False, noise_model="measured")
SCALES = (1.0, 0.97, 1.03, 1.05)
TRUTH_KC = (3e10, 1e9, 5e10, 2e11)


def _scaled(rotor, factor: float, name: str):
    segments = tuple(dataclasses.replace(s, outer_diameter_m=s.outer_diameter_m * factor) for s in rotor.segments)
    core = rotor.core
    if core is not None and core.inner_diameter_m is not None:  # keep the core seated on the shaft
        core = dataclasses.replace(core, inner_diameter_m=core.inner_diameter_m * factor)
    return dataclasses.replace(rotor, name=name, segments=segments, core=core)


@pytest.fixture(scope="module")
def cases():
    base = load_rotor(ROTOR_FILE)
    out = []
    for i, (factor, kc) in enumerate(zip(SCALES, TRUTH_KC)):
        rotor = _scaled(base, factor, f"{base.name}-v{i}")
        data = synthesize(rotor, MODEL, {"Kc": kc}, n_modes=4, relative_noise=0.005, seed=100 + i)
        out.append((rotor, data.modes))
    return out


def _key(result):
    return (result.rotor, result.values.tolist(), result.stderr.tolist(), result.model_hz.tolist(), result.chi2)


@pytest.fixture(scope="module")
def serial(cases):
    return fit_many(cases, MODEL, workers=1, fit_options=FIT_OPTIONS)


def test_workers_give_identical_floats_in_input_order(cases, serial):
    parallel = fit_many(cases, MODEL, workers=2, fit_options=FIT_OPTIONS)
    assert [r.rotor for r in serial] == [rotor.name for rotor, _ in cases]
    assert [_key(r) for r in parallel] == [_key(r) for r in serial]  # exact float equality
    # and the same as fitting each case directly
    rotor, measured = cases[2]
    direct = fit_rotor(build_model(rotor, MODEL), measured, noise_model="measured", per_mode=False)  # fit_many's
    assert _key(direct) == _key(serial[2])
    # the cases differ, so input order is actually checked
    assert len({float(r.values[0]) for r in serial}) == len(cases)


def test_a_model_spec_on_a_pool_gives_the_in_process_floats(cases):
    """A ModelSpec with its own options (a coarser mesh, the budget noise model) travels to the pool's
    processes: the same floats as fitting in this process and as fitting its built model directly."""
    spec = ModelSpec(MODEL, ModelOptions(element_length_m=0.02))
    options = FitOptions(per_mode=False, tolerance=1e-8)  # noise_model "budget": the budget iteration too
    in_process = fit_many(cases[:3], spec, fit_options=options)
    on_pool = fit_many(cases[:3], spec, fit_options=options, workers=2)
    assert [_key(r) for r in on_pool] == [_key(r) for r in in_process]
    rotor, measured = cases[1]
    direct = fit_rotor(build_model(rotor, MODEL, element_length_m=0.02), measured, per_mode=False, tolerance=1e-8)
    assert _key(direct) == _key(in_process[1])
    default_mesh = fit_many(cases[1:2], MODEL, fit_options=options)[0]
    assert _key(default_mesh) != _key(in_process[1])  # the options are used, not dropped
    assert in_process[1].error_budget is not None  # the noise model of the options, not fit_many's default


def test_silent_by_default(cases, capfd):
    fit_many(cases[:2], MODEL, workers=2, fit_options=FIT_OPTIONS)  # progress not asked for
    assert capfd.readouterr().err == ""


def test_progress_true_shows_a_bar(cases, capfd):
    fit_many(cases[:2], MODEL, progress=True, fit_options=FIT_OPTIONS)
    err = capfd.readouterr().err
    assert "0/2" in err  # tqdm's counter, drawn at the start (the bar is cleared when done)


def _empty(rotor_name: str) -> MeasuredModes:
    return MeasuredModes(rotor=rotor_name, labels=(), frequencies_hz=np.array([]), source="empty.csv")


@pytest.mark.parametrize("workers", [1, 2])
def test_failing_case_raises_naming_lowest_index(cases, workers):
    bad = list(cases)
    bad[1] = (bad[1][0], _empty(bad[1][0].name))
    bad[3] = (bad[3][0], _empty(bad[3][0].name))
    with pytest.raises(FitCaseError, match=r"^case 1 \(rotor '225IIP-v1'\): InputError: ") as info:
        fit_many(bad, MODEL, workers=workers, fit_options=FIT_OPTIONS)
    err = info.value
    assert err.index == 1 and err.rotor == "225IIP-v1"
    assert isinstance(err.error, InputError) and isinstance(err.__cause__, InputError)
    assert "no measured frequencies" in str(err)
    assert isinstance(err, RotorIdError)


def test_any_executor_gives_the_same_floats(cases, serial):
    with ThreadPoolExecutor(max_workers=1) as pool:
        threaded = fit_many(cases, MODEL, executor=pool, fit_options=FIT_OPTIONS)
    assert [_key(r) for r in threaded] == [_key(r) for r in serial]


def test_argument_checks(cases):
    assert fit_many([], MODEL) == []
    with pytest.raises(InputError, match="workers"):
        fit_many(cases, MODEL, workers=0)
    with pytest.raises(InputError, match="either executor or workers"):
        with ThreadPoolExecutor(max_workers=1) as pool:
            fit_many(cases, MODEL, workers=2, executor=pool)
    with pytest.raises(TypeError, match="case 0"):
        fit_many([cases[0][0]], MODEL)


def test_process_solve_cache_leaves_results_and_counts_unchanged_and_saves_solves(monkeypatch):
    """calibrate_many's tasks in one process share their solves (leave-one-out subsets solve the same
    rotors at the same points): the same JSON, evaluation counts included, with fewer eigen-solves."""
    import rotor_id.fit.batch as batch
    import rotor_id.fit.evaluation as evaluation
    import rotor_id.modal.solve_cache as solve_cache
    from rotor_id.fit.batch import calibrate_many
    from rotor_id.io import load_modes
    from rotor_id.io.json_out import dumps_json
    from rotor_id.paper.tables import modes_table3_path, rotor_file_stem, rotors_dir

    names = ("225IIP", "250IVP", "355IIP(A)")
    measured = load_modes(modes_table3_path())
    rotors = [load_rotor(rotors_dir() / f"{rotor_file_stem(n)}.toml") for n in names]
    solves = []
    real = evaluation.solve_modes
    counted = lambda *a, **k: solves.append(1) or real(*a, **k)  # noqa: E731
    monkeypatch.setattr(evaluation, "solve_modes", counted)
    monkeypatch.setattr(solve_cache, "solve_modes", counted)  # the shared store's solves

    def run():
        solves.clear()
        if batch._PROCESS_SOLVES is not None:
            batch._PROCESS_SOLVES.clear()
        out = calibrate_many(rotors, [measured[n] for n in names], "unbranched", ("lsq", "minimax"))
        return {k: dumps_json(v.to_dict()) for k, v in out.items()}, len(solves)

    shared, n_shared = run()
    monkeypatch.setattr(batch, "_PROCESS_SOLVES", None)  # no store: each task solves alone
    alone, n_alone = run()
    assert shared == alone
    assert n_shared < n_alone
