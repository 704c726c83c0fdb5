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
import scipy.sparse.linalg

from rotor_id.io import load_rotor
from rotor_id.modal import eigen, shift_invert, solve_modes
from rotor_id.modal.shift_invert import lowest_eigenpairs
from rotor_id.models import ModelOptions, build_model

ROTORS = Path(__file__).resolve().parents[1] / "measurements" / "rotors"
N_LOWEST = 12  # 10 elastic pairs and the 2 rigid ones
EPS = np.finfo(float).eps
# Tolerances come from a rounding argument, not from one machine's run. For any computed pair
# (theta, x) of the symmetric-definite pencil (K, M), x M-normalised, some eigenvalue lies within
# ||K x - theta M x||_{M^-1} of theta (the residual bound; Parlett, The Symmetric Eigenvalue
# Problem, Thm 4.5.1 in the M-inner product). The residual as computed carries its own rounding,
# at most (q + 2) eps || |K||x| + |theta||M||x| ||_{M^-1} (q: the most nonzeros in a row of K),
# added to it. Two solvers' eigenvalues then agree within the sum of their bounds; a vector's
# angle to its eigenvector is at most its bound over the gap to the other eigenvalues (Davis-Kahan
# in the M-inner product). Measured (pytest -s): the differences use 2 % to 14 % of the bound
# for eigenvalues (the dense LAPACK solve, through its Cholesky of M, is the least accurate:
# up to 1.5e-10 relative at 560IIP-fine, ARPACK and this solve agree within 6.5e-13).


def _residual_bounds(k, m, lam: np.ndarray, vec: np.ndarray) -> np.ndarray:
    """Per pair: the residual bound on |theta - lambda| with its rounding allowance (units of lambda)."""
    k, m = sp.csc_matrix(k), sp.csc_matrix(m)
    m_lu = scipy.sparse.linalg.splu(m)
    x = vec / np.sqrt(np.einsum("ij,ij->j", vec, m @ vec))
    r = k @ x - (m @ x) * lam
    scale = abs(k) @ abs(x) + (abs(m) @ abs(x)) * abs(lam)
    q = np.diff(k.indptr).max()
    m_inv_norm = lambda v: np.sqrt(np.abs(np.einsum("ij,ij->j", v, m_lu.solve(v))))  # noqa: E731
    return m_inv_norm(r) + (q + 2) * EPS * m_inv_norm(scale)


def _agreement_bounds(k, m, lam, vec, lam_ref, vec_ref):
    """The largest eigenvalue difference (relative) and M-norm vector angle two solutions may show."""
    eta = _residual_bounds(k, m, lam, vec) + _residual_bounds(k, m, lam_ref, vec_ref)
    el = slice(2, None)
    lam_bound = eta[el] / lam_ref[el]
    others = np.abs(lam_ref[el][:, None] - lam_ref[None, :])
    others[:, :2] = np.inf  # the rigid pairs are removed by shape, not by gap
    np.fill_diagonal(others[:, 2:], np.inf)
    gap = others.min(axis=1) - eta[el]
    assert np.all(gap > 0), "the bound cannot separate the pairs"
    # the two sine bounds added, times 2 > pi / 2: a bound on the M-norm distance 2 sin(angle / 2)
    return lam_bound, 2.0 * eta[el] / gap


def _model(name: str, refine: float = 1.0, extensions: tuple[str, ...] = ()):
    rotor = load_rotor(ROTORS / f"{name}.toml")
    h = min(rotor.shaft_length_m / 80, rotor.core.length_m / 16) * refine
    return build_model(rotor, "branched", ModelOptions(element_length_m=h), extensions=extensions)


