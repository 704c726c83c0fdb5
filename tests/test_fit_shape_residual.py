"""The shape residual: hand computations, invariances, and its exact Jacobian against finite differences.

The measured amplitudes in the Jacobian checks are fixed numbers (another
model's shapes plus noise); the check is of the derivative, not of an
identification.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rotor_id.errors import InputError
from rotor_id.modal.shapes.residual import mode_shape_residual, shape_residuals
from rotor_id.io import MeasuredShapes, load_rotor
from rotor_id.modal import solve_modes
from rotor_id.models import build_model

ROTOR = load_rotor(Path(__file__).resolve().parents[1] / "measurements" / "rotors" / "250IVP.toml")  # core 0.285..0.620 of 0.905 m
# stations off the nodes (so dS/dp counts), inside the core span and outside, on the left ring's face (core start)
STATIONS = np.array([0.0, 0.0731, 0.1537, 0.2513, ROTOR.core.start_m, 0.3577, 0.4113, 0.5243, 0.6011, 0.7459, 0.8503, ROTOR.shaft_length_m])
LABELS = (1, 2, 3)
FD_STEP = 1e-4  # relative, 4-point stencil
FD_RTOL = 1e-5  # measured (pytest -s): 6.2e-8 to 8.6e-7 over the cases; a margin of 10


def test_hand_computed_residual_and_scale():
    a, s, phi = np.array([1.0, 2.0, 3.0]), np.array([1.0, 1.0, 2.0]), np.array([1.0, 1.0, 1.0])
    out = mode_shape_residual(a, s, phi)
    c = (1 + 2 + 3 / 4) / (1 + 1 + 1 / 4)  # sum a phi / s^2 over sum phi^2 / s^2
    assert out.scale == pytest.approx(c, rel=1e-15)
    np.testing.assert_allclose(out.residual, [(1 - c) / 1, (2 - c) / 1, (3 - c) / 2], rtol=1e-14)
    assert out.mac == pytest.approx(36.0 / (14.0 * 3.0), rel=1e-14)


def test_zero_sigma_at_the_normalising_station_leaves_it_out():
    """formats.md section 3: sigma 0 where the amplitude is 1 (as ``rotor-id modal`` writes it): that station is
    left out of the residual and of the scale; the result equals the hand computation over the other stations."""
    a, phi = np.array([0.4, 1.0, -0.6, 0.2]), np.array([0.5, 0.9, -0.5, 0.3])
    s = np.array([0.02, 0.0, 0.05, 0.01])
    dphi = np.array([[1.0], [2.0], [-1.0], [0.5]])
    out = mode_shape_residual(a, s, phi, dphi)
    keep = [0, 2, 3]
    w = 1 / s[keep] ** 2
    c = np.sum(a[keep] * phi[keep] * w) / np.sum(phi[keep] ** 2 * w)
    assert out.scale == pytest.approx(c, rel=1e-14)
    np.testing.assert_allclose(out.residual, (a[keep] - c * phi[keep]) / s[keep], rtol=1e-13)
    np.testing.assert_allclose(out.jacobian, mode_shape_residual(a[keep], s[keep], phi[keep], dphi[keep]).jacobian, rtol=1e-13)
    assert out.mac == pytest.approx((a @ phi) ** 2 / ((a @ a) * (phi @ phi)), rel=1e-14)  # MAC: every station


def test_residual_is_invariant_to_the_model_scale_and_in_the_measured_scale():
    rng = np.random.default_rng(1)
    a, phi, s = rng.normal(size=6), rng.normal(size=6), rng.uniform(0.05, 0.2, size=6)
    base = mode_shape_residual(a, s, phi, np.ones((6, 2)))
    for alpha in (-3.0, 1e-6, 250.0):  # model normalisation and sign
        other = mode_shape_residual(a, s, alpha * phi, alpha * np.ones((6, 2)))
        np.testing.assert_allclose(other.residual, base.residual, rtol=1e-12)
        np.testing.assert_allclose(other.jacobian, base.jacobian, rtol=1e-10)
    beta = -7.0  # measured scale: amplitudes and their sigma scale together
    np.testing.assert_allclose(mode_shape_residual(beta * a, abs(beta) * s, phi).residual, np.sign(beta) * base.residual, rtol=1e-12)


def test_non_positive_sigma_and_zero_model_shape_are_refused():
    with pytest.raises(InputError, match="must be positive"):  # zero where the amplitude is not 1
        mode_shape_residual(np.array([1.0, 0.5, 0.2]), np.array([0.1, 0.0, 0.1]), np.arange(3.0))
    with pytest.raises(InputError, match="must be positive"):  # a second zero at amplitude 1
        mode_shape_residual(np.array([1.0, 1.0, 0.2]), np.array([0.0, 0.0, 0.1]), np.arange(3.0))
    sigma = np.full(50, 0.01)
    sigma[6] = -0.02
    with pytest.raises(InputError) as info:
        mode_shape_residual(np.linspace(-1, 1, 50), sigma, np.linspace(-1, 1, 50))
    assert "station 7 of 50" in str(info.value) and "-0.02" in str(info.value)
    assert "0.01" not in str(info.value)  # names the bad value, not the whole list
    with pytest.raises(InputError, match="model shape is zero"):
        mode_shape_residual(np.ones(3), np.full(3, 0.1), np.zeros(3))


def _measured(seed: int = 0) -> MeasuredShapes:
    """Fixed amplitudes: the unbranched model's shapes at the stations, other scales, plus noise."""
    truth = solve_modes(build_model(ROTOR, "unbranched"), [2e10], 3).surface_deflection_at(STATIONS)
    rng = np.random.default_rng(seed)
    amps = tuple(k * (truth[:, i] / np.abs(truth[:, i]).max() + 0.02 * rng.normal(size=STATIONS.size))
                 for i, k in enumerate((3.0, -0.5, 12.0)))
    return MeasuredShapes(ROTOR.name, LABELS, tuple(STATIONS for _ in LABELS), amps)


