"""Nelson's mode-shape derivatives against central finite differences of the eigen-solve.

Every core model with a parameter, and extension parameters. The FD shapes
are sign-aligned with the nominal ones (sign of phi(p+h)^T M phi(p)) before
differencing. Run ``pytest -s`` for the measured agreement.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from rotor_id.errors import RepeatedEigenvalueError, SolverError
from rotor_id.geometry import Core, Material, Ring, Rotor, ShaftSegment
from rotor_id.io import load_rotor
from rotor_id.modal import solve_modes
from rotor_id.modal.shape_sensitivity import mode_shape_sensitivities
from rotor_id.models import build_model

# An asymmetric rotor (core off centre, one ring), so no two modes cross near the cases.
ROTOR = Rotor(
    "asymmetric",
    Material(youngs_modulus_pa=2.05e11, poisson_ratio=0.29, density_kg_m3=7850.0),
    (ShaftSegment(0.2, 0.06), ShaftSegment(0.3, 0.085), ShaftSegment(0.35, 0.07)),
    core=Core(start_m=0.22, length_m=0.24, outer_diameter_m=0.2, mass_kg=40.0, yoke_diameter_m=0.12),
    rings=(Ring("right", length_m=0.02, outer_diameter_m=0.19, mass_kg=2.0, cg_offset_m=0.01),),
)
N_MODES = 4
# Fourth-order central stencil, relative step 1e-3 (in p itself, log-scale or not).
# Measured (pytest -s): relative errors 1.0e-10 to 1.8e-7 per mode over these cases; steps
# of 1e-4 and 1e-5 give larger errors (eigenvector round-off ~1e-12 / step), so the
# FD is the limiting accuracy. 2e-6 leaves a margin of about 10 over the worst seen.
FD_STEP = 1e-3
FD_RTOL = 2e-6

FINE_H_M = 0.009  # 252 DOFs (branched), above DENSE_MAX_DOF
CASES = [
    pytest.param("equivalent", (), [0.2], None, id="equivalent-pt"),
    pytest.param("unbranched", (), [3e10], None, id="unbranched-E_core"),
    pytest.param("branched", (), [5.1e10], None, id="branched-Kc-default"),
    pytest.param("branched", (), [1e9], None, id="branched-Kc-low"),
    pytest.param("branched", ("core_shear",), [5.1e10, 0.3], None, id="branched+core_shear"),
    pytest.param("unbranched", ("shaft_modulus",), [3e10, 1.05], None, id="unbranched+shaft_modulus"),
    pytest.param("branched", ("interface_rotation",), [5.1e10, 3e7], None, id="branched+interface_rotation"),
    # a mesh above DENSE_MAX_DOF: the modes (and their differences) come from the banded Krylov solve
    pytest.param("branched", ("core_shear",), [5.1e10, 0.3], FINE_H_M, id="branched+core_shear-fine-mesh"),
]


def _aligned_shapes(model, values, reference):
    shapes = solve_modes(model, values, N_MODES).shapes
    _, m = model.sparse_matrices(values)
    return shapes * np.sign(np.einsum("ij,ij->j", shapes, m @ reference))


@pytest.mark.parametrize("name, extensions, values, element_length_m", CASES)
def test_nelson_matches_central_finite_differences(name, extensions, values, element_length_m):
    model = build_model(ROTOR, name, extensions=extensions, element_length_m=element_length_m)
    values = np.asarray(values, float)
    modes = solve_modes(model, values, N_MODES)
    exact = mode_shape_sensitivities(modes)
    assert exact.shape == (model.n_dof, N_MODES, model.n_parameters)
    for j, v in enumerate(values):
        h = FD_STEP * v

        def at(steps):
            p = values.copy()
            p[j] += steps * h
            return _aligned_shapes(model, p, modes.shapes)

        fd = (-at(2) + 8 * at(1) - 8 * at(-1) + at(-2)) / (12 * h)
        rel = np.linalg.norm(fd - exact[:, :, j], axis=0) / np.linalg.norm(exact[:, :, j], axis=0)
        size = v * np.linalg.norm(exact[:, :, j], axis=0) / np.linalg.norm(modes.shapes, axis=0)
        print(f"\n{model.name} {model.parameter_names[j]}={v:g}: p |dphi/dp| / |phi| = {np.array2string(size, precision=2)}; "
              f"FD rel. error {np.array2string(rel, precision=1)}")
        assert np.all(rel < FD_RTOL)


def test_mass_orthonormality_is_kept_to_first_order():
    """d/dp (Phi^T M Phi) = Phi^T M dPhi + dPhi^T M Phi + Phi^T M' Phi = 0 (normalisation and orthogonality)."""
    model = build_model(ROTOR, "branched", extensions=("core_shear",))
    modes = solve_modes(model, [2e10, 0.5], N_MODES)
    dphi = mode_shape_sensitivities(modes)
    _, m = model.sparse_matrices(modes.parameter_values)
    _, dm = model.sparse_matrix_derivatives(modes.parameter_values)
    phi = modes.shapes
    for j, p in enumerate(modes.parameter_values):
        d_gram = p * (phi.T @ (m @ dphi[:, :, j]) + (m @ dphi[:, :, j]).T @ phi + phi.T @ (dm[j] @ phi))
        print(f"\n{model.parameter_names[j]}: max |p d(Phi^T M Phi)/dp| = {np.abs(d_gram).max():.2g}")
        assert np.abs(d_gram).max() < 1e-8  # the Gram matrix is I: its entries are O(1)


