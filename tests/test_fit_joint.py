"""One shared parameter value for several rotors (``rotor_id.fit.joint.calibrate``).

Synthetic sets come only from :func:`rotor_id.synthetic.synthesize` with its
default truth, the exact mesh-free reference solver (no FE code); the truth's
value only judges the result. The real-data checks use the paper's Table 3
(``measurements/modes_table3.csv``) on the nine reconstructed rotors.
Measured figures are printed: run with ``-s`` to see them.
"""

from __future__ import annotations

import dataclasses
import functools
import json
from pathlib import Path

import numpy as np
import pytest

from rotor_id.errors import InputError, ModelError
from rotor_id.fit import calibrate, fit_rotor
from rotor_id.fit.evaluation import ModalEvaluator
from rotor_id.io import load_modes, load_rotor
from rotor_id.models import build_model
from rotor_id.synthetic import synthesize

ROOT = Path(__file__).resolve().parent.parent
ROTOR_DIR = ROOT / "measurements" / "rotors"
TABLE3 = ROOT / "measurements" / "modes_table3.csv"
#: The nine rotors of the paper, by file.
REAL_ROTOR_FILES = tuple(sorted(ROTOR_DIR.glob("*.toml")))

#: Three geometries unlike each other (70 kg two-pole, four-pole, large spaced core).
JOINT_ROTORS = ("225IIP", "250IVP", "560IIP")
TRUTH = {"equivalent": ("pt", 0.2), "unbranched": ("E_core", 8e9), "branched": ("Kc", 3e10)}
MODELS = tuple(TRUTH)
#: Different truths per rotor (ascending, in JOINT_ROTORS order) for the spread test.
SPREAD_TRUTHS = {"equivalent": (0.12, 0.2, 0.32), "unbranched": (5e9, 8e9, 1.3e10), "branched": (1.5e10, 3e10, 6e10)}
N_MODES = 4
RELATIVE_NOISE = 0.005
#: Seeds of the three rotors' synthetic sets (one per rotor, fixed).
SEEDS = (0, 1, 2)

#: Noise-free joint bias allowed, relative: the fitted models' default-mesh error against the
#: exact reference truth (measured: pt +0.50 %, E_core -0.21 %, Kc -2.08 %).
MODEL_FORM_REL_TOL = {"equivalent": 0.02, "unbranched": 0.02, "branched": 0.05}
#: |joint value / truth - 1| allowed with 0.5 % noise: the model-form bound plus ~3 joint
#: standard errors (measured joint relative stderr: pt 1.0 %, E_core 1.1 %, Kc 1.8 %).
JOINT_REL_TOL = {"equivalent": 0.05, "unbranched": 0.05, "branched": 0.10}
#: Models whose joint 95 % interval is expected to contain the truth itself. The branched
#: model's mesh bias (-2 %) is ~1.1 joint standard errors: its interval held the truth in only
#: 7 of 10 seed triples measured, so for it the test asserts the interval holds the noise-free
#: joint value (what the estimator converges to) and the bias bound above instead.
NOMINAL_JOINT_MODELS = ("equivalent", "unbranched")

#: A leave-one-out prediction's mean |error| allowed (percent): ~3 x the 0.5 % noise (measured 0.16 to 0.46 %).
LOO_MEAN_ERROR_MAX_PCT = 1.5
#: The minimax worst error may exceed the best found elsewhere only by this, percentage points.
MINIMAX_TOL_PCT = 1e-6
#: Grid points spanning the whole parameter range, a brute-force check of the minimax optimum.
MINIMAX_GRID = 41
#: Paper rule: the mean is reproduced to this (relative; the log10 round trip of the value).
PAPER_RULE_REL_TOL = 1e-12
#: Arbitrary in-bounds per-rotor values for the paper rule to average (not the truths).
PAPER_RULE_GIVEN = {"unbranched": (4.4e9, 9.9e9, 2.1e10), "branched": (2.2e10, 4.7e10, 9.1e10)}