def _vector_error(vec, ref, m, *, n_rigid: int = 2) -> np.ndarray:
    """The M-norm distance of each elastic column to the reference's after M-normalising and
    aligning signs (the first ``n_rigid`` columns skipped): 2 sin(angle / 2), about the angle."""
    v, r = vec[:, n_rigid:], ref[:, n_rigid:]
    v = v / np.sqrt(np.einsum("ij,ij->j", v, m @ v))
    r = r / np.sqrt(np.einsum("ij,ij->j", r, m @ r))
    v = v * np.sign(np.einsum("ij,ij->j", v, m @ r))
    d = v - r
    return np.sqrt(np.einsum("ij,ij->j", d, m @ d))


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
    lam_bound_d, vec_bound_d = _agreement_bounds(k, m, lam, vec, lam_d, vec_d)
    lam_bound_a, vec_bound_a = _agreement_bounds(k, m, lam, vec, lam_a, vec_a)
    gaps = np.diff(lam[2:]) / lam[3:]
    print(f"\n{model} at {values}: min relative gap {gaps.min():.1e}; |lambda / lambda_dense - 1| <= {rel_d.max():.1e} "
          f"(uses {np.max(rel_d / lam_bound_d):.0%} of its bound), ARPACK {rel_a.max():.1e} ({np.max(rel_a / lam_bound_a):.0%}); "
          f"vector error <= {err_d.max():.1e} (dense, {np.max(err_d / vec_bound_d):.0%}), {err_a.max():.1e} (ARPACK, {np.max(err_a / vec_bound_a):.0%})")
    assert np.all(rel_d <= lam_bound_d) and np.all(rel_a <= lam_bound_a)
    assert np.all(err_d <= vec_bound_d) and np.all(err_a <= vec_bound_a)
    np.testing.assert_allclose(np.einsum("ij,ij->j", vec, md @ vec), 1.0, rtol=1e-12)
    assert np.abs(lam[:2]).max() < 1e-9 * lam[2]  # the two rigid-body pairs come first


STALLING = [
    pytest.param("315IIP", 1e12, id="315IIP-Kr-bound"),
    pytest.param("225IIP", 1e11, id="225IIP-Kr-bound"),
]


@pytest.mark.parametrize("name, kc", STALLING)
def test_a_refinement_stalled_at_the_rounding_floor_is_settled_at_its_first_check(name, kc, monkeypatch):
    """``Kr`` at its bound (1e16 N m/rad: K's entries reach 2e14) puts the pencil's rounding floor
    above ACCEPT_RESIDUAL: the refined residuals stop near 1e-8. The solve must see it at its first check
    (the counter: before the stall rule the space grew to its limit, 4 checks on both models here, 9 in
    the diagnosis's 315IIP library model, and ARPACK took over), accept the pairs within their rounding
    allowances, and agree with the dense solve and with ARPACK within both sides' residual bounds
    (``_agreement_bounds``; the dense solve is the least accurate here: its rho 5e-6 to 2e-5)."""
    model = _model(name, 1.0, ("interface_rotation",))
    values = [kc, 1e16]
    k, m = model.sparse_matrices(values)
    shift = -eigen.SHIFT_FRACTION * eigen._first_eigenvalue_estimate(k, m, model.node_x_m, model.n_dof)
    checks = []
    real = shift_invert._converged
    monkeypatch.setattr(shift_invert, "_converged", lambda *a: checks.append(real(*a)) or checks[-1])
    found = lowest_eigenpairs(k, m, N_LOWEST, shift)
    assert len(checks) == 1 and checks[0].stalled
    assert found is not None, "stalled within the rounding allowances: accepted"
    lam, vec = found
    kd, md = model.matrices(values)
    lam_d, vec_d = eigen.solve_eigenproblem(kd, md, N_LOWEST)
    lam_a, vec_a = scipy.sparse.linalg.eigsh(k.tocsc(), k=N_LOWEST, M=m.tocsc(), sigma=shift, which="LM",
                                             v0=np.ones(model.n_dof))
    order = np.argsort(lam_a)
    lam_a, vec_a = lam_a[order], vec_a[:, order]
    report = []
    for label, lam_r, vec_r in (("dense", lam_d, vec_d), ("ARPACK", lam_a, vec_a)):
        lam_bound, vec_bound = _agreement_bounds(k, m, lam, vec, lam_r, vec_r)
        rel = np.abs(lam[2:] / lam_r[2:] - 1)
        err = _vector_error(vec, vec_r, md)
        report.append(f"{label} {rel.max():.1e} ({np.max(rel / lam_bound):.0%} of its bound), vectors {err.max():.1e}")
        assert np.all(rel <= lam_bound) and np.all(err <= vec_bound)
    print(f"\n{name} Kr 1e16, Kc {kc:g}: |lambda / lambda_ref - 1| <= " + "; ".join(report))
    np.testing.assert_allclose(np.einsum("ij,ij->j", vec, md @ vec), 1.0, rtol=1e-12)
    if np.finfo(np.longdouble).eps < EPS:  # extended precision: each vector's Rayleigh quotient, error ~angle^2
        v, kl, ml = vec.astype(np.longdouble), kd.astype(np.longdouble), md.astype(np.longdouble)
        quotient = np.einsum("ij,ij->j", v, kl @ v) / np.einsum("ij,ij->j", v, ml @ v)
        rel_q = float(np.max(np.abs(lam[2:] / quotient[2:] - 1)))
        print(f"  eigenvalues against their vectors' extended-precision Rayleigh quotients: {rel_q:.1e}")
        # measured 1.2e-9 (315IIP) and 1.1e-8 (225IIP); ARPACK's own 2.5e-9 and 3.4e-8, the dense
        # solve's 3.4e-6 and 9.7e-6: 1e-7 is ARPACK's worst with a margin of 3
        assert rel_q < 1e-7


