"""The lowest eigenpairs of ``K phi = lambda M phi`` by banded shift-invert block Krylov.

For the few lowest modes of a beam model (a few hundred DOFs, half-bandwidth
~7 after the RCM renumbering of :mod:`rotor_id.modal.banded`) this is cheaper
than a dense solve, whose tridiagonalisation costs O(n^3):

1. ``K - sigma M`` (``sigma`` below the spectrum, so positive definite) is
   factorised once by banded Cholesky (LAPACK ``dpbtrf``, O(n b^2)).
2. A block Krylov space of ``S = (K - sigma M)^-1 M`` is built from a fixed
   (seeded) random block smoothed once by ``S``, M-orthonormalised by two
   passes of block Gram-Schmidt and Cholesky QR; Rayleigh-Ritz on ``K`` gives
   Ritz pairs ``(theta, x)``.
3. Once the Ritz values are good (Krylov residual below
   :data:`REFINE_BELOW`), each elastic Ritz vector not yet accepted takes one
   step of inverse iteration with its own Ritz value as shift (banded LU,
   ``dgbtrf``): the error along every other mode shrinks by ``|lambda_i -
   theta_i| / |lambda_j - theta_i|``. A Rayleigh-Ritz over the refined vectors
   separates close pairs; a second round (:data:`REFINE_ROUNDS`) finishes the
   pairs the first left short. Rigid-body Ritz pairs (theta ~ 0, where
   ``K - theta M`` is singular) are not refined: they converge first.
4. The result is accepted only if every pair's shift-invert residual
   ``rho_i = ||S x_i - x_i / (theta_i - sigma)||_M |theta_i - sigma|
   = ||(K - sigma M)^-1 (K x_i - theta_i M x_i)||_M`` (``x_i`` M-normalised)
   is below :data:`ACCEPT_RESIDUAL`; else the space grows by a block and the
   steps repeat, up to :data:`MAX_DIMENSION_FRACTION` of the DOFs, after which
   :func:`lowest_eigenpairs` returns ``None`` (the caller falls back).
5. A refinement that stalls (its last round leaves the largest residual above
   :data:`STALL_ABOVE` and above :data:`STALL_RATIO` times the round's
   before) has reached the rounding floor of the pencil: inverse iteration
   converges cubically, so a round that gains less than that is rounding, not
   convergence, and a larger Krylov space gives the same refined vectors. The
   refined pairs are then accepted if every ``rho_i`` is within its rounding
   allowance ``delta_i = (q + 2) eps ||(K - sigma M)^-1 (|K| |x_i| + |theta_i|
   |M| |x_i|)||_M`` (``q`` the most nonzeros in a row of ``K``: what the
   rounding of ``K x_i - theta_i M x_i`` alone may leave, the allowance the
   tests' residual bounds carry); else :func:`lowest_eigenpairs` returns
   ``None`` at once instead of growing the space to its limit. Measured on the
   paper's 315IIP (the diagnosis with its defaults, 804 solves): the 72 solves
   at ``Kr`` = 1e16 (the interface rotation's bound: ``K``'s entries reach
   2e14, its smallest diagonal entry 7e7) stall at ``rho`` about 1e-8, 0.2 % to 0.4 % of their
   allowance (measured on 12 stalled pencils: 10 of these 72, the tests' two); ARPACK's ``rho`` on them 9e-9 to 4e-8,
   the dense LAPACK solve's 5e-6 to 2e-5. Before, each grew its space to the
   limit (9 Rayleigh-Ritz checks, 18 refinement rounds) and fell back to
   ARPACK, whose random start made the result differ from call to call by
   about 1e-10 (relative, in the eigenvalues).

``rho_i`` bounds the error: the eigenvalue's relative error is about
``rho_i^2 / gap_i`` and the vector's angle at most ``rho_i / gap_i``, with
``gap_i`` the relative gap to the nearest other eigenvalue in the shifted
spectrum. Measured over 36 solves (the 9 bundled rotors, branched, at the
diagnosis mesh and one twice as fine, 10 and 12 pairs): the dense LAPACK
solution has ``rho`` 9.7e-12 to 3.3e-10, ARPACK's 7.7e-13 to 2.5e-11, the
accepted pairs of this solve 6.6e-13 to 9.4e-11 (refined pairs ~1e-12; those
near 1e-10 were accepted from the Krylov space directly).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.linalg.lapack as lapack
import scipy.sparse as sp

from .banded import BandStructure, band_structure, general_band, inverse_steps, upper_band

__all__ = ["lowest_eigenpairs", "ACCEPT_RESIDUAL", "REFINE_BELOW", "STALL_RATIO", "STALL_ABOVE", "SEED"]

#: A pair is accepted when its shift-invert residual ``rho`` is below this: under the dense
#: solve's own (up to 3.3e-10 measured), far above the refined pairs' round-off (~1e-12).
ACCEPT_RESIDUAL = 1e-10
#: The Ritz values are refined by inverse iteration once every Krylov residual is below
#: this (their relative error is then ~1e-8 / gap, and one step gains ~1e-8 / gap again).
REFINE_BELOW = 1e-3
#: Refinement rounds at most: a second round (its shifts the refined Rayleigh quotients,
#: accurate to ~rho^2) completes pairs that the first left above ACCEPT_RESIDUAL.
REFINE_ROUNDS = 2
#: The Krylov space may grow to this fraction of the DOFs before the solve gives up.
MAX_DIMENSION_FRACTION = 0.5
#: Extra vectors per block beyond the pairs wanted (speeds up the highest wanted pair).
GUARD_VECTORS = 2
#: The first Rayleigh-Ritz is after this many blocks (on the bundled rotors, 3 never met
#: REFINE_BELOW; 4 mostly did).
MIN_BLOCKS = 4
#: The seed of the start block: the result is a function of (K, M) alone.
SEED = 20261215
#: Ritz values at or below this fraction of the largest wanted one are rigid-body: not refined.
RIGID_FRACTION = 1e-8
#: A refinement round that leaves the largest residual above this fraction of the round's before
#: (and above STALL_ABOVE) has stalled at the rounding floor: the check settles the solve (step 5).
#: Inverse iteration from the residuals it refines (at most REFINE_BELOW) gains 1e-3 or more
#: per round; the stalled 315IIP solves gained 0.25 at best, most none (their residual grew).
STALL_RATIO = 0.1
#: ... and only when that residual is above this: within a factor 10 of ACCEPT_RESIDUAL the rounding
#: of the residual itself may pass a later check (measured: 6 of 804 315IIP solves passed so, after
#: 2 to 18 checks hovering at 1e-10 to 3e-10), and those keep growing the space as before.
STALL_ABOVE = 10.0 * ACCEPT_RESIDUAL
EPS = float(np.finfo(float).eps)


class _ShiftInvert:
    """``(K - sigma M)^-1`` by banded Cholesky, and ``K - theta M`` by banded LU, in the RCM numbering."""

    def __init__(self, k: sp.csc_matrix, m: sp.csc_matrix, shift: float):
        self.structure: BandStructure = band_structure(k, m)
        self.k, self.m = k, m
        s = self.structure
        self.cholesky, info = lapack.dpbtrf(upper_band(k, s) - shift * upper_band(m, s))
        self.ok = info == 0
        self._k_general = self._m_general = None

    def solve(self, x: np.ndarray) -> np.ndarray:
        """``(K - sigma M)^-1 x`` for a block ``x`` (n, p)."""
        perm = self.structure.perm
        out = np.empty_like(x)
        out[perm] = lapack.dpbtrs(self.cholesky, x[perm])[0]
        return out

    def inverse_steps(self, theta: np.ndarray, mx: np.ndarray, todo: np.ndarray, x: np.ndarray) -> np.ndarray | None:
        """``x`` (n, p) with each column ``i`` in ``todo`` replaced by ``(K - theta_i M)^-1 (M x)_i``
        (``mx`` = M x, (n, p)): :func:`~rotor_id.modal.banded.inverse_steps`, or ``None`` if a shift is singular."""
        if self._k_general is None:
            self._k_general, self._m_general = general_band(self.k, self.structure), general_band(self.m, self.structure)
        return inverse_steps(self.structure, self._k_general, self._m_general, x, mx, theta, todo)

    def rounding_allowances(self, pairs: "_Pairs") -> np.ndarray:
        """Each pair's rounding allowance ``delta`` on ``rho`` (step 5 of the module docstring), shape (n_pairs,)."""
        q = int(np.diff(self.k.indptr).max())
        bound = (abs(self.k) @ abs(pairs.x) + (abs(self.m) @ abs(pairs.x)) * abs(pairs.theta)) * ((q + 2) * EPS)
        z = self.solve(bound)
        return np.sqrt(np.abs(np.einsum("ij,ij->j", z, self.m @ z)) / np.einsum("ij,ij->j", pairs.x, pairs.mx))

    def residuals(self, pairs: "_Pairs") -> np.ndarray:
        """The shift-invert residual ``rho`` of each pair, shape (n_pairs,)."""
        z = self.solve(pairs.kx - pairs.mx * pairs.theta)
        return np.sqrt(np.abs(np.einsum("ij,ij->j", z, self.m @ z)) / np.einsum("ij,ij->j", pairs.x, pairs.mx))