# ------------------------------------------------------------------ helpers
@functools.lru_cache(maxsize=None)
def _rotor(name: str):
    return load_rotor(ROTOR_DIR / f"{name}.toml")


@functools.lru_cache(maxsize=None)
def _model(rotor_name: str, model_name: str):
    return build_model(_rotor(rotor_name), model_name)


def _synth(rotor_name: str, model_name: str, value: float, seed: int | None, relative_noise: float = RELATIVE_NOISE):
    return synthesize(
        _rotor(rotor_name), model_name, {TRUTH[model_name][0]: value}, n_modes=N_MODES,
        relative_noise=relative_noise, seed=seed,
    ).modes


def _models(model_name: str, rotors=JOINT_ROTORS):
    return [_model(r, model_name) for r in rotors]


@functools.lru_cache(maxsize=None)
def _shared_data(model_name: str):
    """The three rotors' sets, all from the same truth value, 0.5 % noise."""
    truth = TRUTH[model_name][1]
    return tuple(_synth(r, model_name, truth, s) for r, s in zip(JOINT_ROTORS, SEEDS))


def _rel_errors_pct(model, measured, value: float) -> np.ndarray:
    """(model - measured)/measured x 100 at ``value``, computed here independently of calibrate."""
    spec = model.parameters[0]
    f = ModalEvaluator(model, len(measured)).frequencies([spec.to_internal(value)])
    return (f - measured.frequencies_hz) / measured.frequencies_hz * 100.0


def _worst_pct(models, data, value: float) -> float:
    return max(float(np.max(np.abs(_rel_errors_pct(m, d, value)))) for m, d in zip(models, data))


# ------------------------------------------------------------ 9. shared truth
@pytest.mark.parametrize("model_name", MODELS)
def test_lsq_recovers_shared_value(model_name):
    name, truth = TRUTH[model_name]
    models, data = _models(model_name), list(_shared_data(model_name))
    result = calibrate(models, data, "lsq")
    noise_free = calibrate(
        models, [_synth(r, model_name, truth, None, relative_noise=0.0) for r in JOINT_ROTORS], "lsq",
        leave_one_out=False,
    )
    lo, hi = result.ci95
    print(
        f"\njoint {model_name}: {name} = {result.value:.5g} (truth {truth:.5g}, {result.value / truth - 1:+.2%}), "
        f"95% [{lo:.5g}, {hi:.5g}], stderr {result.stderr / result.value:.2%}; noise-free {noise_free.value:.5g} "
        f"({noise_free.value / truth - 1:+.2%}); leave-one-out {result.leave_one_out}"
    )
    assert result.objective == "lsq" and result.parameter == name
    assert result.converged, result.status
    assert result.at_bound is None
    assert result.rotors == JOINT_ROTORS
    assert lo <= result.value <= hi
    assert lo <= noise_free.value <= hi
    assert abs(noise_free.value / truth - 1.0) <= MODEL_FORM_REL_TOL[model_name]
    assert abs(result.value / truth - 1.0) <= JOINT_REL_TOL[model_name]
    if model_name in NOMINAL_JOINT_MODELS:
        assert lo <= truth <= hi

    assert result.leave_one_out is not None
    assert set(result.leave_one_out) == set(JOINT_ROTORS)
    spec = models[0].parameters[0]
    for value, err in result.leave_one_out.values():
        assert spec.lower <= value <= spec.upper
        assert abs(value / truth - 1.0) <= JOINT_REL_TOL[model_name]
        assert 0.0 <= err <= LOO_MEAN_ERROR_MAX_PCT
    # the first rotor's entry is the calibration on the other two
    rest = calibrate(models[1:], data[1:], "lsq", leave_one_out=False)
    assert result.leave_one_out[JOINT_ROTORS[0]][0] == pytest.approx(rest.value, rel=1e-9)
    json.dumps(result.to_dict(), allow_nan=False)


