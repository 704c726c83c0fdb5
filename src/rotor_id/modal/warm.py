"""The lowest modes at new parameter values from those at nearby ones (a warm-started solve).

A fit solves one model at a sequence of parameter values, most of them close
to one already solved. There the old mode shapes are good start vectors, and
a few steps of Rayleigh-quotient iteration give the new modes for about half
a dense solve's time (``benchmarks/bench_fit.py`` prints the ratio):

1. The start vectors (the ``n`` elastic shapes of a solve at nearby values, or
   the ``n`` lowest Ritz vectors of the union of several solves' shapes, e.g.
   one on each side) are made M-orthogonal to the two rigid-body motions
   (which stay exact eigenvectors: ``K r = 0``, checked once per model).
2. Each vector not yet accepted takes one step of inverse iteration with its
   own Rayleigh quotient as shift, ``x <- (K - theta M)^-1 M x`` (banded LU
   in the RCM numbering of :mod:`rotor_id.modal.banded`, O(n b^2)); then
   Rayleigh-Ritz over all ``n`` vectors. Rayleigh-quotient iteration
   converges cubically, so one to three such rounds reach rounding level.
3. The result is accepted only if every pair's residual
   ``rho = ||K x - theta M x||_{M^-1}`` (``x`` M-normalised) is below
   :data:`ACCEPT_RESIDUAL` times its gap (the distance to the nearest other
   pair found, at most ``theta``) within :data:`MAX_ROUNDS` rounds, the pairs'
   error intervals are disjoint, and Sylvester's law of inertia confirms that
   none was missed: the LDL^T factorisation (LAPACK ``dsytrf``) of
   ``K - tau M`` at ``tau = theta_n (1 + INERTIA_MARGIN)`` has exactly
   ``n + 2`` negative eigenvalues (the rigid two and the ``n`` found), i.e.
   no eigenvalue other than those lies below ``tau``. Otherwise
   :func:`refine_modes` returns ``None`` and the caller solves from scratch.

For an M-normalised ``x`` an eigenvalue lies within ``rho`` of ``theta`` and
within ``rho^2 / gap``, and the vector within an angle ``rho / gap`` of its
eigenvector: an accepted eigenvalue is within 1e-16 of its gap, its vector (so
its sensitivities and shape residuals) within 1e-8; with the inertia count
these are the ``n`` lowest. Measured against the dense LAPACK solve
(``tests/test_modal_warm.py``): eigenvalues within 1e-10 relative, shapes
within 1e-7 of their largest entry.

Only for models the dense path solves (:data:`~rotor_id.modal.eigen.DENSE_MAX_DOF`
DOFs at most): the inertia count factorises ``K - tau M`` densely.
"""

from __future__ import annotations

import math
import threading
import weakref
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
import scipy.linalg.lapack as lapack

from ..models.base import FEModel
from .banded import BandStructure, band_structure, inverse_steps
from .eigen import DENSE_MAX_DOF, ModalResult, elastic_result, single_blas_thread

__all__ = ["refine_modes", "inertia_below", "ACCEPT_RESIDUAL", "MAX_ROUNDS", "INERTIA_MARGIN", "RIGID_NULL_TOLERANCE"]

#: A pair is accepted when ``rho = ||K x - theta M x||_{M^-1}`` is below this times its gap (the
#: distance to the nearest other eigenvalue found, at most theta): its vector is then within an
#: angle of 1e-8 (sensitivities and shape residuals to about 1e-8 relative) and its eigenvalue
#: within ``rho^2 / gap``, 1e-16 of the gap: rounding.
ACCEPT_RESIDUAL = 1e-8
#: Rounds of Rayleigh-quotient iteration at most before the solve gives up (cubic convergence:
#: from a start of 1e-1 error, 1e-3, 1e-9, rounding).
MAX_ROUNDS = 3
#: The inertia is counted at this fraction above the highest eigenvalue found.
INERTIA_MARGIN = 1e-3
#: The rigid-body motions are exact eigenvectors when ``||K r|| <= this x ||K|| ||r||`` (rounding).
RIGID_NULL_TOLERANCE = 1e-12


@dataclass(frozen=True, eq=False)
class _Banded:
    """A model's band layout: where each band entry of ``K - theta M`` comes from in the dense matrices."""

    structure: BandStructure
    rows: np.ndarray
    cols: np.ndarray
    source: np.ndarray
    rigid: np.ndarray

    def general(self, a: np.ndarray) -> np.ndarray:
        """Dense symmetric ``a`` (n, n), renumbered, in LAPACK ``dgbtrf`` storage (3 b + 1, n)."""
        b, n = self.structure.bandwidth, self.structure.n
        out = np.zeros((3 * b + 1, n), order="F")
        out[self.rows, self.cols] = a.ravel()[self.source]
        return out

    def upper(self, a: np.ndarray) -> np.ndarray:
        """Dense symmetric ``a`` (n, n), renumbered, its upper triangle in LAPACK ``dpbtrf`` storage (b + 1, n)."""
        b, n = self.structure.bandwidth, self.structure.n
        out = np.zeros((b + 1, n), order="F")
        up = self.rows <= 2 * b  # entry (q, r) with q <= r, at row b + q - r of column r
        out[self.rows[up] - b, self.cols[up]] = a.ravel()[self.source[up]]
        return out