@dataclass(frozen=True)
class _Pairs:
    """Ritz pairs ``theta`` (n_pairs,), ``x`` (n, n_pairs), and the products ``K x`` and ``M x``."""

    theta: np.ndarray
    x: np.ndarray
    kx: np.ndarray
    mx: np.ndarray


def _m_orthonormal(w: np.ndarray, mw: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """``w`` and ``M w`` with ``w`` M-orthonormalised by Cholesky QR, or ``None`` if rank-deficient."""
    g = w.T @ mw
    try:
        r = np.linalg.cholesky(0.5 * (g + g.T))
    except np.linalg.LinAlgError:
        return None
    r_inv_t = np.linalg.inv(r).T
    return w @ r_inv_t, mw @ r_inv_t


def _rayleigh_ritz(op: _ShiftInvert, basis: np.ndarray, m_basis: np.ndarray, n_lowest: int) -> _Pairs:
    """The ``n_lowest`` Ritz pairs of (K, M) on an M-orthonormal ``basis`` (``m_basis`` = M basis)."""
    k_basis = op.k @ basis
    h = basis.T @ k_basis
    theta, y = np.linalg.eigh(0.5 * (h + h.T))  # ascending
    y = y[:, :n_lowest]
    return _Pairs(theta[:n_lowest], basis @ y, k_basis @ y, m_basis @ y)


def _refined(op: _ShiftInvert, pairs: _Pairs, rho: np.ndarray) -> _Pairs | None:
    """One inverse-iteration step per elastic Ritz pair not yet accepted, then Rayleigh-Ritz over all."""
    theta = pairs.theta
    todo = np.flatnonzero((theta > RIGID_FRACTION * theta.max()) & (rho > ACCEPT_RESIDUAL))
    z = op.inverse_steps(theta, pairs.mx, todo, pairs.x)
    if z is None:
        return None
    mz, kz = op.m @ z, op.k @ z
    scale = 1.0 / np.sqrt(np.einsum("ij,ij->j", z, mz))  # every column M-normalised
    z, mz, kz = z * scale, mz * scale, kz * scale
    g, h = z.T @ mz, z.T @ kz
    try:
        lam, y = scipy.linalg.eigh(0.5 * (h + h.T), 0.5 * (g + g.T), check_finite=False)
    except (np.linalg.LinAlgError, ValueError):
        return None
    return _Pairs(lam, z @ y, kz @ y, mz @ y)


def lowest_eigenpairs(k, m, n_lowest: int, shift: float) -> tuple[np.ndarray, np.ndarray] | None:
    """The ``n_lowest`` lowest eigenpairs of sparse symmetric (K, M), ``shift`` < lambda_min, or ``None``.

    Returns ascending eigenvalues (n_lowest,) and M-normalised eigenvectors (n_dof, n_lowest),
    each pair's residual below :data:`ACCEPT_RESIDUAL` or, where the refinement stalled at the
    pencil's rounding floor, below its rounding allowance (step 5 of the module docstring);
    ``None`` when ``K - shift M`` is not positive definite, the refinement stalled above the
    allowances, or the Krylov space reached its limit unconverged.
    """
    k, m = sp.csc_matrix(k), sp.csc_matrix(m)
    n = k.shape[0]
    op = _ShiftInvert(k, m, shift)
    if not op.ok:
        return None
    block = min(n_lowest + GUARD_VECTORS, n)
    max_dim = min(n, max(int(MAX_DIMENSION_FRACTION * n), MIN_BLOCKS * block))
    basis, m_basis = np.empty((n, max_dim)), np.empty((n, max_dim))
    w = op.solve(m @ np.random.default_rng(SEED).standard_normal((n, block)))
    dim = 0
    while dim + block <= max_dim:
        for _ in range(2 if dim else 0):
            w -= basis[:, :dim] @ (m_basis[:, :dim].T @ w)
        done = _m_orthonormal(w, m @ w)
        if done is None:
            return None
        basis[:, dim : dim + block], m_basis[:, dim : dim + block] = done
        dim += block
        if dim >= MIN_BLOCKS * block:
            check = _converged(op, basis[:, :dim], m_basis[:, :dim], n_lowest)
            if check.found is not None or check.stalled:
                return check.found
        w = op.solve(m_basis[:, dim - block : dim])
    return None


@dataclass(frozen=True)
class _Check:
    """One convergence check of a Krylov space: the accepted pairs ``(theta, x)`` or ``None``; ``stalled``
    when the refinement reached the pencil's rounding floor (step 5: a larger space will not help; the
    pairs accepted if within their rounding allowances)."""

    found: tuple[np.ndarray, np.ndarray] | None
    stalled: bool = False


def _converged(op: _ShiftInvert, basis: np.ndarray, m_basis: np.ndarray, n_lowest: int) -> _Check:
    """The accepted pairs of this Krylov space, or why not: not yet good enough, or stalled."""
    pairs = _rayleigh_ritz(op, basis, m_basis, n_lowest)
    rho = op.residuals(pairs)
    if rho.max() > REFINE_BELOW:
        return _Check(None)
    for _ in range(REFINE_ROUNDS):
        if rho.max() <= ACCEPT_RESIDUAL:
            return _Check((pairs.theta, pairs.x))
        refined = _refined(op, pairs, rho)
        if refined is None:
            return _Check(None)
        pairs, before = refined, rho.max()
        rho = op.residuals(pairs)
    if rho.max() <= ACCEPT_RESIDUAL:
        return _Check((pairs.theta, pairs.x))
    if rho.max() <= max(STALL_RATIO * before, STALL_ABOVE):
        return _Check(None)
    at_floor = np.all(rho <= np.maximum(ACCEPT_RESIDUAL, op.rounding_allowances(pairs)))
    return _Check((pairs.theta, pairs.x) if at_floor else None, stalled=True)
