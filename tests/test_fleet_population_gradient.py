"""The closed-form gradient of the population's log posterior against central finite differences of the posterior.

Synthetic surrogates (no FE: a smooth closed-form log f(z), two geometry nuisances), two covariates, the
mode-wise biases, a left-out rotor; points spread around a plausible population. The finite differences
are of :func:`log_posterior` itself, which the gradient's code does not call for its slopes.
"""

from __future__ import annotations

import numpy as np
import pytest

from rotor_id.fleet.likelihood import rotor_data
from rotor_id.fleet.population import Priors, fleet_data, laplace, log_posterior, log_posterior_and_gradient
from rotor_id.fleet.table import RotorTable
from rotor_id.fleet.transforms import core_transform

#: Central differences at this step err by ~ h^2 |f'''| / 6 ~ 1e-10 relative here; rounding ~ eps |f| / h ~ 1e-10.
STEP = 1e-5
#: Largest relative miss over the points below: 2e-10 measured (the tolerance allows 50 times that).
RTOL = 1e-8


def _table(k: int) -> RotorTable:
    z = np.linspace(7.0, 13.0, 31)
    base = np.log(np.array([100.0, 260.0, 480.0, 700.0])) * (1.0 + 0.02 * k)
    logf = base[None] + 0.3 * np.tanh((z[:, None] - 10.0 - 0.1 * k) / (1.0 + 0.2 * np.arange(4)))
    slope = 0.3 / (1.0 + 0.2 * np.arange(4)) / np.cosh((z[:, None] - 10.0 - 0.1 * k) / (1.0 + 0.2 * np.arange(4))) ** 2
    rng = np.random.default_rng(k)
    jac = 0.004 * rng.standard_normal((1, 4, 2)) * (1.0 + 0.05 * z[:, None, None])
    curv = 1e-4 * rng.standard_normal((1, 4, 2)) * np.ones((z.size, 1, 1))
    return RotorTable(f"r{k}", "toy", core_transform("Kc"), z, logf, slope, jac, curv, ("d1", "d2"))


def _fleet(mode_bias: bool):
    rng = np.random.default_rng(7)
    rotors = []
    for k in range(5):
        t = _table(k)
        f = t.frequencies_hz([10.0 + 0.4 * rng.standard_normal()])[0] * (1.0 + 0.01 * rng.standard_normal(4))
        rotors.append(rotor_data(t, f, np.full(4, 0.01), covariates=(1.0 + k, 3.0 - 0.5 * k**2)))
    return fleet_data(rotors, Priors(10.0, 1.5), ("x1", "x2"), mode_bias=mode_bias)


def _central(fleet, phi, exclude):
    e = np.eye(phi.size) * STEP
    up = log_posterior(fleet, phi[None] + e, exclude=exclude)
    down = log_posterior(fleet, phi[None] - e, exclude=exclude)
    return (up - down) / (2.0 * STEP)


@pytest.mark.parametrize("mode_bias", [False, True])
@pytest.mark.parametrize("exclude", [None, 2])
def test_gradient_is_the_finite_difference_of_the_posterior(mode_bias, exclude):
    fleet = _fleet(mode_bias)
    rng = np.random.default_rng(3)
    centre = np.array([10.0, 0.1, -0.1, np.log(0.4), np.log(0.02), *([0.0] * fleet.n_bias)])
    for _ in range(8):
        phi = centre + rng.normal(size=centre.size) * np.array([0.5, 0.3, 0.3, 0.5, 0.5, *([0.03] * fleet.n_bias)])
        value, grad = log_posterior_and_gradient(fleet, phi, exclude=exclude)
        assert value == log_posterior(fleet, phi[None], exclude=exclude)[0]
        np.testing.assert_allclose(grad, _central(fleet, phi, exclude), rtol=RTOL, atol=RTOL * np.max(np.abs(grad)))


def test_left_out_rotor_leaves_no_trace_in_the_gradient():
    fleet = _fleet(True)
    phi = np.array([10.2, 0.1, -0.1, np.log(0.4), np.log(0.02), 0.01, -0.02, 0.0, 0.01])
    changed = list(fleet.rotors)
    t = changed[2].table
    changed[2] = rotor_data(t, changed[2].frequencies_hz * 1.05, changed[2].s, covariates=changed[2].covariates)
    other = fleet_data(changed, fleet.priors, fleet.covariate_names, mode_bias=True)
    assert other.covariate_centre.tolist() == fleet.covariate_centre.tolist()
    a, b = log_posterior_and_gradient(fleet, phi, exclude=2), log_posterior_and_gradient(other, phi, exclude=2)
    assert a[0] == b[0] and np.array_equal(a[1], b[1])
    assert log_posterior_and_gradient(fleet, phi)[0] != log_posterior_and_gradient(other, phi)[0]


