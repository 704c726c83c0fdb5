"""Exact mode-shape (eigenvector) derivatives by Nelson's method.

For ``K(p) phi_i = lambda_i M(p) phi_i`` with mass normalisation
``phi_i^T M phi_i = 1`` and a **simple** eigenvalue ``lambda_i``, Nelson
(1976, AIAA J. 14:1201) writes ``dphi_i/dp = v + c phi_i``, where ``v`` solves

    (K - lambda_i M) v = -(K' - lambda_i M' - lambda_i' M) phi_i,   v_k = 0,

the singular system made regular by removing row and column ``k`` (the
deflection DOF of largest ``|phi_i|``), and the normalisation fixes

    c = -phi_i^T M v - 1/2 phi_i^T M' phi_i.

``K' = dK/dp_j`` and ``M' = dM/dp_j`` are the model's exact CasADi
derivatives, ``lambda_i' = phi_i^T (K' - lambda_i M') phi_i`` the eigenvalue
sensitivity (as :mod:`rotor_id.modal.sensitivity`, from the same products
``K' phi``, ``M' phi``). Only the mode itself and the full matrices are
needed (no modal truncation). The result is the derivative of the
sign-fixed shapes of :class:`ModalResult` along a branch on which the sign
does not flip.

Cost: per mode one banded LU (LAPACK ``dgbtrf``) of ``K - lambda_i M`` in
the RCM numbering of :mod:`rotor_id.modal.banded`, with row and column ``k``
set to the identity's (the same solution as deleting them, and the band
stays), then one solve for all parameters at once; the full-system residual
check runs once over every mode and parameter. Measured by
benchmarks/bench_kernels.py (one thread, load about 5.5 on 2 cores, 6 modes
of the branched 225IIP or 560IIP with core_shear and interface_rotation, 3
parameters) against the sparse-LU solve per parameter it replaced: 108 DOFs
6.3 -> 1.4 ms, 208 DOFs 7.7 -> 2.0 ms, 428 DOFs 10.4 -> 3.0 ms; the results
agree to 5e-11 (relative).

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
a :class:`~rotor_id.errors.RepeatedEigenvalueError` (at that gap the error is ~2e-3); a repeat with a mode
that was not solved makes the reduced system singular, which the factorisation
or the residual check after the solve catches (also a ``RepeatedEigenvalueError``,
so a caller's fallback sees every repeat by its type), or, if only close,
goes unflagged: solve one more mode than is used to have it checked.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.sparse as sp
import scipy.linalg.lapack

from ..errors import RepeatedEigenvalueError, SolverError
from .banded import band_structure, general_band
from .eigen import ModalResult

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
            raise RepeatedEigenvalueError(
                f"elastic modes {i + 1} and {i + 2} have repeated eigenvalues (relative gap {gap:.2g} < {REPEATED_RTOL:g}): "
                "their mode-shape derivatives are not defined"
            )


def _reduced_band(k_band: np.ndarray, m_band: np.ndarray, lam: float, pivot: int, b: int) -> np.ndarray:
    """``K - lam M`` in ``dgbtrf`` storage with row and column ``pivot`` (banded numbering) replaced by
    the identity's: the same solution on the other DOFs as deleting them, and the band is kept."""
    a = k_band - lam * m_band
    n = a.shape[1]
    cols = np.arange(max(pivot - b, 0), min(pivot + b, n - 1) + 1)
    a[2 * b + pivot - cols, cols] = 0.0  # row ``pivot``
    a[2 * b + cols - pivot, pivot] = 0.0  # column ``pivot``
    a[2 * b, pivot] = 1.0
    return a


def _nelson_mode(bands, rhs: np.ndarray, lam: float, phi: np.ndarray, mode: int) -> np.ndarray:
    """The solution ``v`` (pivot entry 0) of Nelson's reduced systems for one mode, shape (n_dof, n_parameters).

    ``bands``: the :class:`BandStructure` and K, M in its ``dgbtrf`` storage; ``rhs``: the
    right-hand sides ``-(K' - lam M' - lam' M) phi`` of every parameter, shape (n_dof, n_parameters).
    """
    structure, k_band, m_band = bands
    b = structure.bandwidth
    pivot = 2 * int(np.argmax(np.abs(phi[0::2])))  # a deflection DOF: same units throughout
    q = int(structure.inverse[pivot])
    lu, ipiv, info = scipy.linalg.lapack.dgbtrf(_reduced_band(k_band, m_band, lam, q, b), b, b)
    if info != 0:
        # singular only if the eigenvalue is not simple (Nelson 1976): repeated with a mode not solved
        raise RepeatedEigenvalueError(f"elastic mode {mode + 1}: Nelson's reduced system is singular (dgbtrf info {info}): "
                                      "its eigenvalue is repeated with another mode")
    reduced = rhs[structure.perm]
    reduced[q] = 0.0
    solved, info = scipy.linalg.lapack.dgbtrs(lu, b, b, reduced, ipiv)
    if info != 0:
        raise SolverError(f"elastic mode {mode + 1}: banded solve failed (dgbtrs info {info})")
    v = np.empty_like(solved)
    v[structure.perm] = solved
    return v