# ------------------------------------------------------------ 10. minimax
@pytest.mark.parametrize("model_name", MODELS)
def test_minimax_minimises_worst_error_synthetic(model_name):
    models, data = _models(model_name), list(_shared_data(model_name))
    lsq = calibrate(models, data, "lsq", leave_one_out=False)
    mm = calibrate(models, data, "minimax", leave_one_out=False)
    spec = models[0].parameters[0]
    lo = max(spec.to_internal(m.parameters[0].lower) for m in models)
    hi = min(spec.to_internal(m.parameters[0].upper) for m in models)
    grid = [10.0**u if spec.log_scale else u for u in np.linspace(lo, hi, MINIMAX_GRID)]
    grid_best = min(_worst_pct(models, data, v) for v in grid)
    print(f"\nsynthetic {model_name}: worst |error| minimax {mm.worst_abs_error_pct:.5f} % "
          f"({mm.status}), lsq {lsq.worst_abs_error_pct:.5f} %, best of a {MINIMAX_GRID}-point grid {grid_best:.5f} %")
    assert mm.converged, mm.status
    assert mm.worst_abs_error_pct == pytest.approx(_worst_pct(models, data, mm.value), rel=1e-9)
    assert mm.worst_abs_error_pct <= lsq.worst_abs_error_pct + MINIMAX_TOL_PCT
    assert mm.worst_abs_error_pct <= grid_best + MINIMAX_TOL_PCT
    assert np.isnan(mm.stderr) and all(np.isnan(mm.ci95))


@functools.lru_cache(maxsize=None)
def _real(model_name: str):
    rotors = [load_rotor(p) for p in REAL_ROTOR_FILES]
    table = load_modes(TABLE3)
    return [build_model(r, model_name) for r in rotors], [table[r.name] for r in rotors]


@pytest.mark.parametrize("model_name", MODELS)
def test_minimax_minimises_worst_error_paper_data(model_name):
    models, data = _real(model_name)
    assert len(models) == 9
    lsq = calibrate(models, data, "lsq", leave_one_out=False)
    mm = calibrate(models, data, "minimax", leave_one_out=False)
    rule = calibrate(models, data, "paper_rule", leave_one_out=False)
    print(f"\npaper data {model_name}: worst |error| minimax {mm.worst_abs_error_pct:.3f} % at {mm.value:.4g}, "
          f"lsq {lsq.worst_abs_error_pct:.3f} % at {lsq.value:.4g}, paper rule {rule.worst_abs_error_pct:.3f} % "
          f"at {rule.value:.4g}")
    assert mm.converged, mm.status
    assert mm.worst_abs_error_pct <= lsq.worst_abs_error_pct + MINIMAX_TOL_PCT
    assert mm.worst_abs_error_pct <= rule.worst_abs_error_pct + MINIMAX_TOL_PCT
    assert mm.worst_abs_error_pct == pytest.approx(_worst_pct(models, data, mm.value), rel=1e-9)


# ------------------------------------------------------------ 11. paper rule
@pytest.mark.parametrize("model_name", ["unbranched", "branched"])
def test_paper_rule_is_mean_of_per_rotor_values(model_name):
    models, data = _models(model_name), list(_shared_data(model_name))
    given = list(PAPER_RULE_GIVEN[model_name])
    result = calibrate(models, data, "paper_rule", per_rotor_values=given)
    assert result.value == pytest.approx(np.mean(given), rel=PAPER_RULE_REL_TOL)
    for i, name in enumerate(JOINT_ROTORS):
        others = [v for j, v in enumerate(given) if j != i]
        assert result.leave_one_out[name][0] == pytest.approx(np.mean(others), rel=PAPER_RULE_REL_TOL)
    np.testing.assert_allclose(result.errors_pct[JOINT_ROTORS[0]], _rel_errors_pct(models[0], data[0], result.value),
                               rtol=1e-9, atol=1e-12)

    # the paper rule averages per-rotor fits on the stated noise (calibrate's own noise model)
    fitted = [fit_rotor(m, d, per_mode=False, noise_model="measured").value for m, d in zip(models, data)]
    own = calibrate(models, data, "paper_rule", leave_one_out=False)
    print(f"\npaper rule {model_name}: per-rotor fits {[f'{v:.4g}' for v in fitted]} -> {own.value:.5g}")
    assert own.value == pytest.approx(np.mean(fitted), rel=PAPER_RULE_REL_TOL)
    assert own.converged and "mean of 3" in own.status


