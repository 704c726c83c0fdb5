"""The error budget's parts against independent references, and its use as a fit's sigma.

References: the exact mesh-free solver (``rotor_id.reference``) for the discretisation part and
the synthetic data; a closed form (f proportional to sqrt(E)) and smaller steps for the geometry
part; a chi-square summed here from an independent solve for the sigma.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from rotor_id.budget import ErrorBudget, error_budget
from rotor_id.budget.discretisation import NOMINAL_RATE, richardson_error_hz, refined
from rotor_id.budget.geometry import geometry_parts, moved_models, path_changes_hz
from rotor_id.budget.solves import paired_hz
from rotor_id.errors import InputError
from rotor_id.fit import fit_rotor
from rotor_id.io import load_rotor
from rotor_id.measured import MeasuredModes
from rotor_id.modal.eigen import solve_modes
from rotor_id.models import build_model
from rotor_id.paper.tables import rotors_dir
from rotor_id.reference import from_rotor, solve_reference
from rotor_id.value_paths import get_value

MODES = (0, 1, 2, 3)
CASES = [("branched", 5e10), ("unbranched", 2e10), ("equivalent", 0.3)]


def _rotor(name: str = "225IIP"):
    return load_rotor(rotors_dir() / f"{name}.toml")


def _measured(rotor, f_hz, std_hz=None) -> MeasuredModes:
    return MeasuredModes(rotor=rotor.name, labels=tuple(range(1, len(f_hz) + 1)), frequencies_hz=np.asarray(f_hz, float),
                         std_hz=None if std_hz is None else np.asarray(std_hz, float))


# ------------------------------------------------------------------ discretisation
@pytest.mark.parametrize("rotor_name", ["225IIP", "560IIP", "400IIP"])
@pytest.mark.parametrize(("model_name", "value"), CASES)
def test_richardson_estimate_is_the_exact_references_difference(rotor_name, model_name, value):
    """The signed Richardson error of the model's own mesh against f_FE - f_exact (same physics,
    the exact solver sharing no code with the FE). Observed as run: within 1.2 % of the difference
    (or 1e-3 Hz where the difference is below that); 5 % allowed."""
    rotor = _rotor(rotor_name)
    model = build_model(rotor, model_name)
    coarse = paired_hz(model, [value], MODES)
    estimate = richardson_error_hz(coarse, paired_hz(refined(model), [value], MODES))
    exact = solve_reference(from_rotor(rotor, model_name, value), 4).frequencies_hz
    np.testing.assert_allclose(estimate, coarse - exact, rtol=0.05, atol=1e-3)


@pytest.mark.parametrize(("model_name", "value"), CASES[:2])
def test_observed_rate_is_richardsons_nominal_rate(model_name, value):
    """h, h/2, h/4: log2 of the ratio of successive differences is p = 2. As run: 1.83-1.86 for the
    branched model (not yet asymptotic at h = 16 mm: the Richardson factor 1/(1 - 2^-p) is then 4 %
    low), 1.9-2.0 for the unbranched; 0.2 allowed."""
    rotor = _rotor()
    f = [paired_hz(build_model(rotor, model_name, element_length_m=h), [value], MODES) for h in (0.016, 0.008, 0.004)]
    d1, d2 = f[0] - f[1], f[1] - f[2]
    big = np.abs(d1) > 1e-3
    rate = np.log2(d1[big] / d2[big])
    assert np.all(np.abs(rate - NOMINAL_RATE) < 0.2), rate


# ------------------------------------------------------------------ geometry
def test_geometry_part_of_the_modulus_is_the_square_root_law():
    """The 'shaft' model: every stiffness is proportional to E (G = E / 2(1 + nu)), the masses do not
    depend on it, so f ~ sqrt(E): the secant over +/- s is f (sqrt(1 + s/E) - sqrt(1 - s/E)) / 2."""
    rotor = dataclasses.replace(_rotor(), uncertainty=(("shaft.material.youngs_modulus_pa", 4.0e9),))
    model = build_model(rotor, "shaft")
    f = paired_hz(model, [], MODES)
    paths, by_path = geometry_parts(moved_models(model), [], MODES)
    e, s = rotor.material.youngs_modulus_pa, 4.0e9
    np.testing.assert_allclose(by_path[0], f * (math.sqrt(1 + s / e) - math.sqrt(1 - s / e)) / 2, rtol=1e-8)
    assert paths == ("shaft.material.youngs_modulus_pa",)


GEOMETRY = (("core.mass_kg", 0.5), ("shaft.segments.1.outer_diameter_m", 1e-4), ("core.outer_diameter_m", 1e-3),
            ("rings.left.mass_kg", 0.05))


def test_geometry_linearisation_holds_to_second_order():
    """Per path: the secant over +/- s against one over +/- s/10 (the derivative), and the curvature
    term (f(p+s) + f(p-s) - 2 f(p)) / 2 small beside the linear one; jointly: the linear prediction
    of all paths moved at once against the rebuilt model, within the second-order terms."""
    rotor = dataclasses.replace(_rotor(), uncertainty=GEOMETRY)
    model = build_model(rotor, "branched")
    f0 = paired_hz(model, [5e10], MODES)
    slopes = []
    for path, s in GEOMETRY:
        up, down = path_changes_hz(model, [5e10], MODES, path, s)
        up10, down10 = path_changes_hz(model, [5e10], MODES, path, s / 10)
        linear = (up - down) / 2
        slopes.append(linear / s)
        curvature = (up + down - 2 * f0) / 2
        significant = np.abs(linear) > 1e-3 * f0 * 1e-2  # modes the path moves by more than 1e-5 of f
        # as run: secants agree to 2e-3 and curvature / linear below 0.03 for every significant mode
        np.testing.assert_allclose(linear[significant], 10 * (up10 - down10)[significant] / 2, rtol=0.02, atol=1e-4)
        assert np.all(np.abs(curvature[significant]) <= 0.1 * np.abs(linear[significant]) + 1e-4), (path, curvature, linear)
    delta = np.array([s * sign for (_, s), sign in zip(GEOMETRY, (1, -1, 1, -1))])
    moved = rotor
    from rotor_id.value_paths import replace_value

    for (path, _), d in zip(GEOMETRY, delta):
        moved = replace_value(moved, path, get_value(moved, path) + d)
    actual = paired_hz(build_model(moved, "branched"), [5e10], MODES) - f0
    predicted = np.array(slopes).T @ delta
    budget_geometry = np.sqrt(np.sum((np.array(slopes) * np.array([s for _, s in GEOMETRY])[:, None]) ** 2, axis=0))
    assert np.all(np.abs(actual - predicted) <= 0.1 * budget_geometry + 1e-4), (actual, predicted, budget_geometry)


def test_geometry_step_the_rotor_refuses_is_an_input_error():
    rotor = dataclasses.replace(_rotor(), uncertainty=(("core.mass_kg", 100.0),))  # 37 kg - 100 kg < 0
    with pytest.raises(InputError, match="core.mass_kg"):
        moved_models(build_model(rotor, "branched"))


# ------------------------------------------------------------------ the budget and its total
def test_budget_total_is_the_root_sum_square_and_json_has_every_part():
    rotor = dataclasses.replace(_rotor(), uncertainty=GEOMETRY[:2])
    model = build_model(rotor, "branched")
    f = paired_hz(model, [6e10], MODES)
    budget = error_budget(model, _measured(rotor, f, [0.5, np.nan, 0.5, 0.5]), [6e10], MODES, repeatability_pct=0.2)
    parts = [budget.measurement_hz, budget.repeatability_hz, budget.discretisation_hz, budget.model_form_hz,
             budget.geometry_hz]
    np.testing.assert_allclose(budget.total_hz, np.sqrt(sum(p**2 for p in parts)), rtol=1e-14)
    assert budget.measurement_hz[1] == pytest.approx(0.01 * f[1]) and budget.measurement_defaulted == (False, True, False, False)
    np.testing.assert_allclose(budget.repeatability_hz, 0.002 * f)
    d = budget.to_dict()
    assert [m["label"] for m in d["modes"]] == [1, 2, 3, 4]
    assert set(d["modes"][0]) >= {"measurement_hz", "repeatability_hz", "discretisation_hz", "model_form_hz",
                                  "geometry_hz", "total_hz"}
    assert list(d["geometry_paths"]) == [p for p, _ in GEOMETRY[:2]]
    assert list(d["model_form_swaps"]) == ["shear_formula", "layer_form", "ring_form"]
    np.testing.assert_allclose(budget.model_form_hz, np.sqrt(np.sum(budget.model_form_by_swap**2, axis=0)), rtol=1e-14)
    # the shear swap against the exact reference's own swap at the same point (same physics, no FE):
    # the FE's Hutchinson -> Cowper change within 5 % of the exact one (as run: 1 %)
    exact = [solve_reference(from_rotor(rotor, "branched", 6e10, shear_formula=s), 4).frequencies_hz
             for s in ("hutchinson", "cowper")]
    np.testing.assert_allclose(budget.model_form_by_swap[0], np.abs(exact[1] - exact[0]), rtol=0.05, atol=1e-3)


def test_budget_refuses_bad_parts():
    with pytest.raises(ValueError, match="measurement"):
        ErrorBudget((1,), np.array([1.0]), np.array([-1.0]), *[np.zeros(1)] * 4, (False,), 0.3)
    with pytest.raises(InputError, match="repeatability"):
        fit_rotor(build_model(_rotor(), "branched"), _measured(_rotor(), [500.0, 900.0]), repeatability_pct=-1.0)


def test_fit_under_the_budget_uses_its_total_as_sigma():
    """The fit's chi-square summed here from the budget's totals and an independent eigen-solve at the
    fitted value; the sigma it reports is the budget's total; the budget was evaluated at the fit."""
    rotor = _rotor()
    exact = solve_reference(from_rotor(rotor, "branched", 7e10), 4).frequencies_hz
    f = exact * (1 + np.array([0.002, -0.003, 0.001, 0.002]))
    model = build_model(rotor, "branched")
    result = fit_rotor(model, _measured(rotor, f, 0.001 * f))
    budget = result.error_budget
    assert result.noise_model == "budget" and result.uncertainty_basis == "data"
    np.testing.assert_allclose(result.std_hz, budget.total_hz, rtol=1e-14)
    model_hz = solve_modes(model, result.all_values, 4).frequencies_hz
    chi2 = float(np.sum(((model_hz - f) / budget.total_hz) ** 2))
    # the fit's own solves and solve_modes agree to ~1e-11 of f (4e-9 Hz seen) on residuals of 1-3 Hz
    assert result.chi2 == pytest.approx(chi2, rel=1e-8)
    # the budget the sigma came from is the one at (within 1 % of) the fitted point
    at_fit = error_budget(model, result_measured(rotor, f), result.all_values, MODES)
    np.testing.assert_allclose(at_fit.total_hz, budget.total_hz, rtol=0.01)
    measured_only = fit_rotor(model, _measured(rotor, f, 0.001 * f), noise_model="measured")
    assert measured_only.error_budget is None and measured_only.noise_model == "measured"
    np.testing.assert_allclose(measured_only.std_hz, 0.001 * f)