_LAYOUTS: "weakref.WeakKeyDictionary[FEModel, _Banded | None]" = weakref.WeakKeyDictionary()


def _layout(model: FEModel, k: np.ndarray) -> _Banded | None:
    """The band layout of ``model`` (built once per model), or ``None`` if its rigid motions are not exact."""
    if model in _LAYOUTS:
        return _LAYOUTS[model]
    rigid = model.rigid_body_modes()
    exact = np.linalg.norm(k @ rigid) <= RIGID_NULL_TOLERANCE * np.linalg.norm(k) * np.linalg.norm(rigid)
    layout = None
    if exact:
        ks, ms = model.sparse_matrices(model.default_values())
        s = band_structure(ks, ms)
        n, b = s.n, s.bandwidth
        q, r = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
        band = np.abs(q - r) <= b
        q, r = q[band], r[band]
        layout = _Banded(structure=s, rows=2 * b + q - r, cols=r, source=s.perm[q] * n + s.perm[r], rigid=rigid)
    _LAYOUTS[model] = layout
    return layout


def inertia_below(a: np.ndarray) -> int:
    """The number of negative eigenvalues of symmetric ``a`` (n, n), by LDL^T (Sylvester's law of inertia).

    LAPACK ``dsytrf`` (Bunch-Kaufman): ``D`` has 1 x 1 and 2 x 2 diagonal blocks; a 2 x 2 block
    has one negative eigenvalue if its determinant is negative, else two or none by its trace.

    >>> inertia_below(np.diag([3.0, -1.0, 2.0, -5.0]))
    2
    >>> inertia_below(np.array([[0.0, 1.0], [1.0, 0.0]]))  # a 2 x 2 pivot: eigenvalues -1, 1
    1
    """
    ldu, ipiv, info = lapack.dsytrf(a, lower=1)
    if info < 0:
        raise ValueError(f"dsytrf: argument {-info} is invalid")
    d = np.diagonal(ldu)
    if ipiv.min() > 0:  # 1 x 1 pivots only
        return int(np.count_nonzero(d < 0.0))
    first = np.flatnonzero(ipiv < 0)[::2]  # a 2 x 2 block occupies k, k + 1 with ipiv[k] = ipiv[k + 1] < 0
    single = np.ones(d.size, dtype=bool)
    single[first] = single[first + 1] = False
    p, q, s = d[first], ldu[first + 1, first], d[first + 1]
    det = p * s - q * q
    pairs = np.where(det < 0.0, 1, np.where(p + s < 0.0, 2, 0))
    return int(np.count_nonzero(d[single] < 0.0) + pairs.sum())


def refine_modes(model: FEModel, values: Any, start: ModalResult | Sequence[ModalResult]) -> ModalResult | None:
    """The lowest elastic modes of ``model`` at ``values`` (as many as ``start``'s), from ``start``'s shapes, or ``None``.

    ``start``: a solve of the same model at other (nearby) values, or several (e.g. one on each
    side of ``values``, far apart): the iteration then starts from the lowest Ritz vectors of the
    union of their shapes. Returns what :func:`~rotor_id.modal.eigen.solve_modes` returns (to
    rounding), or ``None`` when the iteration did not converge, missed a mode, or the model is
    outside this solver's reach (more than ``DENSE_MAX_DOF`` DOFs, rigid motions not exact
    eigenvectors); the caller then solves from scratch.
    """
    starts = (start,) if isinstance(start, ModalResult) else tuple(start)
    if not starts or any(s.model is not model or s.n_modes != starts[0].n_modes for s in starts):
        return None
    if model.n_dof > DENSE_MAX_DOF:
        return None
    p = model.check_values(values)
    with single_blas_thread(model.n_dof):  # small matrices: one BLAS thread (as the dense solve)
        return _refine(model, p, np.hstack([s.shapes for s in starts]), starts[0].n_modes)


def _refine(model: FEModel, p: np.ndarray, shapes: np.ndarray, n_modes: int) -> ModalResult | None:
    k, m = model.matrices(p)
    layout = _layout(model, k)
    if layout is None:
        return None
    found = _iterate(layout, k, m, shapes, n_modes)
    if found is None:
        return None
    theta, x = found
    if inertia_below(k - theta[-1] * (1.0 + INERTIA_MARGIN) * m) != theta.size + 2:
        return None
    return elastic_result(model, p, m, _rigid_eigenvalues(k, m, layout.rigid), theta, x)


