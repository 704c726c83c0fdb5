"""The shapes' covariance over a mode's stations (rotor_id.modal.shapes.covariance) and the residual
whitened by it, against dense linear algebra written out here (numpy.linalg.solve on ``C``, not the
package's Cholesky), closed forms (Sherman-Morrison for a rank-one term) and finite differences.

The numbers are fixed random draws: the checks are of the algebra, not of an identification.
"""

from __future__ import annotations

import numpy as np
import pytest

from rotor_id.errors import InputError, ModelError
from rotor_id.modal.shapes import StationCovariance, fitted_scale, mode_shape_residual, residual_stations

N = 9
NORMALISING = 3  # the station the mode was normalised by: sigma 0, no row


def _case(seed: int = 0, n_terms: int = 3):
    rng = np.random.default_rng(seed)
    s = rng.uniform(0.01, 0.03, N)
    s[NORMALISING] = 0.0
    terms = rng.normal(scale=0.05, size=(n_terms, N))
    terms[:, NORMALISING] = 0.0
    phi = np.sin(np.linspace(0.3, 2.8, N))
    a = 1.7 * phi + rng.normal(scale=0.04, size=N)
    a[NORMALISING] = 1.0
    return s, terms, a, phi


def _dense(s, terms, a, phi):
    """GLS by hand over the rows with s > 0: C = diag(s^2) + D^T D, c = phi C^-1 a / phi C^-1 phi,
    chi2 = e C^-1 e, e = a - c phi; by numpy.linalg.solve on the dense C."""
    keep = s > 0
    c_mat = np.diag(s[keep] ** 2) + terms[:, keep].T @ terms[:, keep]
    ci_phi = np.linalg.solve(c_mat, phi[keep])
    scale = float(a[keep] @ ci_phi) / float(phi[keep] @ ci_phi)
    e = a[keep] - scale * phi[keep]
    return scale, float(e @ np.linalg.solve(c_mat, e))


def test_whitened_chi_square_is_the_dense_generalised_least_squares_one():
    for seed in range(4):
        s, terms, a, phi = _case(seed)
        cov = StationCovariance(s, terms)
        out = mode_shape_residual(a, cov, phi)
        scale, chi2 = _dense(s, terms, a, phi)
        assert out.residual.shape == (N - 1,)
        assert out.scale == pytest.approx(scale, rel=1e-12)
        assert float(out.residual @ out.residual) == pytest.approx(chi2, rel=1e-11)
        assert fitted_scale(a, cov, phi) == pytest.approx(scale, rel=1e-12)
        # sqrt(diag C): the root-sum-square of every part, 0 at the normalising station
        np.testing.assert_allclose(cov.sigma, np.sqrt(s**2 + np.sum(terms**2, axis=0)), rtol=1e-14)
        np.testing.assert_array_equal(residual_stations(cov), s > 0)
    # no terms: exactly the diagonal residual of a sigma per station
    s, _, a, phi = _case(7)
    np.testing.assert_allclose(mode_shape_residual(a, StationCovariance(s, np.zeros((0, N))), phi).residual,
                               mode_shape_residual(a, s, phi).residual, rtol=1e-13)


def test_whitened_jacobian_matches_finite_differences():
    s, terms, a, _ = _case(1)
    cov = StationCovariance(s, terms)
    x = np.linspace(0.0, 1.0, N)

    def phi(p: np.ndarray) -> np.ndarray:  # a smooth two-parameter family of shapes
        return np.sin((2.0 + p[0]) * x) + p[1] * x**2

    def dphi(p: np.ndarray) -> np.ndarray:
        return np.column_stack([x * np.cos((2.0 + p[0]) * x), x**2])

    p0 = np.array([0.3, -0.2])
    jac = mode_shape_residual(a, cov, phi(p0), dphi(p0)).jacobian
    h = 1e-6
    for j in range(2):
        step = np.zeros(2)
        step[j] = h
        fd = (mode_shape_residual(a, cov, phi(p0 + step)).residual
              - mode_shape_residual(a, cov, phi(p0 - step)).residual) / (2 * h)
        np.testing.assert_allclose(jac[:, j], fd, rtol=1e-6, atol=1e-6 * np.abs(fd).max())


def test_a_residual_along_a_model_term_is_absorbed_and_across_the_stations_is_not():
    """Sherman-Morrison: with C = D + d d^T (D = diag(s^2)), ``d^T C^-1 d = delta / (1 + delta)`` with
    ``delta = d^T D^-1 d``: at most 1 however large the term. A residual of the same diagonal size
    ``r^T D^-1 r = delta`` but D-orthogonal to d (``d^T D^-1 r = 0``) keeps its diagonal cost delta."""
    rng = np.random.default_rng(5)
    s = rng.uniform(0.01, 0.02, N)
    s[NORMALISING] = 0.0
    d = 0.08 * np.sin(np.linspace(0.0, 3.0, N))  # a smooth bias along the stations, like a mesh's error
    d[NORMALISING] = 0.0
    cov = StationCovariance(s, d[None, :])
    keep = s > 0
    delta = float(np.sum(d[keep] ** 2 / s[keep] ** 2))
    along = cov.whiten(d)
    assert delta > 100  # the term is far larger than the independent noise
    assert float(along @ along) == pytest.approx(delta / (1 + delta), rel=1e-10)
    assert float(along @ along) <= 1.0
    across = np.zeros(N)
    across[keep] = rng.normal(size=keep.sum()) * s[keep]
    w = 1 / s[keep] ** 2
    across[keep] -= (np.sum(w * d[keep] * across[keep]) / np.sum(w * d[keep] ** 2)) * d[keep]  # D-orthogonal to d
    across[keep] *= np.sqrt(delta / np.sum(w * across[keep] ** 2))  # the same diagonal chi-square as d
    white = cov.whiten(across)
    assert float(white @ white) == pytest.approx(delta, rel=1e-10)


def test_bad_covariances_are_refused():
    s, terms, _, _ = _case(2)
    bad = terms.copy()
    bad[0, NORMALISING] = 1e-3
    with pytest.raises(InputError, match="normalising station"):
        StationCovariance(s, bad)
    with pytest.raises(InputError, match="n_stations"):
        StationCovariance(s, terms[:, :-1])
    tiny = 1e-8 * s  # the independent sigmas far below the terms: C's condition number about 1e17
    with pytest.raises(ModelError, match="ill-conditioned"):
        StationCovariance(tiny, terms)
