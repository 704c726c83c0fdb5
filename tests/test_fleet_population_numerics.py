"""The posterior's own numerics: the shifted log-sum-exp against SciPy's, the batched Hessian against a closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.special import logsumexp as scipy_logsumexp

from rotor_id.fleet.population import _cell_probabilities, _hessian, logsumexp


@pytest.mark.parametrize("shape, axis", [((1, 40), 1), ((7, 40), 1), ((3, 5), 0), ((4, 6, 3), -1)])
def test_logsumexp_is_scipys(shape, axis):
    a = np.random.default_rng(0).normal(size=shape) * 30.0
    a.flat[3] = -np.inf  # a cell of zero probability, as the open end cells give
    np.testing.assert_allclose(logsumexp(a, axis), scipy_logsumexp(a, axis=axis), rtol=1e-14, atol=0)
    np.testing.assert_allclose(logsumexp(a, axis, keepdims=True), scipy_logsumexp(a, axis=axis, keepdims=True),
                               rtol=1e-14, atol=0)


def test_logsumexp_of_only_minus_infinity_is_minus_infinity():
    assert np.all(logsumexp(np.full((2, 4), -np.inf), 1) == -np.inf)


def test_logsumexp_does_not_overflow_where_exp_would():
    assert logsumexp(np.array([[1000.0, 1000.0]]), 1)[0] == pytest.approx(1000.0 + np.log(2.0), rel=1e-15)


def test_batched_hessian_is_the_closed_form():
    """The central second differences, all points in one call, against the exact Hessian of a smooth function."""

    def f_batch(phi):
        return np.sin(phi[:, 0]) * np.exp(0.3 * phi[:, 1]) + phi[:, 2] ** 3 + phi[:, 0] * phi[:, 2]

    x = np.array([0.7, -1.9, 2.5])
    s, c, e = np.sin(0.7), np.cos(0.7), np.exp(0.3 * -1.9)
    exact = np.array([[-s * e, 0.3 * c * e, 1.0], [0.3 * c * e, 0.09 * s * e, 0.0], [1.0, 0.0, 6 * 2.5]])
    # step 1e-3: truncation ~ step^2 |4th derivative| / 12 ~ 1e-7, rounding ~ eps |f| / step^2 ~ 4e-9
    np.testing.assert_allclose(_hessian(f_batch, x), exact, rtol=0, atol=1e-6)


def test_cell_probabilities_keep_their_digits_in_both_tails():
    """Cells up to 30 sd either side of the mean against the C library's erfc (an independent implementation)."""
    zq = np.linspace(-40.0, 40.0, 161)
    mean, tau = np.array([1.3]), np.array([1.1])
    _, p = _cell_probabilities(zq, mean, tau)
    edges = np.concatenate([[-np.inf], 0.5 * (zq[1:] + zq[:-1]), [np.inf]])
    u = (edges - 1.3) / 1.1
    upper = [0.5 * (math.erfc(a / math.sqrt(2)) - math.erfc(b / math.sqrt(2))) for a, b in zip(u[:-1], u[1:])]
    lower = [0.5 * (math.erfc(-b / math.sqrt(2)) - math.erfc(-a / math.sqrt(2))) for a, b in zip(u[:-1], u[1:])]
    exact = np.where(u[:-1] > 0, upper, lower)
    keep = (np.abs(u[:-1]) < 30) & (np.abs(u[1:]) < 30)
    # measured 1.6e-13 (cells far out are differences of two close tail values); the difference of Phi itself
    # misses the upper cells by 100 %
    np.testing.assert_allclose(p[0, keep], exact[keep], rtol=1e-12, atol=0)
    assert p.sum() == pytest.approx(1.0, rel=1e-15)


@pytest.mark.parametrize("relative_std", [1e-2, 1e-9], ids=["product_of_variances", "product_underflows"])
def test_likelihood_of_many_modes_is_the_sum_of_normal_densities(relative_std):
    """Forty modes, no geometry nuisance: the likelihood is the product of independent normal densities
    (scipy's), whether the product of the forty variances is a normal float (1e-160) or underflows (1e-720,
    where the log-determinant must be summed mode by mode)."""
    from scipy.stats import norm

    from rotor_id.fleet.likelihood import log_likelihood_grid, rotor_data
    from rotor_id.fleet.table import RotorTable
    from rotor_id.fleet.transforms import core_transform

    m, z = 40, np.linspace(8.0, 12.0, 9)
    logf = np.log(100.0 * np.arange(1, m + 1))[None] + 0.01 * (z[:, None] - 10.0)
    empty = np.zeros((z.size, m, 0))
    table = RotorTable("toy", "toy", core_transform("Kc"), z, logf, np.full((z.size, m), 0.01), empty, empty, ())
    f = np.exp(logf[4]) * (1.0 + relative_std * np.linspace(-1.0, 1.0, m))
    data = rotor_data(table, f, np.full(m, relative_std))
    sigmas = np.array([0.0, relative_std])
    got = log_likelihood_grid(data, sigmas)
    for w, sm in enumerate(sigmas):
        sd = np.sqrt(relative_std**2 + sm**2)
        want = norm.logpdf(np.log(f)[None], table.log_frequencies(data.zq), sd).sum(axis=1)
        np.testing.assert_allclose(got[w], want, rtol=1e-10)
