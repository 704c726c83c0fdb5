"""The amplitude-sigma estimator: hand computation, the file's std taking precedence, and its bias over seeds.

The bias check draws shapes as the fitted model's own shape + Gaussian noise of
known sigma (each mode in another scale and sign): it checks the estimator,
not an identification (no truth-vs-model question arises).
"""

from __future__ import annotations

import numpy as np
import pytest

from rotor_id.errors import InputError
from rotor_id.modal.shapes.sigma import amplitude_sigma, pooled_relative_sigma
from rotor_id.io import MeasuredShapes
from rotor_id.modal import solve_modes
from rotor_id.models import build_model

from rotor_id.geometry import Core, Material, Rotor, ShaftSegment

ROTOR = Rotor(
    "sigma-rotor",
    Material(youngs_modulus_pa=2.05e11, poisson_ratio=0.29, density_kg_m3=7850.0),
    (ShaftSegment(0.25, 0.065), ShaftSegment(0.3, 0.08), ShaftSegment(0.3, 0.065)),
    core=Core(start_m=0.26, length_m=0.28, outer_diameter_m=0.2, mass_kg=35.0),
)
SEEDS = 400
SIGMA_REL = 0.03  # noise: this fraction of each mode's RMS amplitude over its stations


def test_pooled_sigma_by_hand():
    phi = [np.array([1.0, 1.0, 1.0, 1.0]), np.array([1.0, -1.0, 1.0])]
    a = [np.array([2.1, 1.9, 2.0, 2.0]), np.array([-0.5, 0.5, -0.6])]
    rel, rho, dof = pooled_relative_sigma(a, phi)
    # mode 1: c = 2, e = (0.1, -0.1, 0, 0), rho = 2; mode 2: c = -1.6/3, rho = 1.6/3, e = a - c phi
    c2 = -1.6 / 3
    e2 = a[1] - c2 * phi[1]
    expected = np.sqrt((0.02 / 4 + float(e2 @ e2) / c2**2) / (3 + 2))
    assert dof == 5 and rho == pytest.approx([2.0, 1.6 / 3], rel=1e-14) and rel == pytest.approx(expected, rel=1e-12)
    assert pooled_relative_sigma(a, phi, n_fitted_parameters=2)[2] == 3
    with pytest.raises(InputError, match="degree"):
        pooled_relative_sigma([np.ones(2)], [np.ones(2)], n_fitted_parameters=1)


def _noisy_shapes(truth: np.ndarray, stations: np.ndarray, rng, std=None) -> tuple[MeasuredShapes, np.ndarray]:
    """Each mode: unit-RMS model shape + N(0, SIGMA_REL^2) noise, then scaled by a random factor and sign."""
    scales = rng.choice([-1.0, 1.0], truth.shape[1]) * 10 ** rng.uniform(-2, 2, truth.shape[1])
    amps = tuple(k * (truth[:, i] / np.sqrt(np.mean(truth[:, i] ** 2)) + SIGMA_REL * rng.normal(size=stations.size))
                 for i, k in enumerate(scales))
    labels = tuple(range(1, truth.shape[1] + 1))
    return MeasuredShapes("sigma-rotor", labels, tuple(stations for _ in labels), amps, amplitude_std=std), np.abs(scales) * SIGMA_REL


def test_estimator_bias_over_seeds():
    modes = solve_modes(build_model(ROTOR, "branched"), [2e10], 4)
    stations = np.linspace(0.0, ROTOR.shaft_length_m, 9)
    truth = modes.surface_deflection_at(stations)
    pairing = {1: 0, 2: 1, 3: 2, 4: 3}
    rng = np.random.default_rng(2026)
    ratios = []
    for _ in range(SEEDS):
        shapes, sigma_true = _noisy_shapes(truth, stations, rng)
        est = amplitude_sigma(modes, shapes, pairing)
        assert all(est.estimated) and est.dof == 4 * (9 - 1)
        ratios.append([v[0] / s for v, s in zip(est.values, sigma_true)])  # one sigma per mode, own scale
    ratios = np.asarray(ratios)  # (SEEDS, n_modes): sigma_hat / sigma_true per mode
    mean, se = ratios.mean(), ratios[:, 0].std(ddof=1) / np.sqrt(SEEDS)
    sq = (ratios[:, 0] ** 2).mean()
    # chi with 32 dof: E[sigma_hat / sigma] = sqrt(2/32) Gamma(33/2) / Gamma(16) = 0.9922
    print(f"\n{SEEDS} seeds, dof 32: mean sigma_hat/sigma_true = {mean:.4f} (s.e. {se:.4f}), "
          f"per mode {np.round(ratios.mean(axis=0), 4)}; mean (sigma_hat/sigma_true)^2 = {sq:.4f}")
    assert abs(mean - 0.9922) < 4 * se
    assert abs(sq - 1.0) < 4 * (ratios[:, 0] ** 2).std(ddof=1) / np.sqrt(SEEDS)


def test_the_file_std_takes_precedence_and_only_missing_modes_are_pooled():
    modes = solve_modes(build_model(ROTOR, "branched"), [2e10], 4)
    stations = np.linspace(0.0, ROTOR.shaft_length_m, 9)
    truth = modes.surface_deflection_at(stations)
    given = np.full(9, 0.123)
    std = (given, np.full(9, np.nan), np.full(9, np.nan), np.full(9, np.nan))
    shapes, _ = _noisy_shapes(truth, stations, np.random.default_rng(3), std)
    est = amplitude_sigma(modes, shapes, {1: 0, 2: 1, 3: 2, 4: 3})
    assert est.estimated == (False, True, True, True) and est.dof == 3 * 8
    np.testing.assert_array_equal(est.as_mapping()[1], given)
    only = amplitude_sigma(modes, shapes, {1: 0})
    assert only.relative_sigma is None and only.dof == 0 and only.estimated == (False,)
