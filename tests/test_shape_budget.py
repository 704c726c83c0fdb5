"""The shapes' part of the error budget (rotor_id.budget.shape_parts) against independent references.

- **discretisation**: the Richardson estimate at the stations against the exact, mesh-free reference's
  shapes (``rotor_id.reference``, no FE code): the FE error itself; and the observed order from
  ``h``, ``h/2``, ``h/4`` against the nominal ``p = 2``;
- **model form**: the shear swap's effect on the shapes against the exact reference's own
  Hutchinson -> Cowper change, both scaled onto the measured shape by the weighted least squares
  written out here (not the package's);
- the normalising station's convention, the reuse of the frequency budget's solves, and a fit with
  the exact reference's shapes: under ``measured`` the shapes' chi-square is the model's own mesh
  error, under the budget's parts it is within its distribution.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.stats

from rotor_id.budget import compute as budget_compute
from rotor_id.budget import solves as budget_solves
from rotor_id.budget.compute import budget_models, error_budget, error_budgets
from rotor_id.budget.discretisation import refined
from rotor_id.errors import InputError
from rotor_id.fit import fit_rotor
from rotor_id.io import load_rotor
from rotor_id.measured import MeasuredModes, MeasuredShapes
from rotor_id.modal.eigen import solve_modes
from rotor_id.modal.shapes import station_shapes
from rotor_id.models import build_model
from rotor_id.paper.tables import rotors_dir
from rotor_id.reference import from_rotor, mass_normalised_deflection_at, solve_reference

ROTOR = "400IIP"
KC = 3.0e10  # N/m
MODES = (0, 1, 2, 3)
N_STATIONS = 13
#: The stated amplitude noise of the synthetic shapes, a fraction of the largest |amplitude|.
AMPLITUDE_STD = 2e-4


def _rotor():
    return load_rotor(rotors_dir() / f"{ROTOR}.toml")


def _stations(rotor) -> np.ndarray:
    return np.linspace(0.005, rotor.shaft_length_m - 0.005, N_STATIONS)


def _exact_shapes(rotor, x, **options) -> np.ndarray:
    """The exact reference's surface deflection of the four lowest elastic modes at ``x``, (n_x, 4)."""
    modes = solve_reference(from_rotor(rotor, "branched", KC, **options), 4)
    return np.asarray(mass_normalised_deflection_at(modes, x, "surface"), float)[:, :4]


