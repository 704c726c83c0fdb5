"""The fit API a user meets: Parameters by name, results by name, and arguments checked up front.

Every bad argument raises the package's own error (:class:`~rotor_id.errors.InputError`,
a ``RotorIdError``) that lists the valid names; the tests assert the class and the names,
not whole sentences. Data are the branched model's own frequencies of rotor 225IIP at a
known Kc (the model can reproduce them exactly) or synthetic hammer tests.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pytest

from rotor_id.discrepancy.diagnose import diagnose
from rotor_id.errors import InputError, RotorIdError
from rotor_id.fit import Parameters, calibrate, fit_rotor, parameters_for
from rotor_id.fit.batch import fit_many
from rotor_id.fit.evaluation import ModalEvaluator
from rotor_id.io import load_rotor
from rotor_id.io.modes_csv import MeasuredModes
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


def _modes_at(log10_kc: float, std_fraction: float = 0.005) -> MeasuredModes:
    f = ModalEvaluator(_branched(), 4, ("Kc",)).frequencies([log10_kc]).copy()
    return MeasuredModes(_rotor().name, LABELS, f, std_fraction * f)


def _raises_listing(error_info, *names: str) -> None:
    assert isinstance(error_info.value, RotorIdError)
    text = str(error_info.value)
    for name in names:
        assert name in text, (name, text)


# ------------------------------------------------------------------ Parameters
def test_parameters_by_name_and_set():
    params = _branched().make_params()
    assert isinstance(params, Parameters) and params.names == ("Kc",)
    assert params["Kc"].value == _branched().parameters[0].default
    params["Kc"].set(min=1e9, max=1e12, value=2e10)
    assert (params["Kc"].min, params["Kc"].max, params["Kc"].value, params["Kc"].vary) == (1e9, 1e12, 2e10, True)
    with pytest.raises(InputError) as info:
        params["kc"]
    _raises_listing(info, "Kc")
    with pytest.raises(InputError):
        params["Kc"].set(min=1e12, max=1e9)  # not an interval
    with pytest.raises(InputError):
        params["Kc"].set(max=1e16)  # wider than the model's bounds
    with pytest.raises(InputError):
        params["Kc"].set(value=1e13)  # outside [min, max]
    with pytest.raises(InputError):
        params["Kc"].set(vary="no")


def test_bounds_set_by_the_user_bound_the_fit():
    """Data from Kc = 10**10.5; with max = 10**10 the fit sits on that bound, flagged."""
    params = parameters_for(_branched())
    params["Kc"].set(max=1e10, value=1e9)
    result = fit_rotor(_branched(), _modes_at(10.5), params=params)
    assert result.value == pytest.approx(1e10, rel=1e-9)
    assert result.at_bound == ("upper",) and "at_bound" in result.flags
    free = fit_rotor(_branched(), _modes_at(10.5))
    assert free.value == pytest.approx(10**10.5, rel=1e-6)
    assert free.flags == ()


def test_results_by_name_with_stderr_and_interval():
    data = synthesize(_rotor(), "branched", {"Kc": 3e10}, n_modes=4, relative_noise=0.005, seed=4)
    result = fit_rotor(_branched(), data.modes)
    kc = result.params["Kc"]
    assert result.params is result.params  # made once with the result, not at every access
    assert kc.value == result.value
    assert kc.stderr == result.stderr[0] and kc.stderr > 0
    assert kc.ci95 == (result.ci95[0, 0], result.ci95[0, 1])
    assert result.covariance.shape == (1, 1) and result.covariance[0, 0] == pytest.approx(kc.stderr**2, rel=1e-12)
    assert "Kc" in result.fit_report()
    d = result.to_dict()
    assert d["covariance"] == [[pytest.approx(kc.stderr**2, rel=1e-12)]] and d["correlation"] == [[pytest.approx(1.0)]]


def test_two_parameter_covariance_matches_finite_differences():
    """The kept covariance equals (J^T J)^-1 x reduced chi2 with J from central differences of the frequencies."""
    model = build_model(_rotor(), "branched", extensions=("core_mass",))
    data = synthesize(_rotor(), "branched", {"Kc": 3e10}, n_modes=4, relative_noise=0.005, seed=5)
    params = model.make_params()
    result = fit_rotor(model, data.modes, params=params)
    assert result.parameters == ("Kc", "core_mass_factor")
    cov = result.covariance
    assert cov.shape == (2, 2) and np.allclose(cov, cov.T, rtol=1e-12)
    np.testing.assert_allclose(np.sqrt(np.diag(cov)), result.stderr, rtol=1e-12)
    np.testing.assert_allclose(np.diag(result.correlation), 1.0, rtol=1e-12)
    # independent: finite differences of the frequencies in the parameters themselves (SI)
    p0 = result.all_values
    sigma = result.std_hz
    jac = np.empty((4, 2))
    for j in range(2):
        h = 1e-5 * p0[j]
        up, down = p0.copy(), p0.copy()
        up[j] += h
        down[j] -= h
        f_up = ModalEvaluator(model, 4, model.parameter_names).frequencies(_u(model, up))
        f_down = ModalEvaluator(model, 4, model.parameter_names).frequencies(_u(model, down))
        jac[:, j] = (f_up - f_down) / (2 * h) / sigma
    # std_hz given: basis "data", covariance (J^T J)^-1
    assert result.uncertainty_basis == "data"
    np.testing.assert_allclose(cov, np.linalg.inv(jac.T @ jac), rtol=2e-4)
    assert f"C(Kc, core_mass_factor) = {result.correlation[0, 1]:+.3f}" in result.fit_report()


def _u(model, values):
    return [np.log10(v) if s.log_scale else v for s, v in zip(model.parameters, values)]


def test_a_parameter_held_fixed():
    model = build_model(_rotor(), "branched", extensions=("core_mass",))
    params = model.make_params()
    params["core_mass_factor"].set(value=1.0, vary=False)
    result = fit_rotor(model, _modes_at(10.5), params=params, per_mode=False)
    assert result.parameters == ("Kc",)
    assert result.value == pytest.approx(10**10.5, rel=1e-6)


# ------------------------------------------------------------------ fit_rotor arguments
def test_fit_rotor_unknown_names_list_the_valid_ones():
    model, data = _branched(), _modes_at(10.5)
    with pytest.raises(InputError) as info:
        model.make_params()["kc"].set(value=3e10)  # a start or held value of an unknown parameter
    _raises_listing(info, "'kc'", "Kc")
    with pytest.raises(InputError) as info:
        parameters_for(model, vary=("kc",))  # only some parameters varied
    _raises_listing(info, "'kc'", "Kc")
    with pytest.raises(InputError, match="string"):
        parameters_for(model, vary="Kc")
    with pytest.raises(InputError) as info:
        fit_rotor(model, data, solver="newton")
    _raises_listing(info, "scipy", "ipopt")
    other = build_model(_rotor(), "unbranched").make_params()
    with pytest.raises(InputError) as info:
        fit_rotor(model, data, params=other)
    _raises_listing(info, "Kc")


def test_fit_rotor_start_value_is_checked_not_ignored():
    """A one-parameter fit starts its search at the start value too: one out of bounds is an error."""
    model, data = _branched(), _modes_at(10.5)
    params = model.make_params()
    with pytest.raises(InputError):
        params["Kc"].set(value=1e20)
    params["Kc"].set(value=1e12)
    result = fit_rotor(model, data, params=params, per_mode=False)
    assert result.value == pytest.approx(10**10.5, rel=1e-6)


def test_fit_rotor_other_bad_arguments():
    model, data = _branched(), _modes_at(10.5)
    with pytest.raises(InputError):
        fit_rotor(model, data, max_iterations=0)
    with pytest.raises(InputError, match="tolerance"):
        fit_rotor(model, data, tolerance=2.0)
    with pytest.raises(InputError):
        fit_rotor("branched", data)
    params = model.make_params()
    params["Kc"].vary = False
    with pytest.raises(InputError):
        fit_rotor(model, data, params=params)


# ------------------------------------------------------------------ calibrate, fit_many, diagnose
def test_calibrate_arguments():
    models = [_branched(), _branched()]
    data = [_modes_at(10.5), _modes_at(10.6)]
    with pytest.raises(InputError) as info:
        calibrate(models, data, "median")
    _raises_listing(info, "lsq", "minimax", "paper_rule")
    with pytest.raises(InputError) as info:
        calibrate(models, data, params=build_model(_rotor(), "equivalent").make_params())
    _raises_listing(info, "Kc")
    with pytest.raises(InputError):
        calibrate(models, data, "paper_rule", per_rotor_values=[1e10])


def test_calibrate_carries_flags_and_params():
    models = [_branched(), _branched()]
    data = [_modes_at(10.5), _modes_at(10.5)]
    params = models[0].make_params()
    params["Kc"].set(max=1e10, value=1e9)
    result = calibrate(models, data, params=params, leave_one_out=False)
    assert result.at_bound == "upper" and "at_bound" in result.flags
    assert any("Kc sits on its upper bound" in w for w in result.warnings)
    assert result.params["Kc"].value == result.value
    assert result.covariance.shape == (1, 1)
    assert result.to_dict()["flags"] == sorted(result.flags)
    assert "status flags: at_bound" in result.fit_report()


def test_fit_many_arguments():
    cases = [(_rotor(), _modes_at(10.5))]
    with pytest.raises(InputError) as info:
        fit_many(cases, "branch", progress=False)
    _raises_listing(info, "branched", "unbranched", "equivalent")
    with pytest.raises(InputError, match="fit_options"):
        fit_many(cases, "branched", progress=False, fit_options={"solver": "scipy"})
    with pytest.raises(InputError, match="model"):
        fit_many(cases, 3, progress=False)


def test_diagnose_candidate_names_are_checked():
    data = _modes_at(10.5)
    with pytest.raises(InputError) as info:
        diagnose(_rotor(), data, candidates=("core_shaer",))
    _raises_listing(info, "'core_shaer'", "core_shear", "spurious_mode")
    with pytest.raises(InputError) as info:
        diagnose(_rotor(), data, "branch")
    _raises_listing(info, "branched")
    with pytest.raises(InputError):
        diagnose(_rotor(), data, candidates="core_shear")


def test_diagnose_no_candidates_refits_none():
    """candidates=() means no candidate at all (not: every extension): a discrepancy stays unexplained."""
    f = ModalEvaluator(_branched(), 4, ("Kc",)).frequencies([10.5]).copy()
    f[1] *= 1.05  # one mode 5 % off, noise 0.3 %: inconsistent with the base model
    data = MeasuredModes(_rotor().name, LABELS, f, 0.003 * f)
    result = diagnose(_rotor(), data, candidates=(), heldout=False)
    assert result.verdict == "discrepancy"
    assert result.causes == ("unexplained",)
    assert result.candidates == () and result.screening_order == ()


def test_result_parameters_keep_the_users_bounds():
    """lmfit users expect ``result.params[name]`` to carry the min/max they set (found by the docs review)."""
    from rotor_id.io import load_modes, load_rotor
    from rotor_id.models import build_model
    from rotor_id.paper.tables import modes_table3_path, rotors_dir
    from rotor_id.fit import fit_rotor

    model = build_model(load_rotor(rotors_dir() / "225IIP.toml"), "branched")
    params = model.make_params()
    params["Kc"].set(min=1e8, max=1e13)
    result = fit_rotor(model, load_modes(modes_table3_path())["225IIP"], params=params, per_mode=False)
    p = result.params["Kc"]
    assert (p.min, p.max) == pytest.approx((1e8, 1e13), rel=1e-12)
    assert result.at_bound == ("upper",)