def _rigid_eigenvalues(k: np.ndarray, m: np.ndarray, rigid: np.ndarray) -> np.ndarray:
    """The two eigenvalues of (K, M) on the rigid motions (numerically ~0), ascending: the roots of
    det(H - lambda G) = 0 with H = R^T K R, G = R^T M R (2 x 2)."""
    (h00, h01), (_, h11) = (rigid.T @ (k @ rigid)).tolist()
    (g00, g01), (_, g11) = (rigid.T @ (m @ rigid)).tolist()
    a, b, c = g00 * g11 - g01 * g01, -(h00 * g11 + h11 * g00 - 2.0 * h01 * g01), h00 * h11 - h01 * h01
    root = math.sqrt(max(b * b - 4.0 * a * c, 0.0))
    return np.array(sorted(((-b - root) / (2.0 * a), (-b + root) / (2.0 * a))))


def _iterate(layout: _Banded, k: np.ndarray, m: np.ndarray, x: np.ndarray, n_modes: int
             ) -> tuple[np.ndarray, np.ndarray] | None:
    """Rayleigh-quotient iteration from start vectors ``x`` (n, >= n_modes; more: their ``n_modes``
    lowest Ritz vectors, accepted as they are if already converged): the accepted ``(theta, x)``
    of ``n_modes`` pairs, or ``None``."""
    terms = _mass_terms(layout, m)
    if terms is None:
        return None
    m_band, m_factor, project = terms
    x = x - layout.rigid @ (project @ x)
    if x.shape[1] > n_modes:
        ritz = _rayleigh_ritz(k, m, x)
        if ritz is None:
            return None
        theta, x, kx, mx = (a[..., :n_modes] for a in ritz)
        rho = _residual_norms(layout, m_factor, theta, kx, mx)
    else:
        mx = m @ x
        theta = np.einsum("ij,ij->j", x, k @ x) / np.einsum("ij,ij->j", x, mx)
        rho = np.full(n_modes, np.inf)
    k_band = layout.general(k)
    for _ in range(MAX_ROUNDS + 1):
        todo = np.flatnonzero(~(rho <= ACCEPT_RESIDUAL * _gaps(theta)))
        if not todo.size:
            separated = np.all(np.diff(theta) > rho[1:] + rho[:-1])
            return (theta, x) if separated and theta[0] > 0.0 else None
        x = inverse_steps(layout.structure, k_band, m_band, x, mx, theta, todo)
        if x is None:
            return None
        x -= layout.rigid @ (project @ x)
        ritz = _rayleigh_ritz(k, m, x)
        if ritz is None:
            return None
        theta, x, kx, mx = ritz
        rho = _residual_norms(layout, m_factor, theta, kx, mx)
    return None


def _gaps(theta: np.ndarray) -> np.ndarray:
    """Each Ritz value's distance to its nearest neighbour among them (the highest: to the one below),
    at most the value itself: the residual a vector may keep for an angle of ACCEPT_RESIDUAL."""
    d = np.diff(theta)
    if not d.size:
        return theta.copy()
    near = np.minimum(np.append(d, d[-1]), np.insert(d, 0, d[0]))
    return np.minimum(near, theta)


def _residual_norms(layout: _Banded, m_factor: np.ndarray, theta: np.ndarray, kx: np.ndarray, mx: np.ndarray
                    ) -> np.ndarray:
    """``||K x_i - theta_i M x_i||_{M^-1}`` of each M-normalised pair, shape (n_pairs,)."""
    residual = (kx - mx * theta)[layout.structure.perm]  # in the band numbering, as M's factor
    return np.sqrt(np.abs(np.einsum("ij,ij->j", lapack.dpbtrs(m_factor, residual)[0], residual)))


_MASS = threading.local()


def _mass_terms(layout: _Banded, m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """``M`` in band storage, its banded Cholesky factor, and the rigid-part coefficients
    ``(R^T M R)^-1 R^T M`` (2, n); ``None`` if ``M`` is not positive definite. The last ``M`` of
    each thread is kept: a fit of a stiffness parameter solves one ``M`` throughout."""
    last = getattr(_MASS, "last", None)
    if last is not None and last[0] is layout and np.array_equal(last[1], m):
        return last[2]
    factor, info = lapack.dpbtrf(layout.upper(m))
    if info != 0:
        return None
    m_rigid = m @ layout.rigid
    (g00, g01), (g10, g11) = (layout.rigid.T @ m_rigid).tolist()
    det = g00 * g11 - g01 * g10
    project = np.array([[g11, -g01], [-g10, g00]]) / det @ m_rigid.T
    terms = (layout.general(m), factor, project)
    _MASS.last = (layout, m.copy(), terms)
    return terms


def _rayleigh_ritz(k: np.ndarray, m: np.ndarray, x: np.ndarray):
    """Ritz pairs of (K, M) on span(x): ascending ``theta``, M-orthonormal vectors, ``K x`` and ``M x``
    (LAPACK ``dsygv`` on the projected pencil); ``None`` if the basis is degenerate."""
    kx, mx = k @ x, m @ x
    theta, y, info = lapack.dsygv(x.T @ kx, x.T @ mx)
    if info != 0:
        return None
    return theta, x @ y, kx @ y, mx @ y