def _normalised(shapes: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """Each column normalised as ``rotor-id modal`` writes it (largest |a| = 1, positive) with its
    ``amplitude_std``: AMPLITUDE_STD everywhere but 0 at the normalising station."""
    out = []
    for a in shapes.T:
        j = int(np.argmax(np.abs(a)))
        a = a / a[j]
        s = np.full(a.size, AMPLITUDE_STD)
        s[j] = 0.0
        out.append((a, s))
    return out


def _measured_shapes(rotor, x, columns) -> MeasuredShapes:
    return MeasuredShapes(rotor=rotor.name, labels=(1, 2, 3, 4), positions_m=(x,) * 4,
                          amplitudes=tuple(a for a, _ in columns), amplitude_std=tuple(s for _, s in columns))


def _scaled(phi: np.ndarray, a: np.ndarray, s: np.ndarray) -> np.ndarray:
    """``phi`` scaled onto ``a`` by weighted least squares over the stations with s > 0 (by hand)."""
    keep = s > 0
    w = 1.0 / s[keep] ** 2
    c = np.sum(w * a[keep] * phi[keep]) / np.sum(w * phi[keep] ** 2)
    return c * phi


def _fe_at_stations(model, x) -> np.ndarray:
    modes = solve_modes(model, np.array([KC]), 4)
    return np.column_stack([station_shapes(modes, x, k)[0] for k in MODES])


def _shape_budget(model, shapes, f_hz):
    measured = MeasuredModes(rotor=shapes.rotor, labels=(1, 2, 3, 4), frequencies_hz=f_hz, std_hz=1e-3 * f_hz)
    return error_budgets(model, measured, [KC], MODES, shapes=shapes, shape_pairing=dict(zip((1, 2, 3, 4), MODES)))


@pytest.fixture(scope="module")
def exact_case():
    rotor = _rotor()
    x = _stations(rotor)
    columns = _normalised(_exact_shapes(rotor, x))
    model = build_model(rotor, "branched")
    f_hz = np.asarray(solve_reference(from_rotor(rotor, "branched", KC), 4).frequencies_hz, float)
    shapes = _measured_shapes(rotor, x, columns)
    return rotor, x, columns, model, shapes, f_hz, _shape_budget(model, shapes, f_hz)


def test_discretisation_part_is_the_fe_shapes_error_against_the_exact_reference(exact_case):
    """400IIP, branched, Kc = 3e10: per mode, the Richardson estimate at the 12 stations with a residual row
    against |q_FE - q_exact| (both scaled onto the exact shape as the residual scales them): the norms
    agree within 10 %, station by station within 25 % of the mode's largest error (tolerances set from
    the run, printed with -s: the worst station is a shaft end, where the 45 mm mesh is not yet
    asymptotic)."""
    rotor, x, columns, model, shapes, f_hz, (_, shape_budget) = exact_case
    fe = _fe_at_stations(model, x)
    largest = 0.0
    for i, (a, s) in enumerate(columns):
        estimate = shape_budget.discretisation[i]
        actual = np.abs(_scaled(fe[:, i], a, s) - a) * (s > 0)  # a is the exact shape itself
        ratio = np.linalg.norm(estimate) / np.linalg.norm(actual)
        worst = np.max(np.abs(estimate - actual)) / np.max(actual)
        print(f"mode {i + 1}: |Richardson| {np.linalg.norm(estimate):.3g}, |exact error| {np.linalg.norm(actual):.3g}, "
              f"ratio {ratio:.3f}, worst station {worst:.3f} of the largest error")
        assert ratio == pytest.approx(1.0, abs=0.10)
        assert worst < 0.25
        largest = max(largest, float(np.max(actual)))
    assert largest > 5 * AMPLITUDE_STD  # the mesh's error is real: larger than the stated amplitude noise


@pytest.mark.slow
def test_observed_order_of_the_station_shapes_is_the_nominal_rate(exact_case):
    """The scaled station shapes at h = 16, 8, 4 mm: log2 of successive differences' norms, per mode,
    within 0.25 of p = 2 (as run: 1.85-1.96; the frequencies' 1.83-1.86 on this model, docs/error_budget.md)."""
    rotor, x, columns, *_ = exact_case
    q = [_fe_at_stations(build_model(rotor, "branched", element_length_m=h), x) for h in (0.016, 0.008, 0.004)]
    for i, (a, s) in enumerate(columns):
        d1 = np.linalg.norm(_scaled(q[0][:, i], a, s) - _scaled(q[1][:, i], a, s))
        d2 = np.linalg.norm(_scaled(q[1][:, i], a, s) - _scaled(q[2][:, i], a, s))
        order = np.log2(d1 / d2)
        print(f"mode {i + 1}: observed order {order:.3f}")
        assert order == pytest.approx(2.0, abs=0.25)


def test_shear_swap_on_the_shapes_is_the_exact_references_own_swap(exact_case):
    """The shear_formula part per station against the exact reference's Cowper-minus-Hutchinson change of
    the scaled shapes (scaling by hand): the norms within 5 % per mode (as run at the default 45 mm
    mesh: 0.5-0.8 %; the FE swap carries the mesh's error of the difference, hence the margin)."""
    rotor, x, columns, model, shapes, f_hz, (_, shape_budget) = exact_case
    cowper = _exact_shapes(rotor, x, shear_formula="cowper")
    i_swap = shape_budget.model_form_swaps.index("shear_formula")
    for i, (a, s) in enumerate(columns):
        exact_change = np.abs(_scaled(cowper[:, i], a, s) - a) * (s > 0)
        fe_change = shape_budget.model_form_by_swap[i][i_swap]
        ratio = np.linalg.norm(fe_change) / np.linalg.norm(exact_change)
        print(f"mode {i + 1}: shear swap FE {np.linalg.norm(fe_change):.3g}, exact {np.linalg.norm(exact_change):.3g}, "
              f"ratio {ratio:.3f}")
        assert ratio == pytest.approx(1.0, abs=0.05)


def test_normalising_station_has_no_part_and_the_total_is_the_root_sum_square(exact_case):
    *_, (_, shape_budget) = exact_case
    rows = 0
    for i, s in enumerate(shape_budget.measurement):
        total = shape_budget.total[i]
        zero = s == 0
        assert zero.sum() == 1 and np.all(total[zero] == 0) and np.all(total[~zero] > 0)
        parts = (shape_budget.measurement, shape_budget.repeatability, shape_budget.discretisation,
                 shape_budget.model_form, shape_budget.geometry)
        np.testing.assert_allclose(total, np.sqrt(sum(p[i] ** 2 for p in parts)))
        assert all(np.all(p[i][zero] == 0) for p in parts)
        # the repeatability floor: 1 % (default) of the largest |amplitude| (1 here)
        np.testing.assert_allclose(shape_budget.repeatability[i][~zero], 0.01)
        rows += int((~zero).sum())
    d = shape_budget.to_dict()
    assert len(d["modes"]) == 4 and set(d["modes"][0]) >= {"measurement", "repeatability", "discretisation",
                                                           "model_form", "geometry", "total", "positions_m"}
    assert d["modes"][0]["model_form_swaps"].keys() == {"shear_formula", "layer_form", "ring_form"}
    assert rows == 4 * (N_STATIONS - 1)


def test_shapes_budget_makes_no_eigen_solve_of_its_own(exact_case, monkeypatch):
    """The shapes' parts come from the frequency budget's solves: as many eigen-solves with shapes as without."""
    rotor, x, columns, model, shapes, f_hz, _ = exact_case
    calls = []
    real = budget_solves.solve_modes

    def counting(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(budget_solves, "solve_modes", counting)
    models = budget_models(model)
    measured = MeasuredModes(rotor=rotor.name, labels=(1, 2, 3, 4), frequencies_hz=f_hz, std_hz=1e-3 * f_hz)
    error_budget(model, measured, [KC], MODES, models=models)
    without = len(calls)
    calls.clear()
    error_budgets(model, measured, [KC], MODES, models=models, shapes=shapes, shape_pairing=dict(zip((1, 2, 3, 4), MODES)))
    assert len(calls) == without == 1 + 1 + 3  # the model, the refined mesh, three swaps (no [uncertainty] table)
    assert budget_compute.PointSolves is budget_solves.PointSolves


@pytest.mark.slow
def test_fit_with_exact_shapes_under_the_budget(exact_case):
    """Exact-reference frequencies and shapes, Gaussian amplitude noise of AMPLITUDE_STD stated as
    amplitude_std (seed 3), frequencies' std_hz 1e-4 of f:

    - under ``measured`` the shapes' chi-square is far above its 99.9 % quantile (the mesh's own error
      in the shapes, up to 2e-3, is 10x the stated noise) and the formal interval misses Kc = 3e10;
    - under the budget with both repeatability floors 0 (only the model's own parts added) the
      chi-square is below that quantile: the parts account for the misfit (as run 46.8 on 47 dof with
      the model parts as rank-one terms of a covariance per mode; 13.8 when they were counted as
      independent per station). Its interval is printed, not asserted: on this seed it misses (as run
      [2.925e10, 2.992e10]; before the covariance [2.935e10, 2.992e10]): on the noise-free shapes the
      fitted Kc is 0.993 x the truth with the interval [0.982, 1.005] x it, and the amplitude noise of
      seed 3 moves it by a further 0.7 % (docs/error_budget.md);
    - with the default floors the quoted interval covers the truth.
    """
    rotor, x, columns, model, _, f_hz, _ = exact_case
    rng = np.random.default_rng(3)
    noisy = [(a + np.where(s > 0, AMPLITUDE_STD * rng.standard_normal(a.size), 0.0), s) for a, s in columns]
    shapes = _measured_shapes(rotor, x, noisy)
    measured = MeasuredModes(rotor=rotor.name, labels=(1, 2, 3, 4), frequencies_hz=f_hz, std_hz=1e-4 * f_hz)
    stated = fit_rotor(model, measured, shapes, noise_model="measured", per_mode=False)
    parts_only = fit_rotor(model, measured, shapes, per_mode=False, repeatability_pct=0.0, shape_repeatability_pct=0.0)
    default = fit_rotor(model, measured, shapes, per_mode=False)
    hi = scipy.stats.chi2.ppf(0.999, parts_only.dof)

    def quoted(r):
        return r.noise_test.ci95_birge[0] if r.noise_test.quote == "birge" else r.ci95[0]

    print(f"\nmeasured: chi2 {stated.chi2:.4g} on {stated.dof}, Kc {stated.value:.4g} formal {stated.ci95[0]}")
    for name, r in (("parts only", parts_only), ("default", default)):
        print(f"budget, {name}: chi2 {r.chi2:.4g} (shapes {r.chi2_shapes:.4g}), Kc {r.value:.4g}, quoted {quoted(r)}")
    assert stated.chi2_shapes > hi and not stated.ci95[0][0] <= KC <= stated.ci95[0][1]
    assert parts_only.shape_sigma_basis == "budget" and parts_only.shape_error_budget is not None
    assert parts_only.chi2 < hi
    assert quoted(default)[0] <= KC <= quoted(default)[1]


def test_shape_repeatability_option_is_checked():
    rotor = _rotor()
    model = build_model(rotor, "shaft")
    measured = MeasuredModes(rotor=rotor.name, labels=(1, 2), frequencies_hz=np.array([100.0, 300.0]))
    with pytest.raises(InputError, match="shape_repeatability_pct"):
        fit_rotor(model, measured, noise_model="measured", shape_repeatability_pct=1.0)
    with pytest.raises(InputError, match="shape_repeatability_pct"):
        fit_rotor(model, measured, shape_repeatability_pct=-1.0)


def test_shaft_modulus_moves_the_frequencies_and_not_the_shapes(exact_case):
    """The 'shaft' model: every stiffness is proportional to E and the masses do not depend on it, so the
    mode shapes do not depend on E (closed form): the shapes' geometry part of the modulus is zero to
    rounding while the frequencies' is f (sqrt(1 + s/E) - sqrt(1 - s/E)) / 2."""
    rotor, x, columns, *_ = exact_case
    step = 4.0e9
    rotor = dataclasses.replace(rotor, uncertainty=(("shaft.material.youngs_modulus_pa", step),))
    model = build_model(rotor, "shaft")
    shapes = _measured_shapes(rotor, x, columns)
    f_hz = np.asarray(solve_modes(model, np.array([]), 4).frequencies_hz, float)
    measured = MeasuredModes(rotor=rotor.name, labels=(1, 2, 3, 4), frequencies_hz=f_hz, std_hz=1e-3 * f_hz)
    budget, shape_budget = error_budgets(model, measured, [], MODES, shapes=shapes,
                                         shape_pairing=dict(zip((1, 2, 3, 4), MODES)))
    e = rotor.material.youngs_modulus_pa
    np.testing.assert_allclose(budget.geometry_hz, f_hz * (np.sqrt(1 + step / e) - np.sqrt(1 - step / e)) / 2, rtol=1e-8)
    assert shape_budget.geometry_paths == ("shaft.material.youngs_modulus_pa",)
    assert max(float(np.max(g)) for g in shape_budget.geometry) < 1e-9


GEOMETRY = (("core.mass_kg", 0.5), ("core.outer_diameter_m", 1e-3))


def test_shapes_geometry_part_is_linear_over_its_step(exact_case):
    """Per [uncertainty] path (400IIP, branched): the shapes' geometry part (secant over +/- s) against the
    secant over +/- s/10 times 10, both models moved and shapes scaled here, not by the package: within
    3 % at every station the path moves by more than 1e-6 (as run: within 0.5 %)."""
    from rotor_id.value_paths import get_value, replace_value

    rotor, x, columns, *_ = exact_case
    rotor = dataclasses.replace(rotor, uncertainty=GEOMETRY)
    model = build_model(rotor, "branched")
    shapes = _measured_shapes(rotor, x, columns)
    f_hz = np.asarray(solve_modes(model, np.array([KC]), 4).frequencies_hz, float)
    _, shape_budget = _shape_budget(model, shapes, f_hz)
    for j, (path, s) in enumerate(GEOMETRY):
        small = []
        for sign in (1.0, -1.0):
            moved = replace_value(rotor, path, get_value(rotor, path) + sign * s / 10)
            small.append(_fe_at_stations(build_model(moved, "branched"), x))
        for i, (a, sig) in enumerate(columns):
            secant = 10 * np.abs(_scaled(small[0][:, i], a, sig) - _scaled(small[1][:, i], a, sig)) / 2 * (sig > 0)
            part = shape_budget.geometry_by_path[i][j]
            moves = secant > 1e-6
            print(f"{path} mode {i + 1}: largest part {part.max():.3g}, worst ratio "
                  f"{np.max(np.abs(part[moves] / secant[moves] - 1)) if moves.any() else 0:.2e}")
            np.testing.assert_allclose(part[moves], secant[moves], rtol=1e-3)
    # the paths' signed vectors are kept, and enter the fit's covariance per station (RANK_ONE_TERMS)
    noise = shape_budget.as_noise()
    for i, label in enumerate(shape_budget.labels):
        geo = shape_budget.model_terms[i][-len(GEOMETRY):]
        np.testing.assert_allclose(np.abs(geo), shape_budget.geometry_by_path[i], rtol=1e-14)
        assert noise[label].names == ("discretisation", "model_form:shear_formula", "model_form:layer_form",
                                      "model_form:ring_form")
        np.testing.assert_allclose(noise[label].independent_std**2, shape_budget.measurement[i] ** 2
                                   + shape_budget.repeatability[i] ** 2 + shape_budget.geometry[i] ** 2, rtol=1e-12)
        np.testing.assert_allclose(noise[label].sigma, shape_budget.total[i], rtol=1e-12)


def test_model_parts_enter_as_signed_rank_one_terms(exact_case):
    """The shapes' noise of a fit (``as_noise``): per mode the independent parts on the diagonal and each
    model term (discretisation, each swap; no [uncertainty] table here) one signed station vector whose
    |value| is that part per station; sqrt(diag C) is the per-station total."""
    *_, (_, shape_budget) = exact_case
    noise = shape_budget.as_noise()
    assert shape_budget.model_term_names == ("discretisation", "model_form:shear_formula", "model_form:layer_form",
                                             "model_form:ring_form")
    for i, label in enumerate(shape_budget.labels):
        terms = shape_budget.model_terms[i]
        np.testing.assert_allclose(np.abs(terms[0]), shape_budget.discretisation[i], rtol=1e-14)
        np.testing.assert_allclose(np.abs(terms[1:]), shape_budget.model_form_by_swap[i], rtol=1e-14)
        np.testing.assert_allclose(noise[label].sigma, shape_budget.total[i], rtol=1e-12)
        np.testing.assert_array_equal(noise[label].rows, shape_budget.measurement[i] > 0)
    d = shape_budget.to_dict()
    assert "rank-one" in d["noise_structure"] and d["model_term_names"][0] == "discretisation"
    assert set(d["modes"][0]["model_terms"]) == set(shape_budget.model_term_names)


def test_fit_chi_square_under_the_budget_is_the_dense_one(exact_case):
    """The shapes' chi-square of a budgeted fit equals ``e^T C^-1 e`` mode by mode, with ``C`` made here from
    the budget the fit used (its independent parts and signed terms), ``e = a - c phi`` and ``c`` the
    generalised least-squares scale, by numpy.linalg.solve on the dense C at the fitted point."""
    from rotor_id.modal.shapes import shape_pairing_map

    rotor, x, columns, model, shapes, f_hz, _ = exact_case
    measured = MeasuredModes(rotor=rotor.name, labels=(1, 2, 3, 4), frequencies_hz=f_hz, std_hz=1e-3 * f_hz)
    result = fit_rotor(model, measured, shapes, per_mode=False, shape_repeatability_pct=0.0)
    used = result.shape_error_budget
    assert used is not None and used.model_terms and result.to_dict()["shape_error_budget"]["noise_structure"]
    pairing = shape_pairing_map(measured, shapes, result.pairing)
    modes = solve_modes(model, np.asarray(result.all_values, float), 6)
    total = 0.0
    for i, label in enumerate(used.labels):
        a, keep = shapes.for_mode(label)[1], used.measurement[i] > 0
        phi = station_shapes(modes, x, pairing[label])[0][keep]
        t = used.model_terms[i][:, keep]
        c_mat = np.diag(used.measurement[i][keep] ** 2 + used.repeatability[i][keep] ** 2) + t.T @ t
        ci_phi = np.linalg.solve(c_mat, phi)
        e = a[keep] - (a[keep] @ ci_phi) / (phi @ ci_phi) * phi
        total += float(e @ np.linalg.solve(c_mat, e))
    print(f"\nshapes' chi2: fit {result.chi2_shapes:.6g}, dense {total:.6g} on {result.dof} dof (whole fit)")
    # 1e-6: the fit's point is stored through its log10 fit variable and solved again here (as run 1.4e-8)
    assert result.chi2_shapes == pytest.approx(total, rel=1e-6)