def _check_residuals(k, m, lam: np.ndarray, v: np.ndarray, rhs: np.ndarray, wanted: Sequence[int]) -> None:
    """The full (unreduced) systems ``(K - lam_i M) v = rhs`` hold to RESIDUAL_RTOL; v, rhs (n_dof, n_wanted, n_par)."""
    n, n_wanted, n_par = v.shape
    flat = v.reshape(n, -1)
    av = (k @ flat).reshape(v.shape) - lam[None, :, None] * (m @ flat).reshape(v.shape)
    scale = np.maximum(np.maximum(np.linalg.norm(rhs, axis=0), np.linalg.norm(av, axis=0)), 1e-300)
    residual = np.linalg.norm(av - rhs, axis=0) / scale  # (n_wanted, n_par)
    worst = np.max(residual, axis=1)
    bad = np.flatnonzero(~(worst <= RESIDUAL_RTOL))  # NaN counts as bad
    if bad.size:
        col = int(bad[0])
        raise RepeatedEigenvalueError(
            f"elastic mode {wanted[col] + 1}: Nelson's system has no solution (residual "
            f"{worst[col]:.2g}): the eigenvalue is not simple"
        )


def mode_shape_sensitivities(modes: ModalResult, *, only: Sequence[int] | None = None,
                             parameters: Sequence[int] | None = None) -> np.ndarray:
    """d phi / d p of the mass-normalised, sign-fixed shapes, shape (n_dof, n_modes, n_parameters).

    Per unit of each parameter (SI), at ``modes.parameter_values``. ``only``: the
    0-based modes wanted (default: all); the others' columns are NaN and their
    eigenvalues are not checked among themselves. ``parameters``: the indices of the parameters
    wanted, in that order (default all; the last axis then has ``len(parameters)``: a fit varying
    a few parameters of a model with many). Raises
    :class:`~rotor_id.errors.RepeatedEigenvalueError` (a :class:`SolverError`) at a repeated
    eigenvalue of a wanted mode (see the module docstring).
    """
    model = modes.model
    wanted = list(range(modes.n_modes)) if only is None else sorted({int(i) for i in only})
    if any(not 0 <= i < modes.n_modes for i in wanted):
        raise ValueError(f"modes {wanted} asked, {modes.n_modes} solved")
    columns = list(range(model.n_parameters)) if parameters is None else [int(j) for j in parameters]
    out = np.full((model.n_dof, modes.n_modes, len(columns)), np.nan)
    out[:, wanted, :] = 0.0
    if not columns:
        return out
    _check_distinct(modes.eigenvalues, wanted)
    k, m = (sp.csc_matrix(a) for a in model.sparse_matrices(modes.parameter_values))
    dk, dm = model.sparse_matrix_derivatives(modes.parameter_values, columns)
    structure = band_structure(k, m)
    bands = (structure, general_band(k, structure), general_band(m, structure))
    phi = modes.shapes[:, wanted]
    lam = np.asarray(modes.eigenvalues, float)[wanted]
    dk_phi = np.stack([a @ phi for a in dk], axis=2)  # (n_dof, n_wanted, n_parameters)
    dm_phi = np.stack([a @ phi for a in dm], axis=2)
    m_phi = m @ phi
    phi_dm_phi = np.einsum("ik,ikj->kj", phi, dm_phi)  # (n_wanted, n_parameters)
    dlam = np.einsum("ik,ikj->kj", phi, dk_phi) - lam[:, None] * phi_dm_phi  # eigenvalue sensitivities
    rhs = -(dk_phi - lam[None, :, None] * dm_phi - m_phi[:, :, None] * dlam[None, :, :])
    v = np.stack([_nelson_mode(bands, rhs[:, col, :], lam[col], phi[:, col], i) for col, i in enumerate(wanted)], axis=1)
    _check_residuals(k, m, lam, v, rhs, wanted)
    c = -np.einsum("ik,ikj->kj", m_phi, v) - 0.5 * phi_dm_phi
    out[:, wanted, :] = v + phi[:, :, None] * c[None, :, :]
    return out
