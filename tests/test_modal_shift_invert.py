"""The banded shift-invert block Krylov solve against the dense LAPACK solve (the exact reference).

Bundled rotors at the diagnosis mesh (element length min(L/80, core/16), 208 to
228 DOFs) and a finer one (~430 DOFs), branched model, at the default, a low and a
stiff ``Kc``, near the crossing of the symmetric 225IIP's modes 3 and 4, and with an
extension parameter. ARPACK (another code) is a second reference where the dense
solve is the less accurate one. ``pytest -s`` prints the figures.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

from rotor_id.io import load_rotor
from rotor_id.modal import eigen, solve_modes
from rotor_id.modal.shift_invert import lowest_eigenpairs
from rotor_id.models import ModelOptions, build_model

ROTORS = Path(__file__).resolve().parents[1] / "measurements" / "rotors"
N_LOWEST = 12  # 10 elastic pairs and the 2 rigid ones
# Measured (pytest -s, these cases): eigenvalues within 5.5e-12 to 4.3e-11 of the dense solve
# and 1.1e-13 to 5.6e-12 of ARPACK; vectors (mass-normalised, sign-aligned) within 6.8e-12 to
# 1.0e-10 of both. At Kc = 1e7 N/m (the core on a soft layer) every solver loses digits on the
# lowest pairs: the dense eigenvalues are off by 2.2e-9 (its Cholesky of M, see
# tests/test_modal_dense_sparse.py), ARPACK's by 5.9e-11. Tolerances: the brief's 1e-10 and
# 1e-8 (margins of 2.3 and 100 over the worst seen); at the soft core 1e-8 against the dense
# solve and 1e-9 against ARPACK (margins of 5 and 17).
LAMBDA_RTOL = 1e-10
VECTOR_RTOL = 1e-8
SOFT_CORE_LAMBDA_RTOL = {"dense": 1e-8, "ARPACK": 1e-9}


def _model(name: str, refine: float = 1.0, extensions: tuple[str, ...] = ()):
    rotor = load_rotor(ROTORS / f"{name}.toml")
    h = min(rotor.shaft_length_m / 80, rotor.core.length_m / 16) * refine
    return build_model(rotor, "branched", ModelOptions(element_length_m=h), extensions=extensions)


def _vector_error(vec, ref, m, *, n_rigid: int = 2) -> np.ndarray:
    """Relative error of each elastic column after aligning signs (the first ``n_rigid`` columns skipped)."""
    v, r = vec[:, n_rigid:], ref[:, n_rigid:]
    v = v * np.sign(np.einsum("ij,ij->j", v, m @ r))
    return np.linalg.norm(v - r, axis=0) / np.linalg.norm(r, axis=0)


CASES = [
    pytest.param("225IIP", 1.0, (), None, id="225IIP"),
    pytest.param("225IIP", 1.0, (), [1e7], id="225IIP-Kc-low"),
    pytest.param("225IIP", 1.0, (), [1e14], id="225IIP-Kc-stiff"),
    pytest.param("225IIP", 1.0, (), [1.58e10], id="225IIP-near-crossing"),
    pytest.param("250IVP", 1.0, (), None, id="250IVP"),
    pytest.param("560IIP", 1.0, ("core_shear",), [3e10, 0.4], id="560IIP+core_shear"),
    pytest.param("560IIP", 0.5, (), None, id="560IIP-fine"),
]


@pytest.mark.parametrize("name, refine, extensions, values", CASES)
def test_agrees_with_the_dense_solve(name, refine, extensions, values):
    model = _model(name, refine, extensions)
    k, m = model.sparse_matrices(values)
    kd, md = model.matrices(values)
    shift = -eigen.SHIFT_FRACTION * eigen._first_eigenvalue_estimate(k, m, model.node_x_m, model.n_dof)
    found = lowest_eigenpairs(k, m, N_LOWEST, shift)
    assert found is not None, "the Krylov solve did not converge"
    lam, vec = found
    lam_d, vec_d = eigen.solve_eigenproblem(kd, md, N_LOWEST)
    lam_a, vec_a = eigen.scipy.sparse.linalg.eigsh(
        k.tocsc(), k=N_LOWEST, M=m.tocsc(), sigma=shift, which="LM", v0=np.ones(model.n_dof)  # v0: repeatable
    )
    order = np.argsort(lam_a)
    lam_a, vec_a = lam_a[order], vec_a[:, order]
    rel_d, rel_a = np.abs(lam[2:] / lam_d[2:] - 1), np.abs(lam[2:] / lam_a[2:] - 1)
    err_d, err_a = _vector_error(vec, vec_d, md), _vector_error(vec, vec_a, md)
    gaps = np.diff(lam[2:]) / lam[3:]
    print(f"\n{model} at {values}: min relative gap {gaps.min():.1e}; |lambda / lambda_dense - 1| <= {rel_d.max():.1e}, "
          f"ARPACK {rel_a.max():.1e}; vector error <= {err_d.max():.1e} (dense), {err_a.max():.1e} (ARPACK)")
    soft_core = values is not None and values[0] < 1e8
    assert np.all(rel_a < (SOFT_CORE_LAMBDA_RTOL["ARPACK"] if soft_core else LAMBDA_RTOL))
    assert np.all(rel_d < (SOFT_CORE_LAMBDA_RTOL["dense"] if soft_core else LAMBDA_RTOL))
    assert np.all(err_d < VECTOR_RTOL) and np.all(err_a < VECTOR_RTOL)
    np.testing.assert_allclose(np.einsum("ij,ij->j", vec, md @ vec), 1.0, rtol=1e-12)
    assert np.abs(lam[:2]).max() < 1e-9 * lam[2]  # the two rigid-body pairs come first


def test_a_shift_inside_the_spectrum_is_refused_and_solve_modes_falls_back(monkeypatch):
    model = _model("225IIP")
    k, m = model.sparse_matrices()
    lam1 = solve_modes(model, None, 1).eigenvalues[0]
    assert lowest_eigenpairs(k, m, N_LOWEST, 2.0 * lam1) is None  # K - sigma M indefinite: no Cholesky
    reference = eigen.solve_eigenproblem(*model.matrices(), N_LOWEST)[0]
    monkeypatch.setattr(eigen, "lowest_eigenpairs", lambda *a, **kw: None)  # ARPACK takes over
    modes = solve_modes(model, None, N_LOWEST - 2)
    np.testing.assert_allclose(modes.eigenvalues, reference[2:], rtol=LAMBDA_RTOL)


def test_solve_modes_uses_it_above_the_switch(monkeypatch):
    model = _model("225IIP")
    assert model.n_dof > eigen.DENSE_MAX_DOF
    calls = []
    real = eigen.lowest_eigenpairs
    monkeypatch.setattr(eigen, "lowest_eigenpairs", lambda *a, **kw: calls.append(1) or real(*a, **kw))
    banded = solve_modes(model, None, 6)
    monkeypatch.setattr(eigen, "DENSE_MAX_DOF", 10**9)
    dense = solve_modes(model, None, 6)
    assert calls == [1]
    np.testing.assert_allclose(banded.eigenvalues, dense.eigenvalues, rtol=LAMBDA_RTOL)
    assert np.all(np.linalg.norm(banded.shapes - dense.shapes, axis=0) < VECTOR_RTOL * np.linalg.norm(dense.shapes, axis=0))


def _spring_chain(n: int, stiffness_n_m: float, mass_kg: float, seed: int):
    """A free-free chain of n equal masses and springs, its DOFs numbered at random (RCM must find the band)."""
    main = np.r_[1.0, 2.0 * np.ones(n - 2), 1.0]
    k = sp.diags([-np.ones(n - 1), main, -np.ones(n - 1)], [-1, 0, 1]).tocsc() * stiffness_n_m
    order = np.random.default_rng(seed).permutation(n)
    return k[order][:, order].tocsc(), sp.identity(n, format="csc") * mass_kg, order


def test_a_spring_chain_against_its_closed_form():
    """lambda_j = 2 (k / m) (1 - cos(j pi / n)), phi_j(i) ~ cos(j pi (i + 1/2) / n): no FE code involved.

    Measured: eigenvalues within 2.0e-13 (relative), vectors within 2.4e-11; tolerances 1e-11 and 1e-9.
    """
    n, stiffness, mass = 300, 1e4, 2.0
    k, m, order = _spring_chain(n, stiffness, mass, seed=3)
    lam, vec = lowest_eigenpairs(k, m, 8, -0.05 * stiffness / mass * (np.pi / n) ** 2)
    j = np.arange(8)
    exact = 2.0 * stiffness / mass * (1.0 - np.cos(j * np.pi / n))
    shapes = np.cos(np.outer(np.arange(n) + 0.5, j) * np.pi / n)[order]
    shapes /= np.sqrt(np.einsum("ij,ij->j", shapes, m @ shapes))
    err = _vector_error(vec, shapes, m, n_rigid=1)  # the chain's one rigid motion: a translation
    print(f"\nchain of {n}: |lambda / exact - 1| <= {np.max(np.abs(lam[1:] / exact[1:] - 1)):.1e}, vectors {err.max():.1e}")
    np.testing.assert_allclose(lam[1:], exact[1:], rtol=1e-11)
    assert abs(lam[0]) < 1e-12 * exact[1] and np.all(err < 1e-9)


def test_too_small_a_problem_is_declined():
    """The Krylov space would need more vectors than DOFs: None, so the caller falls back (ARPACK)."""
    k, m, _ = _spring_chain(12, 1e4, 1.0, seed=0)
    assert lowest_eigenpairs(k, m, 3, -10.0) is None
