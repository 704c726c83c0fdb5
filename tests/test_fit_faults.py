"""A fit never returns a number without its status: one fault per ``FitResult.flags`` entry.

Every case uses a real model of rotor 225IIP and measured modes built by hand
(:class:`~rotor_id.io.modes_csv.MeasuredModes`), so that the fault is known by
construction; a clean synthetic fit (:func:`rotor_id.synthetic.synthesize`)
must carry no flag at all.
"""

from __future__ import annotations

import functools
import json
from pathlib import Path

import numpy as np
import pytest

from rotor_id.errors import InputError
from rotor_id.fit import fit_rotor, parameters_for
from rotor_id.fit.evaluation import ModalEvaluator
from rotor_id.fit.result import FLAGS
from rotor_id.fit.status import ILL_CONDITIONED_COND
from rotor_id.io import load_rotor
from rotor_id.io.modes_csv import MeasuredModes
from rotor_id.io.shapes_csv import MeasuredShapes
from rotor_id.models import build_model
from rotor_id.synthetic import synthesize

ROTOR = Path(__file__).resolve().parent.parent / "measurements" / "rotors" / "225IIP.toml"
LABELS = (1, 2, 3, 4)


@functools.lru_cache(maxsize=None)
def _rotor():
    return load_rotor(ROTOR)


@functools.lru_cache(maxsize=None)
def _branched():
    return build_model(_rotor(), "branched")


def _model_hz(log10_kc: float, n_modes: int = 4) -> np.ndarray:
    """The branched model's own frequencies at Kc = 10**log10_kc (data the model can reproduce exactly)."""
    return ModalEvaluator(_branched(), n_modes, ("Kc",)).frequencies([log10_kc]).copy()


def _modes(freqs, labels=LABELS, std=None) -> MeasuredModes:
    return MeasuredModes(_rotor().name, labels, np.asarray(freqs, float), None if std is None else np.asarray(std, float))


def _check_reported(result) -> None:
    """The flags are from the vocabulary, in its order, and in the JSON and the text report."""
    assert set(result.flags) <= set(FLAGS)
    assert list(result.flags) == [f for f in FLAGS if f in result.flags]
    d = json.loads(json.dumps(result.to_dict()))
    assert d["flags"] == sorted(result.flags)
    expected = ", ".join(result.flags) if result.flags else "none"
    assert f"status flags: {expected}" in result.fit_report()


def test_clean_synthetic_fit_has_no_flags():
    data = synthesize(_rotor(), "branched", {"Kc": 3e10}, n_modes=4, relative_noise=0.005, seed=3)
    result = fit_rotor(_branched(), data.modes)
    assert result.converged
    assert result.flags == ()
    assert result.warnings == ()
    _check_reported(result)


def test_frequencies_ten_times_too_high_are_unreachable_not_merely_at_bound():
    result = fit_rotor(_branched(), _modes(10.0 * _model_hz(15.0)))
    assert "at_bound" in result.flags and "unreachable" in result.flags
    assert result.at_bound == ("upper",)
    assert any(
        "all measured frequencies lie above every model frequency the parameter range can give: check the units or the model"
        in w
        for w in result.warnings
    )
    _check_reported(result)


def test_frequencies_far_too_low_are_unreachable_below():
    # the shaft-only frequencies at the lowest Kc are ~18 Hz; 1 Hz everywhere cannot be approached
    result = fit_rotor(_branched(), _modes(np.full(4, 1.0) * np.arange(1, 5)))
    assert {"at_bound", "unreachable"} <= set(result.flags)
    assert result.at_bound == ("lower",)
    assert any("all measured frequencies lie below every model frequency" in w for w in result.warnings)


def test_solver_stopped_early_is_not_converged():
    # data off the bracketing grid, so the first step cannot already be the optimum
    measured = _modes(_model_hz(10.8))
    for solver in ("scipy", "ipopt"):
        result = fit_rotor(_branched(), measured, solver=solver, max_iterations=1)
        assert not result.converged, (solver, result.status)
        assert "not_converged" in result.flags
        assert any("did not report convergence" in w for w in result.warnings)
        _check_reported(result)
    # the same data without the cap converge and carry no flag
    result = fit_rotor(_branched(), measured)
    assert result.converged and result.flags == ()


def test_upper_plateau_of_kc_is_flat():
    # data = the model's own frequencies at Kc = 1e15: near the upper plateau Kc barely matters
    result = fit_rotor(_branched(), _modes(_model_hz(15.0)))
    assert "flat" in result.flags
    assert "unreachable" not in result.flags  # the data are matched exactly
    assert result.chi2 < 1e-6
    assert any("the frequencies hardly depend on Kc" in w and "the data do not identify it" in w for w in result.warnings)
    _check_reported(result)


def test_two_parameters_not_separately_identified_are_ill_conditioned():
    # Kr (interface rotation stiffness) at its default, the lower bound, has no effect on the
    # frequencies: together with Kc the normal matrix J^T J is numerically singular
    model = build_model(_rotor(), "branched", extensions=("interface_rotation",))
    result = fit_rotor(model, _modes(_model_hz(10.5)), params=parameters_for(model, vary=("Kc", "Kr")))
    assert "ill_conditioned" in result.flags
    (sentence,) = [w for w in result.warnings if "cond(J^T J)" in w]
    cond = float(sentence.split("= ")[1].split(" ")[0])
    assert cond > ILL_CONDITIONED_COND
    assert "the data do not identify Kc, Kr separately" in sentence
    _check_reported(result)


def test_competing_minima_are_multimodal():
    # mode 1 from Kc = 10**9.5 and mode 4 from Kc = 10**11.5: inconsistent data whose cost has two
    # statistically equal minima (the search must find both without being told how finely to look)
    f = np.array([_model_hz(9.5)[0], _model_hz(11.5)[3]])
    measured = _modes(f, labels=(1, 4), std=0.005 * f * np.array([1.0, 3.0]))
    # the stated sigma, not the budget (which depends on the optimum): the engine's search is tested
    result = fit_rotor(_branched(), measured, model_modes=(0, 3), noise_model="measured")
    assert result.competing
    assert "multimodal" in result.flags
    assert any("local minima" in w for w in result.warnings)
    _check_reported(result)


def test_shapes_at_two_stations_give_an_ambiguous_pairing():
    rotor = _rotor()
    model = _branched()
    stations = np.array([0.3, 0.7]) * rotor.shaft_length_m
    modes = ModalEvaluator(model, 4, ("Kc",)).modes([10.5])
    shape = modes.deflection_at(stations)
    shapes = MeasuredShapes(rotor.name, LABELS, tuple(stations for _ in LABELS), tuple(shape[:, i] for i in range(4)))
    result = fit_rotor(model, _modes(modes.frequencies_hz[:4]), shapes)
    assert result.pairing.warnings
    assert "ambiguous_pairing" in result.flags
    assert set(result.pairing.warnings) <= set(result.warnings)
    _check_reported(result)


def test_fewer_modes_than_parameters_is_an_input_error():
    # "underdetermined" is not a flag: no result is returned at all
    model = build_model(_rotor(), "branched", extensions=("core_mass",))
    with pytest.raises(InputError, match="cannot determine 2 parameters"):
        fit_rotor(model, _modes(_model_hz(10.5)[:1], labels=(1,)), params=parameters_for(model, vary=("Kc", "core_mass_factor")))


def test_unknown_flag_is_rejected():
    result = fit_rotor(_branched(), _modes(_model_hz(10.8)))
    import dataclasses

    with pytest.raises(ValueError, match="unknown status flag"):
        dataclasses.replace(result, flags=("converged_maybe",))