def test_repeated_eigenvalues_are_refused():
    modes = solve_modes(build_model(ROTOR, "branched"), None, N_MODES)
    lam = modes.eigenvalues.copy()
    lam[2] = lam[1] * (1 + 1e-12)
    with pytest.raises(RepeatedEigenvalueError, match="modes 2 and 3 have repeated eigenvalues"):
        mode_shape_sensitivities(dataclasses.replace(modes, eigenvalues=lam))


# ------------------------------------------------- at a crossing of a symmetric rotor
R225 = Path(__file__).resolve().parents[1] / "measurements" / "rotors" / "225IIP.toml"


def _mirror(model) -> np.ndarray:
    """The mirror x -> L - x on the DOFs (w -> w, theta -> -theta), within each node group."""
    length = model.rotor.shaft_length_m
    p = np.zeros((model.n_dof, model.n_dof))
    for nodes in model.node_groups.values():
        nodes = np.asarray(nodes)
        xs = model.node_x_m[nodes]
        for n, x in zip(nodes, xs):
            j = nodes[np.argmin(np.abs(xs - (length - x)))]
            assert abs(model.node_x_m[j] - (length - x)) < 1e-9  # the mesh is symmetric
            p[2 * n, 2 * j], p[2 * n + 1, 2 * j + 1] = 1.0, -1.0
    return p


def test_near_a_symmetric_crossing_the_derivative_keeps_its_symmetry_and_at_it_is_refused():
    """225IIP is symmetric: modes 3 (symmetric) and 4 (antisymmetric) cross inside the Kc range.

    The exact derivative of a symmetric mode is symmetric (K, M and their derivatives commute
    with the mirror), a reference without finite differences. At a relative gap of 2e-3 the
    measured defect is 7e-8; at the crossing the derivative is refused.
    """
    model = build_model(load_rotor(R225), "branched")
    gap = lambda log_kc: float(np.diff(solve_modes(model, [10**log_kc], 5).eigenvalues[2:4])[0])  # noqa: E731
    crossing = 10 ** minimize_scalar(gap, bounds=(10.1, 10.3), method="bounded", options={"xatol": 1e-12}).x
    mirror = _mirror(model)
    near = solve_modes(model, [crossing * 1.01], 5)
    rel_gap = (near.eigenvalues[3] - near.eigenvalues[2]) / near.eigenvalues[3]
    d = mode_shape_sensitivities(near)[:, :, 0]
    parity = np.sign(np.einsum("ij,ij->j", near.shapes, mirror @ near.shapes))
    defect = np.linalg.norm(mirror @ d - parity * d, axis=0) / np.linalg.norm(d, axis=0)
    print(f"\n225IIP crossing at Kc = {crossing:.6g} N/m; at 1.01 x: relative gap {rel_gap:.2g}, "
          f"symmetry defect of dphi/dKc {np.array2string(defect, precision=1)}")
    assert np.all(defect < 1e-6)  # measured 7e-8 at most; the defect grows as 1 / gap^2
    with pytest.raises(RepeatedEigenvalueError, match="modes 3 and 4 have repeated eigenvalues"):
        mode_shape_sensitivities(solve_modes(model, [crossing], 5))


