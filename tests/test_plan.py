"""The test plan (rotor_id.plan): information against finite differences, the search against brute force,
the driving point against the exact reference solver, the band's warnings, the candidates' rules."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from rotor_id.errors import InputError, ModelError
from rotor_id.modal.shapes.residual import shape_residuals
from rotor_id.geometry import Disc
from rotor_id.io import load_rotor
from rotor_id.measured import MeasuredShapes
from rotor_id.modal import solve_modes
from rotor_id.models import build_model
from rotor_id.paper.tables import rotors_dir
from rotor_id.plan import (candidate_positions, check_band, check_candidates, effective_independence, greedy_exchange,
                           plan_data, plan_test, uniform_stations)
from rotor_id.plan.objective import columns, fisher_information, noncentralities, objective, reference_strength_sq
from rotor_id.reference import from_rotor, mass_normalised_deflection_at, solve_reference


@pytest.fixture(scope="module")
def rotor():
    return load_rotor(rotors_dir() / "225IIP.toml")


def _chi2(model, u: float, u0: float, stations_m, data) -> float:
    """The fit's chi-square (frequencies and shapes, rotor_id.modal.shapes.residual) at fit variable ``u`` for
    noise-free data made at ``u0``, with the plan's sigmas (frequencies) and shape_std (shapes)."""
    def at(v):
        return solve_modes(model, [10.0**v], data.n_modes + 1)

    m0, m = at(u0), at(u)
    n = data.n_modes
    freq = (m.frequencies_hz[:n] - m0.frequencies_hz[:n]) / data.sigma_hz
    from rotor_id.modal import station_matrix
    amps = station_matrix(model, stations_m, m0.parameter_values) @ m0.shapes[:, :n]
    shapes = MeasuredShapes(rotor="225IIP", labels=tuple(range(1, n + 1)),
                            positions_m=tuple(np.asarray(stations_m) for _ in range(n)),
                            amplitudes=tuple(amps[:, k] / np.abs(amps[:, k]).max() for k in range(n)))
    # the plan's shape scale is each mode's largest over the candidates; these stations include that candidate
    scale_ratio = [np.abs(amps[:, k]).max() / np.abs(station_matrix(model, data.candidates_m, m0.parameter_values)
                                                      @ m0.shapes[:, k]).max() for k in range(n)]
    sigma = {k + 1: np.full(len(stations_m), data.shape_std / scale_ratio[k]) for k in range(n)}
    sr = shape_residuals(m, shapes, {k + 1: k for k in range(n)}, sigma, jacobian=False)
    return float(freq @ freq + sr.chi2)


def test_fisher_information_is_half_the_chi_square_curvature(rotor):
    """I(S) = b.b (Nelson's exact derivatives) against the central second difference of the fit's chi-square
    at zero residual (Gauss-Newton is exact there: chi2 = |r(u)|^2, r(u0) = 0, d2chi2/du2 = 2 b.b)."""
    cands = np.linspace(0.0, rotor.shaft_length_m, 21)[[0, 3, 6, 14, 17, 20]]
    data = plan_data(rotor, "branched", candidates_m=cands, mechanisms=())
    model = build_model(rotor, "branched")
    u0 = math.log10(data.value)
    stations = [0, 1, 2, 3, 4, 5]
    info = fisher_information(columns(data, stations))
    info_freq = fisher_information(columns(data, None))
    h = 1e-3  # decades; the second difference's truncation error ~ h^2 relative, rounding ~ 1e-16 / h^2
    c0 = _chi2(model, u0, u0, data.candidates_m[stations], data)
    fd = (_chi2(model, u0 + h, u0, data.candidates_m[stations], data) - 2 * c0
          + _chi2(model, u0 - h, u0, data.candidates_m[stations], data)) / (2 * h * h)
    assert c0 < 1e-20
    assert info > 1.001 * info_freq  # the shapes add information here
    assert fd == pytest.approx(info, rel=1e-5)  # measured 6e-7 at h = 1e-3 (6e-5 at 1e-2: the O(h^2) truncation)


def test_detection_noncentrality_of_frequencies_is_the_closed_form(rotor):
    """Frequencies only, one mechanism: lambda = |m|^2 - (m.b)^2/|b|^2 of the columns df/sigma (closed form)."""
    data = plan_data(rotor, "branched", candidates_m=[0.0, 0.2, 0.6, 0.8], mechanisms=("core_mass",))
    b = data.df_du / data.sigma_hz
    m = data.mechanisms[0].df_hz / data.sigma_hz
    lam = noncentralities(columns(data, None))[0]
    assert lam == pytest.approx(m @ m - (m @ b) ** 2 / (b @ b), rel=1e-12)
    assert 0 < lam < m @ m


def test_greedy_exchange_finds_the_brute_force_optimum(rotor):
    grid = np.linspace(0.0, rotor.shaft_length_m, 21)
    for idx, mechs, n in (([0, 2, 4, 6, 8, 12, 14, 16, 18, 20], ("core_mass", "end_mass_left", "core_shear",
                                                                  "shaft_diameter_left"), 3),
                          ([0, 1, 3, 5, 7, 13, 15, 17, 19, 20], ("core_position", "end_mass_right", "shaft_modulus"), 4)):
        data = plan_data(rotor, "branched", candidates_m=grid[idx], mechanisms=mechs)
        t_sq = reference_strength_sq(data)

        def score(s):
            return objective(data, s, t_sq)

        best = max(itertools.combinations(range(len(idx)), n), key=score)
        found, _ = greedy_exchange(score, len(idx), n)
        assert score(found) == pytest.approx(score(best), rel=1e-12)