@pytest.mark.parametrize(
    "name, extensions, values",
    [("branched", (), [3e9]), ("branched", ("core_shear",), [5e10, 0.4]), ("equivalent", (), [0.25])],
)
def test_jacobian_matches_central_finite_differences(name, extensions, values):
    model = build_model(ROTOR, name, extensions=extensions)
    shapes = _measured()
    sigma = {label: 0.02 * np.abs(a).max() * np.ones(a.size) for label, a in zip(LABELS, shapes.amplitudes)}
    pairing = {1: 0, 2: 1, 3: 2}
    values = np.asarray(values, float)
    res = shape_residuals(solve_modes(model, values, 3), shapes, pairing, sigma)
    assert res.residual.shape == (3 * STATIONS.size,) and res.jacobian.shape == (3 * STATIONS.size, model.n_parameters)
    assert res.dof == 3 * (STATIONS.size - 1) and res.label_of_row.tolist() == [k for k in LABELS for _ in STATIONS]
    for j, v in enumerate(values):
        h = FD_STEP * v

        def r(steps):
            p = values.copy()
            p[j] += steps * h
            return shape_residuals(solve_modes(model, p, 3), shapes, pairing, sigma, jacobian=False).residual

        fd = (-r(2) + 8 * r(1) - 8 * r(-1) + r(-2)) / (12 * h)
        err = np.abs(fd - res.jacobian[:, j]).max() / np.abs(res.jacobian[:, j]).max()
        print(f"\n{model.name} d r / d {model.parameter_names[j]}: p max|dr/dp| = {v * np.abs(fd).max():.3g}; "
              f"max |FD - exact| / max |exact| = {err:.2g}")
        assert err < FD_RTOL


def test_labels_without_pairing_are_skipped_and_mac_is_reported():
    model = build_model(ROTOR, "branched")
    shapes = _measured()
    sigma = {label: np.full(STATIONS.size, 0.1) for label in LABELS}
    res = shape_residuals(solve_modes(model, None, 3), shapes, {1: 0, 3: 2}, sigma, jacobian=False)
    assert res.labels == (1, 3) and res.model_modes == (0, 2) and res.jacobian is None
    assert res.residual.size == 2 * STATIONS.size and res.dof == 2 * (STATIONS.size - 1)
    assert np.all((res.mac > 0.5) & (res.mac <= 1.0))
    assert res.chi2 == pytest.approx(float(res.residual @ res.residual))
