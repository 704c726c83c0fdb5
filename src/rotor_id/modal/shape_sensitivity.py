"""Exact mode-shape (eigenvector) derivatives by Nelson's method.

For ``K(p) phi_i = lambda_i M(p) phi_i`` with mass normalisation
``phi_i^T M phi_i = 1`` and a **simple** eigenvalue ``lambda_i``, Nelson
(1976, AIAA J. 14:1201) writes ``dphi_i/dp = v + c phi_i``, where ``v`` solves

    (K - lambda_i M) v = -(K' - lambda_i M' - lambda_i' M) phi_i,   v_k = 0,

the singular system made regular by removing row and column ``k`` (the
deflection DOF of largest ``|phi_i|``), and the normalisation fixes

    c = -phi_i^T M v - 1/2 phi_i^T M' phi_i.

``K' = dK/dp_j`` and ``M' = dM/dp_j`` are the model's exact CasADi
derivatives, ``lambda_i'`` the eigenvalue sensitivity
(:mod:`rotor_id.modal.sensitivity`). Only the mode itself and the full
matrices are needed (no modal truncation). The result is the derivative of
the sign-fixed shapes of :class:`ModalResult` along a branch on which the
sign does not flip.

Repeated eigenvalues: the derivative of an eigenvector of a repeated
eigenvalue is not defined (it depends on the direction of the change), and
near a repeat it is ill-conditioned: the eigen-solver mixes the two modes by
round-off ~ eps / gap and Nelson's solve amplifies that by 1 / gap again.
Measured at the exact crossing of a symmetric and an antisymmetric mode of
the bundled 225IIP rotor (branched, Kc = 1.5638e10 N/m; the exact derivative
is symmetric there, which gives a reference free of finite differences): the
derivative's symmetry defect is about 2.4e-13 / gap^2 for relative
eigenvalue gaps ``gap`` (6.7e-8 at 1.9e-3, 7.3e-4 at 1.9e-5, 0.26 at 1.9e-6).
Two solved modes closer than :data:`REPEATED_RTOL` (relative) therefore raise
a :class:`SolverError` (at that gap the error is ~2e-3); a repeat with a mode
that was not solved makes the reduced system singular, which the residual
check after the solve catches (also a ``SolverError``), or, if only close,
goes unflagged: solve one more mode than is used to have it checked.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg

from ..errors import SolverError
from .eigen import ModalResult
from .sensitivity import eigenvalue_sensitivities

__all__ = ["mode_shape_sensitivities", "REPEATED_RTOL", "RESIDUAL_RTOL"]

#: Eigenvalues closer than this (relative) are treated as repeated: no derivative
#: (the derivative's error would exceed ~2e-3 there; see the module docstring).
REPEATED_RTOL = 1e-5
#: The full (unreduced) Nelson system must hold to this relative residual, else the mode is not simple.
RESIDUAL_RTOL = 1e-6


def _check_distinct(eigenvalues: np.ndarray, wanted: Sequence[int]) -> None:
    """Each wanted mode's eigenvalue is apart from its solved neighbours by REPEATED_RTOL."""
    lam = np.asarray(eigenvalues)
    pairs = sorted({(i - 1, i) for i in wanted if i > 0} | {(i, i + 1) for i in wanted if i + 1 < lam.size})
    for i, _ in pairs:
        gap = abs(lam[i + 1] - lam[i]) / abs(lam[i + 1])
        if gap < REPEATED_RTOL:
            raise SolverError(
                f"elastic modes {i + 1} and {i + 2} have repeated eigenvalues (relative gap {gap:.2g} < {REPEATED_RTOL:g}): "
                "their mode-shape derivatives are not defined"
            )


def _nelson_mode(k, m, dk, dm, lam: float, phi: np.ndarray, dlam: np.ndarray, mode: int) -> np.ndarray:
    """dphi/dp_j of one mode for every parameter j, shape (n_dof, n_parameters)."""
    n = phi.size
    a = (k - lam * m).tocsc()
    pivot = 2 * int(np.argmax(np.abs(phi[0::2])))  # a deflection DOF: same units throughout
    keep = np.delete(np.arange(n), pivot)
    try:
        lu = scipy.sparse.linalg.splu(a[keep][:, keep].tocsc())
    except RuntimeError as err:
        raise SolverError(f"elastic mode {mode + 1}: Nelson's reduced system is singular ({err}): repeated eigenvalue?") from err
    out = np.empty((n, len(dk)))
    mphi = m @ phi
    for j, (dkj, dmj) in enumerate(zip(dk, dm)):
        rhs = -(dkj @ phi - lam * (dmj @ phi) - dlam[j] * mphi)
        v = np.zeros(n)
        v[keep] = lu.solve(rhs[keep])
        scale = max(np.linalg.norm(rhs), np.linalg.norm(a @ v), 1e-300)
        if np.linalg.norm(a @ v - rhs) > RESIDUAL_RTOL * scale:
            raise SolverError(
                f"elastic mode {mode + 1}: Nelson's system has no solution (residual "
                f"{np.linalg.norm(a @ v - rhs) / scale:.2g}): the eigenvalue is not simple"
            )
        c = -float(mphi @ v) - 0.5 * float(phi @ (dmj @ phi))
        out[:, j] = v + c * phi
    return out


def mode_shape_sensitivities(modes: ModalResult, *, only: Sequence[int] | None = None) -> np.ndarray:
    """d phi / d p of the mass-normalised, sign-fixed shapes, shape (n_dof, n_modes, n_parameters).

    Per unit of each parameter (SI), at ``modes.parameter_values``. ``only``: the
    0-based modes wanted (default: all); the others' columns are NaN and their
    eigenvalues are not checked among themselves. Raises :class:`SolverError` at a
    repeated eigenvalue of a wanted mode (see the module docstring).
    """
    model = modes.model
    wanted = list(range(modes.n_modes)) if only is None else sorted({int(i) for i in only})
    if any(not 0 <= i < modes.n_modes for i in wanted):
        raise ValueError(f"modes {wanted} asked, {modes.n_modes} solved")
    out = np.full((model.n_dof, modes.n_modes, model.n_parameters), np.nan)
    out[:, wanted, :] = 0.0
    if model.n_parameters == 0:
        return out
    _check_distinct(modes.eigenvalues, wanted)
    k, m = (sp.csc_matrix(a) for a in model.sparse_matrices(modes.parameter_values))
    dk, dm = model.sparse_matrix_derivatives(modes.parameter_values)
    dlam = eigenvalue_sensitivities(modes)
    for i in wanted:
        out[:, i, :] = _nelson_mode(k, m, dk, dm, float(modes.eigenvalues[i]), modes.shapes[:, i], dlam[i], i)
    return out
