"""The noise test's power and the detection limit (rotor_id.discrepancy.statistics) against closed
forms of the noncentral chi-square law and a Monte Carlo of a linear least-squares fit."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.optimize
import scipy.stats

from rotor_id.discrepancy.statistics import (ALPHA, DETECTION_POWER, chi2_quantile, detection_noncentrality,
                                              detection_strength, noise_test_power)
from rotor_id.errors import InputError


def _phi(x: float) -> float:
    return 0.5 * (1.0 + math.erf(x / math.sqrt(2.0)))


def _power_dof1(lam: float, q: float) -> float:
    """dof 1: X = (Z + sqrt(lam))^2 > q  <=>  |Z + sqrt(lam)| > sqrt(q) (closed form with the normal CDF)."""
    return _phi(math.sqrt(lam) - math.sqrt(q)) + _phi(-math.sqrt(lam) - math.sqrt(q))


def _power_even_dof(lam: float, q: float, dof: int) -> float:
    """Even dof: the Poisson mixture of central laws, each tail an Erlang sum (plain floats, no SciPy)."""
    m0, total, j = dof // 2, 0.0, 0
    while True:
        w = math.exp(-lam / 2.0 + j * math.log(lam / 2.0) - math.lgamma(j + 1)) if lam > 0 else float(j == 0)
        tail = math.exp(-q / 2.0) * sum(math.exp(i * math.log(q / 2.0) - math.lgamma(i + 1)) for i in range(m0 + j))
        total += w * tail
        j += 1
        if j > lam / 2.0 + 60 and w < 1e-16:
            return total


@pytest.mark.parametrize("lam", [0.5, 3.0, 3.8414588, 10.0])
def test_power_dof1_closed_form(lam):
    q = scipy.stats.chi2.isf(ALPHA, 1)
    assert noise_test_power(lam, 1) == pytest.approx(_power_dof1(lam, q), rel=1e-9)


@pytest.mark.parametrize("dof", [2, 4, 36])
@pytest.mark.parametrize("lam", [1.0, 12.0, 40.0])
def test_power_even_dof_series(dof, lam):
    q = scipy.stats.chi2.isf(ALPHA, dof)
    assert noise_test_power(lam, dof) == pytest.approx(_power_even_dof(lam, q, dof), rel=1e-8)


@pytest.mark.parametrize("dof", [1, 4, 36])
def test_detection_noncentrality_is_half_power(dof):
    q = scipy.stats.chi2.isf(ALPHA, dof)
    closed = (lambda lam: _power_dof1(lam, q)) if dof == 1 else (lambda lam: _power_even_dof(lam, q, dof))
    expected = scipy.optimize.brentq(lambda lam: closed(lam) - 0.5, 1e-6, 200.0, xtol=1e-12)
    assert DETECTION_POWER == 0.5
    assert detection_noncentrality(dof) == pytest.approx(expected, rel=1e-7)


def test_old_definition_power():
    """The limit set at lambda = the 95 % quantile (the former definition) has power 0.99 at dof 35, about 0.5 at dof 1."""
    assert noise_test_power(chi2_quantile(35), 35) > 0.99
    assert noise_test_power(chi2_quantile(1), 1) == pytest.approx(0.5, abs=1e-4)
    assert chi2_quantile(35) == pytest.approx(scipy.stats.chi2.ppf(0.95, 35), rel=1e-10)
    assert noise_test_power(0.0, 7) == ALPHA


def _lsq_chi2(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Residual sum of squares of the least-squares fit of columns x (n, p) to each column of y (n, k)."""
    beta, *_ = np.linalg.lstsq(x, y, rcond=None)
    return ((y - x @ beta) ** 2).sum(axis=0)


def test_monte_carlo_linear_fit_half_power():
    """A linear model of 2 parameters fitted to 14 rows; a 'mechanism' d(s) = s v + s^2 w outside its span.
    At the strength detection_strength finds, the refitted residual chi2 of noisy data (unit sigma)
    exceeds the 5 % quantile in half of 40000 draws (3 sigma of the binomial: 0.0075)."""
    rng = np.random.default_rng(7)
    n, p = 14, 2
    x = rng.normal(size=(n, p))
    v, w = rng.normal(size=n), rng.normal(size=n)
    base = x @ np.array([1.0, -2.0])

    def lam(s: float) -> float:
        return float(_lsq_chi2(x, (base + s * v + s * s * w)[:, None])[0])

    dof = n - p
    s50, lam50, reached = detection_strength(lam, dof, start=1e-3, max_strength=10.0, rtol=1e-4)
    assert reached and lam50 == pytest.approx(detection_noncentrality(dof), rel=1e-4)
    y = (base + s50 * v + s50 * s50 * w)[:, None] + rng.normal(size=(n, 40000))
    fired = float(np.mean(_lsq_chi2(x, y) > scipy.stats.chi2.isf(ALPHA, dof)))
    assert fired == pytest.approx(0.5, abs=0.0075)
    # the former definition (lambda = the quantile) at its own strength: power 0.9 here, not 0.5
    s_old = scipy.optimize.brentq(lambda s: lam(s) - chi2_quantile(dof), 0.0, s50 * 10)
    y = (base + s_old * v + s_old * s_old * w)[:, None] + rng.normal(size=(n, 40000))
    fired_old = float(np.mean(_lsq_chi2(x, y) > scipy.stats.chi2.isf(ALPHA, dof)))
    assert fired_old == pytest.approx(noise_test_power(chi2_quantile(dof), dof), abs=0.0075)
    assert fired_old > 0.85


def test_detection_strength_not_reached():
    s, lam, reached = detection_strength(lambda s: 0.01 * s * s, 3, start=0.1, max_strength=2.0)
    assert not reached and s == 2.0 and lam == pytest.approx(0.04)


@pytest.mark.parametrize("kwargs", [dict(noncentrality=-1.0, dof=3), dict(noncentrality=1.0, dof=0),
                                    dict(noncentrality=1.0, dof=2.5), dict(noncentrality=float("nan"), dof=3)])
def test_bad_arguments(kwargs):
    with pytest.raises(InputError):
        noise_test_power(**kwargs)
    with pytest.raises(InputError):
        detection_noncentrality(3, power=0.01)