def result_measured(rotor, f):
    return _measured(rotor, f, 0.001 * f)


def test_budget_models_from_a_model_cache_are_built_once_and_equal_the_fresh_ones():
    """``budget_models(model, cache=)`` takes the refined, swapped and moved models from the cache (a
    diagnosis's): a second call builds nothing, and every model has the fresh build's K and M."""
    from rotor_id.budget import budget_models
    from rotor_id.models.spec import ModelCache

    rotor = dataclasses.replace(load_rotor(rotors_dir() / "225IIP.toml"),
                                uncertainty={"core.length_m": 0.002})
    model = build_model(rotor, "branched")
    cache = ModelCache()
    first = budget_models(model, cache=cache)
    built = cache.misses
    second = budget_models(model, cache=cache)
    assert built == 2 + 3 + 1 and cache.misses == built  # moved +/-, three swaps, the refined mesh
    assert second.fine is first.fine and [m for _, m in second.swapped] == [m for _, m in first.swapped]
    fresh = budget_models(model)
    pairs = [(first.fine, fresh.fine)] + [(a, b) for (_, a), (_, b) in zip(first.swapped, fresh.swapped)]
    pairs += [(a, b) for (_, _, *ma), (_, _, *mb) in zip(first.moved, fresh.moved) for a, b in zip(ma, mb)]
    for a, b in pairs:
        for x, y in zip(a.matrices(None), b.matrices(None)):
            assert np.array_equal(x, y)