def test_a_pencil_that_converges_is_never_declared_stalled(monkeypatch):
    """Every check of the ordinary cases above either accepts or asks for more space, never gives up."""
    checks = []
    real = shift_invert._converged
    monkeypatch.setattr(shift_invert, "_converged", lambda *a: checks.append(real(*a)) or checks[-1])
    for name, values in (("225IIP", None), ("225IIP", [1e14]), ("250IVP", None)):
        model = _model(name)
        k, m = model.sparse_matrices(values)
        shift = -eigen.SHIFT_FRACTION * eigen._first_eigenvalue_estimate(k, m, model.node_x_m, model.n_dof)
        assert lowest_eigenpairs(k, m, N_LOWEST, shift) is not None
    assert checks and not any(c.stalled for c in checks)


def test_a_shift_inside_the_spectrum_is_refused_and_solve_modes_falls_back(monkeypatch):
    model = _model("225IIP")
    k, m = model.sparse_matrices()
    lam1 = solve_modes(model, None, 1).eigenvalues[0]
    assert lowest_eigenpairs(k, m, N_LOWEST, 2.0 * lam1) is None  # K - sigma M indefinite: no Cholesky
    kd, md = model.matrices()
    lam_d, vec_d = eigen.solve_eigenproblem(kd, md, N_LOWEST)
    monkeypatch.setattr(eigen, "lowest_eigenpairs", lambda *a, **kw: None)  # ARPACK takes over
    modes = solve_modes(model, None, N_LOWEST - 2)
    lam = np.r_[lam_d[:2], modes.eigenvalues]
    vec = np.c_[vec_d[:, :2], modes.shapes]
    lam_bound, _ = _agreement_bounds(k, m, lam, vec, lam_d, vec_d)
    assert np.all(np.abs(modes.eigenvalues / lam_d[2:] - 1) <= lam_bound)


def test_the_fallback_is_a_function_of_the_pencil_alone(monkeypatch):
    """ARPACK's own random start differs from call to call (the same pencil's eigenvalues then differ at
    ~1e-10): the fallback starts from a seeded vector, so two solves of one model at one point are the
    same floats (what the solve store's reuse relies on)."""
    model = _model("225IIP")
    monkeypatch.setattr(eigen, "lowest_eigenpairs", lambda *a, **kw: None)  # ARPACK takes over
    first, second = (solve_modes(model, [3e10], N_LOWEST - 2) for _ in range(2))
    assert first.eigenvalues.tobytes() == second.eigenvalues.tobytes()
    assert first.shapes.tobytes() == second.shapes.tobytes()


def test_solve_modes_uses_it_above_the_switch(monkeypatch):
    model = _model("225IIP")
    assert model.n_dof > eigen.DENSE_MAX_DOF
    calls = []
    real = eigen.lowest_eigenpairs
    monkeypatch.setattr(eigen, "lowest_eigenpairs", lambda *a, **kw: calls.append(1) or real(*a, **kw))
    banded = solve_modes(model, None, 6)
    dense = solve_modes(model, None, 6, solver="dense")
    assert calls == [1]
    assert solve_modes(model, None, 6, solver="sparse").eigenvalues.tolist() == banded.eigenvalues.tolist()
    small = _model("225IIP", refine=3.0)  # below the switch: "sparse" still takes the banded path
    assert small.n_dof <= eigen.DENSE_MAX_DOF
    solve_modes(small, None, 2, solver="sparse")
    assert calls == [1, 1, 1]
    with pytest.raises(ValueError, match="solver must be one of auto, dense, sparse, got 'lapack'"):
        solve_modes(model, None, 6, solver="lapack")
    k, m = model.sparse_matrices()
    rigid = eigen.solve_eigenproblem(*model.matrices(), 2)[1]  # the rigid pairs, for the gaps
    lam_b, lam_d = (np.r_[0.0, 0.0, r.eigenvalues] for r in (banded, dense))
    vec_b, vec_d = (np.c_[rigid, r.shapes] for r in (banded, dense))
    lam_bound, vec_bound = _agreement_bounds(k, m, lam_b, vec_b, lam_d, vec_d)
    assert np.all(np.abs(banded.eigenvalues / dense.eigenvalues - 1) <= lam_bound)
    assert np.all(_vector_error(vec_b, vec_d, m) <= vec_bound)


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