def test_effective_independence_keeps_the_independent_rows():
    """Two modes on four candidates: a row repeating another's direction with a smaller norm goes first."""
    phi = np.array([[1.0, 0.0], [0.0, 1.0], [0.1, 0.1], [1.0, 1.0]])
    assert effective_independence(phi, 3) == (0, 1, 3)
    assert uniform_stations(np.array([0.0, 0.1, 0.5, 0.9, 1.0]), 1.0, 3) == (0, 2, 4)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["225IIP", "400IIP", "250IVP"])
def test_driving_point_is_never_at_a_node(name):
    """The driving point's amplitude in every planned mode, from the exact reference solver (no FE code), is a
    large share of that mode's largest over the candidates, and no mode changes sign near it."""
    rot = load_rotor(rotors_dir() / f"{name}.toml")
    plan = plan_test(rot, "branched", n_stations=4)
    ref = solve_reference(from_rotor(rot, "branched", plan.value), len(plan.frequencies_hz))
    grid = np.linspace(0.0, rot.shaft_length_m, 401)
    w = mass_normalised_deflection_at(ref, grid, "surface")
    at = mass_normalised_deflection_at(ref, np.array([plan.driving_point_m]), "surface")[0]
    top = np.abs(mass_normalised_deflection_at(ref, plan.candidates_m, "surface")).max(axis=0)
    assert np.all(np.abs(at) / top > 0.3)  # found: 1.0 at a shaft end on these rotors
    for k in range(w.shape[1]):
        nodes = grid[:-1][np.sign(w[:-1, k]) != np.sign(w[1:, k])]
        assert nodes.size and np.min(np.abs(nodes - plan.driving_point_m)) > 0.05 * rot.shaft_length_m


@pytest.mark.slow
def test_band_warns_for_a_needed_mode_outside(rotor):
    plan = plan_test(rotor, "branched", n_stations=4, band_hz=(0.0, 2000.0))
    assert plan.modes_in_band == (1, 2)
    assert "band_warning" in plan.flags
    assert any("mode 3" in w and "outside the band" in w for w in plan.warnings)
    assert any("mode 4" in w for w in plan.warnings)
    assert plan.automac.shape == (2, 2)
    clean = plan_test(rotor, "branched", n_stations=4)
    assert clean.modes_in_band == (1, 2, 3, 4) and not any("outside the band" in w for w in clean.warnings)
    with pytest.raises(InputError, match="no planned mode"):
        check_band(clean.frequencies_hz, (5000.0, 6000.0))
    short = check_band(np.array([500.0, 1000.0]), (0.0, 1100.0))
    assert any("below 1250 Hz" in w for w in short.warnings)


def test_band_warns_for_a_mechanism_seen_outside_the_band():
    out = check_band(np.array([500.0, 1000.0, 2500.0]), (0.0, 1500.0), kept_fraction={"core_shear": 0.2, "core_mass": 0.9})
    assert any("core_shear" in w for w in out.warnings) and not any("core_mass" in w for w in out.warnings)


def test_candidates_avoid_rings_discs_and_core_faces(rotor):
    x = candidate_positions(rotor)
    core = rotor.core
    for ring in rotor.rings:
        plate = rotor.ring_plate_m(ring)
        lo, hi = (plate - ring.length_m, plate) if ring.side == "left" else (plate, plate + ring.length_m)
        assert not np.any((x > lo) & (x < hi))
    assert np.min(np.abs(x[:, None] - np.array([core.start_m, core.end_m])[None, :])) > 0.004 * rotor.shaft_length_m
    assert x[0] == 0.0 and x[-1] == pytest.approx(rotor.shaft_length_m)
    inside_ring = rotor.ring_plate_m(rotor.rings[0]) - 0.5 * rotor.rings[0].length_m
    with pytest.raises(InputError, match="shorting ring"):
        check_candidates(rotor, [0.0, inside_ring, 0.7])
    with pytest.raises(InputError, match="off the shaft"):
        check_candidates(rotor, [0.0, 2.0])
    from dataclasses import replace
    with_disc = replace(rotor, discs=(Disc(0.05, 1.0),))
    assert not np.any(np.abs(candidate_positions(with_disc) - 0.05) < 0.02 * rotor.shaft_length_m)


@pytest.mark.slow
def test_bad_planning_inputs_are_refused(rotor):
    with pytest.raises(ModelError, match="parameters"):
        plan_test(rotor, "shaft")
    with pytest.raises(InputError, match="sigma_hz"):
        plan_test(rotor, "branched", sigma_hz=[1.0, 2.0])
    with pytest.raises(InputError, match="stations"):
        plan_test(rotor, "branched", n_stations=100)


def test_sigma_hz_weights_the_frequencies(rotor):
    """A per-mode sigma (an error budget's) is used as given: doubling it halves the frequency information."""
    base = plan_data(rotor, "branched", candidates_m=[0.0, 0.4, 0.8], mechanisms=())
    doubled = plan_data(rotor, "branched", candidates_m=[0.0, 0.4, 0.8], mechanisms=(), sigma_hz=2 * base.sigma_hz)
    assert fisher_information(columns(doubled, None)) == pytest.approx(fisher_information(columns(base, None)) / 4, rel=1e-12)
    assert doubled.sigma_basis.startswith("given")
