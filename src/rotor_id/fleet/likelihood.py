"""One rotor's likelihood on a fine grid of its core coordinate ``z``, geometry integrated out.

Data: ``y = log f_measured`` (m,) with relative standard uncertainties ``s``
(m,) (``std_hz / f``, default 1 %, :mod:`rotor_id.fit.noise`). Model: with the
surrogate ``log f(z, delta) = mu(z) + J(z) delta`` (:mod:`.table`), geometry
prior ``delta ~ N(0, I)`` and a relative model error ``sigma_model`` per mode,

    y | z ~ Normal(mu(z), J(z) J(z)^T + diag(s^2 + sigma_model^2)),

exact under the linearisation (a Gaussian integral). The surrogate's diagonal
curvature ``c_k`` (``+ c_k delta_k^2 / 2``, the second differences of the
table) enters by its moments under the prior: the mean shifts by
``sum_k c_k / 2`` and the covariance gains ``C C^T / 2`` (exact mean and
covariance of the diagonal-quadratic surrogate; cut the surrogate's miss
against exact rebuilds 3-10 fold, measured). Evaluated on a fine
grid ``z_q`` (:data:`QUADRATURE_STEP`) for a batch of ``sigma_model`` values.

The model error adds ``sigma_model^2 I``, which commutes with everything: with
``J J^T + C C^T / 2 + diag(s^2) = U Lambda U^T`` computed once per grid point
(:func:`rotor_data`), the covariance is ``U (Lambda + sigma_model^2) U^T`` and
the likelihood is elementwise in ``U``'s basis, whatever the modes' own
uncertainties ``s``. Rotors on one grid are evaluated together
(:class:`RotorStack`, :func:`log_likelihood_stack`): the posterior's cost.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .table import RotorTable

__all__ = ["RotorData", "rotor_data", "log_likelihood_grid", "log_likelihood_and_gradient", "QUADRATURE_STEP", "RotorStack", "stack_rotors",
           "log_likelihood_stack"]

#: Spacing of the quadrature grid in z (decades of Kc/E_core, logit units of pt): a 1 % frequency
#: noise pins z to ~0.05 at best on the steep part of the curve.
QUADRATURE_STEP = 0.02


@dataclass(frozen=True, eq=False)
class RotorData:
    """One rotor's measured data and its surrogate on the quadrature grid.

    Attributes
    ----------
    name: rotor name.
    table: the surrogate.
    y: log measured frequencies (Hz), shape (m,).
    s: relative measurement uncertainty, shape (m,).
    zq: quadrature grid, shape (Q,), covering the table's z range.
    mu: surrogate log f at zq averaged over the geometry prior, shape (Q, m).
    jjt: J J^T + C C^T / 2 at zq (the geometry's covariance of log f), shape (Q, m, m).
    covariates: the rotor's covariate values (raw), shape (n_covariates,).
    eig: eigenvalues of ``jjt + diag(s^2)`` (the covariance of log f but for the model error),
        shape (Q, m); with ``rho``, the residual ``y - mu`` in its eigenvectors (Q, m): the
        covariance is ``U (Lambda + sigma^2) U^T`` and the likelihood is elementwise.
    frequencies_hz: the measured frequencies as given, shape (m,).
    vec: the eigenvectors, shape (Q, m, m) (to project a mode bias like the residual).
    """

    name: str
    table: RotorTable
    y: np.ndarray
    s: np.ndarray
    zq: np.ndarray
    mu: np.ndarray
    jjt: np.ndarray
    covariates: np.ndarray
    eig: np.ndarray
    rho: np.ndarray
    frequencies_hz: np.ndarray
    vec: np.ndarray


def rotor_data(table: RotorTable, frequencies_hz, relative_std, covariates=(), *, step: float = QUADRATURE_STEP) -> RotorData:
    """Precompute a rotor's quadrature grid; the first ``len(frequencies_hz)`` model modes pair with them by order."""
    f = np.asarray(frequencies_hz, dtype=float)
    m = f.size
    n = max(2, int(np.ceil((table.z[-1] - table.z[0]) / step)) + 1)
    zq = np.linspace(table.z[0], table.z[-1], n)
    curv = table.curvature_at(zq)[:, :m, :]
    mu = table.log_frequencies(zq)[:, :m] + 0.5 * curv.sum(axis=2)
    jac = table.jacobian(zq)[:, :m, :]
    jjt = jac @ jac.transpose(0, 2, 1) + 0.5 * curv @ curv.transpose(0, 2, 1)
    s = np.asarray(relative_std, float)
    eig, vec = np.linalg.eigh(jjt + np.diag(s**2)[None])
    y = np.log(f)
    rho = np.einsum("qmk,qm->qk", vec, y[None, :] - mu)
    return RotorData(table.rotor, table, y, s, zq, mu, jjt, np.asarray(covariates, float), np.maximum(eig, 0.0), rho, f, vec)


def log_likelihood_grid(data: RotorData, sigma_model, bias=None) -> np.ndarray:
    """log p(y | z_q, sigma_model, bias) for each sigma_model (W,) and grid point, shape (W, Q).

    ``bias`` (W, >= m): a relative discrepancy per mode shared by the product line
    (log f_model + bias is compared with y); ``None``: none.
    """
    return log_likelihood_stack(stack_rotors([data])[0], sigma_model, bias)[0]


def _log_density(rho: np.ndarray, var: np.ndarray) -> np.ndarray:
    """The normal log density of residuals ``rho`` (..., m, Q) with variances ``var`` in the eigenbasis, summed over
    the modes' axis (-2), shape (..., Q).

    The modes come before the grid points: a sum over a leading axis adds whole rows, where one over a last
    axis of 4 values loops over them; and ``sum log var`` is taken as ``log prod var``, one logarithm per grid
    point instead of one per mode (the sampler's posterior call 2.7 -> 1.7 ms, measured), unless the product
    leaves the normal float range (tiny variances of many modes), where the logarithms are summed.
    """
    prod = np.prod(var, axis=-2)
    if np.all((prod > _TINY) & (prod < _HUGE)):
        log_det = np.log(prod)
    else:
        log_det = np.sum(np.log(var), axis=-2)
    return -0.5 * (np.sum(rho**2 / var, axis=-2) + log_det) - 0.5 * rho.shape[-2] * np.log(2.0 * np.pi)


#: Where a product of variances is still a normal float with all its digits.
_TINY, _HUGE = 1e-300, 1e300


@dataclass(frozen=True, eq=False)
class RotorStack:
    """Rotors sharing one quadrature grid and one number of modes, their arrays stacked on a leading axis.

    A product line calibrated over one z range gives every rotor the same grid, so the posterior
    evaluates them in one pass of array operations instead of one pass per rotor (the same numbers).
    The grid is the last axis (see :func:`_log_density`).

    Attributes
    ----------
    members: the rotors' indices in the sequence given to :func:`stack_rotors`, shape (R,).
    zq: the shared grid, shape (Q,).
    eig, rho: the rotors' ``RotorData.eig`` and ``.rho``, transposed to shape (R, m, Q).
    vec: their eigenvectors ``vec[j, r, k, q] = RotorData.vec[q, j, k]`` (rotor r), shape (m, R, m, Q): ``U^T bias``
        for all rotors and grid points is one product of ``bias`` with it.
    covariates: their covariate values (raw), shape (R, n_covariates).
    """

    members: np.ndarray
    zq: np.ndarray
    eig: np.ndarray
    rho: np.ndarray
    vec: np.ndarray
    covariates: np.ndarray


def stack_rotors(rotors) -> tuple[RotorStack, ...]:
    """Group ``rotors`` (a sequence of :class:`RotorData`) by equal grid and mode count, in order of first appearance."""
    groups: list[list[int]] = []
    for i, r in enumerate(rotors):
        for g in groups:
            first = rotors[g[0]]
            if first.y.size == r.y.size and np.array_equal(first.zq, r.zq):
                g.append(i)
                break
        else:
            groups.append([i])

    def stacked(rs, name, axes):
        return np.ascontiguousarray(np.stack([getattr(r, name) for r in rs]).transpose(axes))

    out = []
    for g in groups:
        rs = [rotors[i] for i in g]
        out.append(RotorStack(np.array(g), rs[0].zq, stacked(rs, "eig", (0, 2, 1)), stacked(rs, "rho", (0, 2, 1)), stacked(rs, "vec", (2, 0, 3, 1)),
                              np.stack([r.covariates for r in rs])))
    return tuple(out)


def _stack_residual(stack: RotorStack, bias) -> np.ndarray:
    """The residuals in the eigenvectors' bases, ``rho - U^T bias``, shape (W, R, m, Q) (W = 1 without ``bias`` (W, >= m))."""
    rho = stack.rho[None]
    if bias is None:
        return rho
    # U^T bias for every rotor and grid point (W, m) x (m, R, m, Q) -> (W, R, m, Q); einsum's own loop, not BLAS:
    # a product this wide starts OpenBLAS's threads, which on a loaded machine doubled the CPU of the call (measured)
    return rho - np.einsum("wj,jrkq->wrkq", np.atleast_2d(bias)[:, : rho.shape[2]], stack.vec)


def log_likelihood_stack(stack: RotorStack, sigma_model, bias=None) -> np.ndarray:
    """:func:`log_likelihood_grid` of every rotor of ``stack`` for each sigma_model (W,), shape (R, W, Q)."""
    sm = np.atleast_1d(np.asarray(sigma_model, dtype=float))
    return _log_density(_stack_residual(stack, bias), stack.eig[None] + (sm**2)[:, None, None, None]).transpose(1, 0, 2)


def log_likelihood_and_gradient(stack: RotorStack, sigma_model: float, bias=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`log_likelihood_stack` at one ``sigma_model`` (and ``bias`` (>= m,) or ``None``) and its derivatives in closed form.

    Returns ``(log p, d/d log sigma_model, d/d bias_j)``, shapes (R, Q), (R, Q) and (R, m, Q): with ``v = lambda + sigma^2``
    and ``r = rho - U^T bias``, ``d/d log sigma = sigma^2 sum_k (r_k^2 / v_k - 1) / v_k`` and
    ``d/d bias_j = sum_k U_jk r_k / v_k``.
    """
    sm2 = float(sigma_model) ** 2
    var = stack.eig + sm2
    rho = _stack_residual(stack, None if bias is None else np.asarray(bias, dtype=float)[None])[0]
    d_log_sigma = sm2 * np.sum((rho**2 / var - 1.0) / var, axis=-2)
    d_bias = np.einsum("jrkq,rkq->rjq", stack.vec, rho / var)
    return _log_density(rho, var), d_log_sigma, d_bias