def test_laplace_mode_has_zero_gradient():
    fleet = _fleet(False)
    lap = laplace(fleet, n_draws=10)
    _, grad = log_posterior_and_gradient(fleet, lap.mode)
    assert np.max(np.abs(grad)) < 1e-5  # BFGS's gtol
    assert np.max(np.abs(_central(fleet, lap.mode, None))) < 1e-5


def _mixed_fleet():
    """Six rotors on three grids (two z ranges) and two mode counts: three stacks of rotors evaluated together."""
    rng = np.random.default_rng(11)
    rotors = []
    for k in range(6):
        t = _table(k)
        if k % 3 == 1:  # a narrower z range: another quadrature grid
            keep = (t.z >= 8.0) & (t.z <= 12.4)
            t = RotorTable(t.rotor, t.model, t.transform, t.z[keep], t.logf[keep], t.dlogf_dz[keep], t.jac[keep], t.curvature[keep], t.nuisances)
        m = 3 if k % 3 == 2 else 4  # fewer measured modes: another stack on the same grid
        f = t.frequencies_hz([10.0 + 0.4 * rng.standard_normal()])[0][:m] * (1.0 + 0.01 * rng.standard_normal(m))
        rotors.append(rotor_data(t, f, np.full(m, 0.01), covariates=(1.0 + k, 3.0 - 0.5 * k**2)))
    return fleet_data(rotors, Priors(10.0, 1.5), ("x1", "x2"), mode_bias=True)


def _reference_log_posterior(fleet, phi, exclude):
    """The posterior rotor by rotor: scipy's normal cell probabilities of the population, the multivariate normal
    density of each rotor's log frequencies (covariance J J^T + C C^T / 2 + diag(s^2 + sigma^2)) by Cholesky
    factors (not the package's eigenbasis), scipy's log-sum-exp."""
    from scipy.special import logsumexp
    from scipy.stats import norm

    from rotor_id.fleet.population import log_prior

    a, b, tau, sm, bias = phi[0], phi[1:3], np.exp(phi[3]), np.exp(phi[4]), phi[5:]
    out = float(log_prior(fleet, phi[None])[0])
    for i, r in enumerate(fleet.rotors):
        if i == exclude:
            continue
        mean = a + b @ fleet.standardised(r.covariates)
        edges = np.concatenate([[-np.inf], 0.5 * (r.zq[1:] + r.zq[:-1]), [np.inf]])
        with np.errstate(divide="ignore"):  # cells beyond the float range of the far tail
            log_cell = np.log(np.diff(norm.cdf(edges, mean, tau)))
        m = r.y.size
        chol = np.linalg.cholesky(r.jjt + np.diag(r.s**2 + sm**2)[None])  # (Q, m, m)
        white = np.linalg.solve(chol, (r.y[None] - r.mu - bias[None, :m])[:, :, None])[:, :, 0]
        ll = -0.5 * np.sum(white**2, axis=1) - np.sum(np.log(np.diagonal(chol, axis1=1, axis2=2)), axis=1) - 0.5 * m * np.log(2 * np.pi)
        out += logsumexp(log_cell + ll)
    return out


@pytest.mark.parametrize("exclude", [None, 1])
def test_rotors_on_several_grids_give_the_rotor_by_rotor_posterior(exclude):
    fleet = _mixed_fleet()
    assert sorted(len(s.members) for s in fleet.stacks) == [2, 2, 2]
    rng = np.random.default_rng(5)
    centre = np.array([10.0, 0.1, -0.1, np.log(0.4), np.log(0.02), 0.0, 0.0, 0.0, 0.0])
    phis = centre + rng.normal(size=(6, centre.size)) * np.array([0.3, 0.2, 0.2, 0.3, 0.3, 0.01, 0.01, 0.01, 0.01])
    got = log_posterior(fleet, phis, exclude=exclude)
    for phi, value in zip(phis, got):
        # measured: within 5e-16 relative (Cholesky factors against the package's eigenbasis: rounding)
        assert value == pytest.approx(_reference_log_posterior(fleet, phi, exclude), rel=1e-10)
        assert log_posterior_and_gradient(fleet, phi, exclude=exclude)[0] == log_posterior(fleet, phi[None], exclude=exclude)[0]