def test_only_the_wanted_modes_are_computed_and_checked():
    model = build_model(ROTOR, "branched")
    modes = solve_modes(model, [2e10], N_MODES)
    full = mode_shape_sensitivities(modes)
    part = mode_shape_sensitivities(modes, only=[0, 2])
    np.testing.assert_array_equal(part[:, [0, 2]], full[:, [0, 2]])
    assert np.isnan(part[:, [1, 3]]).all()
    lam = modes.eigenvalues.copy()
    lam[3] = lam[2] * (1 + 1e-9)  # a repeat among modes 3 and 4 only
    close = dataclasses.replace(modes, eigenvalues=lam)
    assert np.isfinite(mode_shape_sensitivities(close, only=[0])[:, 0]).all()
    with pytest.raises(SolverError, match="modes 3 and 4"):
        mode_shape_sensitivities(close, only=[2])


def test_some_parameters_only_are_those_columns_of_all():
    """``parameters=``: the derivatives of those parameters, in that order, as computed with all (a fit
    varying few parameters of a model with many, the diagnosis's library model, pays for those few)."""
    model = build_model(ROTOR, "branched", extensions=("core_shear", "end_mass_left"))
    values = model.default_values()
    values[:3] = [2e10, 0.3, 0.2]  # Kc, core_shear_factor, end_mass_left_kg; the end body's inertia and overhang 0
    modes = solve_modes(model, values, N_MODES)
    full = mode_shape_sensitivities(modes)
    part = mode_shape_sensitivities(modes, only=[0, 1], parameters=[2, 0])
    assert part.shape == (model.n_dof, N_MODES, 2)
    scale = np.abs(full[:, [0, 1]]).max()
    np.testing.assert_allclose(part[:, [0, 1]], full[:, [0, 1]][:, :, [2, 0]], rtol=0, atol=1e-12 * scale)


def test_a_repeat_with_a_mode_not_solved_is_a_repeated_eigenvalue_error():
    """K = diag(1, 1, 4, 9), M = I: the eigenvalue 1 is double; with only its first mode solved the gap
    check cannot see the repeat, and Nelson's reduced system (pivot row and column out) is singular
    exactly: the factorisation's refusal is told apart by its type, as the fit's fallback needs."""
    import scipy.sparse as sp

    from rotor_id.modal.banded import band_structure, general_band
    from rotor_id.modal.shape_sensitivity import _nelson_mode

    k, m = sp.csc_matrix(np.diag([1.0, 1.0, 4.0, 9.0])), sp.csc_matrix(np.eye(4))
    structure = band_structure(k, m)
    bands = (structure, general_band(k, structure), general_band(m, structure))
    phi = np.array([1.0, 0.0, 0.0, 0.0])
    with pytest.raises(RepeatedEigenvalueError, match="elastic mode 1: Nelson's reduced system is singular"):
        _nelson_mode(bands, np.ones((4, 1)), 1.0, phi, 0)
    k_simple = sp.csc_matrix(np.diag([1.0, 2.0, 4.0, 9.0]))  # the same, simple: solved
    structure = band_structure(k_simple, m)
    v = _nelson_mode((structure, general_band(k_simple, structure), general_band(m, structure)),
                     np.array([[0.0], [1.0], [3.0], [8.0]]), 1.0, phi, 0)
    np.testing.assert_allclose(v[:, 0], [0.0, 1.0, 1.0, 1.0])  # (K - I) v = rhs off the pivot, v[pivot] = 0