# ------------------------------------------------------------ 12. different truths
@pytest.mark.parametrize("model_name", MODELS)
def test_lsq_with_different_truths(model_name):
    truths = SPREAD_TRUTHS[model_name]
    models = _models(model_name)
    data = [_synth(r, model_name, t, s) for r, t, s in zip(JOINT_ROTORS, truths, SEEDS)]
    result = calibrate(models, data, "lsq", leave_one_out=False)
    # per-rotor fits on the stated sigma, as the joint lsq calibration weighs them
    fitted = [fit_rotor(m, d, per_mode=False, noise_model="measured").value for m, d in zip(models, data)]
    print(f"\nspread {model_name}: truths {truths}, per-rotor fits {[f'{v:.4g}' for v in fitted]}, joint "
          f"{result.value:.4g}; mean |error| {({k: round(v, 3) for k, v in result.mean_abs_error_pct.items()})}")
    assert result.converged and result.at_bound is None
    assert min(fitted) <= result.value <= max(fitted)
    assert min(truths) < result.value < max(truths)

    assert tuple(result.errors_pct) == JOINT_ROTORS == tuple(result.mean_abs_error_pct)
    worst = 0.0
    for m, d, name in zip(models, data, JOINT_ROTORS):
        errors = result.errors_pct[name]
        assert errors.shape == (N_MODES,)
        np.testing.assert_allclose(errors, _rel_errors_pct(m, d, result.value), rtol=1e-9, atol=1e-12)
        assert result.mean_abs_error_pct[name] == pytest.approx(float(np.mean(np.abs(errors))))
        worst = max(worst, float(np.max(np.abs(errors))))
    assert result.worst_abs_error_pct == pytest.approx(worst)
    # the shared value is too stiff for the softest rotor and too soft for the stiffest
    assert np.mean(result.errors_pct[JOINT_ROTORS[0]]) > 0 > np.mean(result.errors_pct[JOINT_ROTORS[-1]])
    # the extreme rotors fit their own optimum better than the shared value
    for i in (0, -1):
        own = float(np.mean(np.abs(_rel_errors_pct(models[i], data[i], fitted[i]))))
        assert result.mean_abs_error_pct[JOINT_ROTORS[i]] > own


# ------------------------------------------------------------ bounds and validation
def test_joint_value_on_bound_is_flagged():
    """Frequencies 1.5x any the branched model reaches: Kc runs to its upper bound, flagged, no crash."""
    models = _models("branched")
    data = [
        dataclasses.replace(d, frequencies_hz=d.frequencies_hz * 1.5, std_hz=d.std_hz * 1.5)
        for d in _shared_data("branched")
    ]
    result = calibrate(models, data, "lsq", leave_one_out=False)
    assert result.at_bound == "upper"
    assert result.value == pytest.approx(models[0].parameters[0].upper, rel=1e-6)
    json.dumps(result.to_dict(), allow_nan=False)


def test_joint_input_validation():
    data = list(_shared_data("branched"))
    with pytest.raises(InputError, match="one measured set per model"):
        calibrate(_models("branched"), data[:2])
    with pytest.raises(ModelError, match="sharing exactly one parameter"):
        calibrate([_model(JOINT_ROTORS[0], "branched"), _model(JOINT_ROTORS[1], "unbranched")], data[:2])
    with pytest.raises(InputError, match="paired with model of rotor"):
        calibrate(_models("branched")[:2], data[1::-1][:2])
    with pytest.raises(ValueError, match="objective must be one of"):
        calibrate(_models("branched"), data, "median")
