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
uncertainties ``s``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .table import RotorTable

__all__ = ["RotorData", "rotor_data", "log_likelihood_grid", "log_likelihood_and_gradient", "QUADRATURE_STEP"]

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
    sm = np.atleast_1d(np.asarray(sigma_model, dtype=float))
    return _log_density(_residual(data, bias), data.eig[None] + (sm**2)[:, None, None])


def _log_density(rho: np.ndarray, var: np.ndarray) -> np.ndarray:
    """The normal log density of residuals ``rho`` with variances ``var`` in the eigenbasis, summed over the last axis."""
    return -0.5 * np.sum(rho**2 / var + np.log(var), axis=-1) - 0.5 * rho.shape[-1] * np.log(2.0 * np.pi)


def _residual(data: RotorData, bias) -> np.ndarray:
    """The residual in the eigenvectors' basis, ``rho - U^T bias``, shape (W, Q, m) (W = 1 without ``bias``)."""
    if bias is None:
        return data.rho[None]
    # U^T bias for every grid point as one matrix product (W, m) x (m, Q, m)
    return data.rho[None] - np.tensordot(np.atleast_2d(bias)[:, : data.y.size], data.vec, axes=([1], [1]))


def log_likelihood_and_gradient(data: RotorData, sigma_model: float, bias=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`log_likelihood_grid` at one ``sigma_model`` (and ``bias`` (>= m,) or ``None``) and its derivatives in closed form.

    Returns ``(log p, d/d log sigma_model, d/d bias_j)``, shapes (Q,), (Q,) and (Q, m): with ``v = lambda + sigma^2``
    and ``r = rho - U^T bias``, ``d/d log sigma = sigma^2 sum_k (r_k^2 / v_k - 1) / v_k`` and
    ``d/d bias_j = sum_k U_jk r_k / v_k``.
    """
    sm2 = float(sigma_model) ** 2
    var = data.eig + sm2
    rho = _residual(data, None if bias is None else np.asarray(bias, dtype=float)[None])[0]
    d_log_sigma = sm2 * np.sum((rho**2 / var - 1.0) / var, axis=-1)
    d_bias = np.einsum("qjk,qk->qj", data.vec, rho / var)
    return _log_density(rho, var), d_log_sigma, d_bias
