"""The posterior's own numerics against SciPy's: the shifted log-sum-exp and the batched forward difference."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import approx_fprime
from scipy.special import logsumexp as scipy_logsumexp

from rotor_id.fleet.population import _forward_difference, logsumexp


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


def test_forward_difference_is_the_two_point_rule():
    """Against the closed-form gradient of a smooth function, and SciPy's own forward difference."""

    def f_batch(phi):
        return np.sin(phi[:, 0]) * np.exp(0.3 * phi[:, 1]) + phi[:, 2] ** 3

    x = np.array([0.7, -1.9, 2.5])
    exact = np.array([np.cos(0.7) * np.exp(0.3 * -1.9), 0.3 * np.sin(0.7) * np.exp(0.3 * -1.9), 3 * 2.5**2])
    g = _forward_difference(f_batch, x)
    # forward differences: error ~ sqrt(eps) * |f''| * max(1, |x|) ~ 1e-7 here
    np.testing.assert_allclose(g, exact, rtol=0, atol=1e-6)
    h = np.sqrt(np.finfo(float).eps) * np.where(x >= 0, 1.0, -1.0) * np.maximum(1.0, np.abs(x))
    np.testing.assert_allclose(g, approx_fprime(x, lambda v: f_batch(v[None])[0], h), rtol=1e-12, atol=1e-12)
