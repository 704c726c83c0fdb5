"""The multilevel posterior over a product line's population, its Laplace approximation and its sampler.

Each rotor's core coordinate ``z_i`` (:mod:`.transforms`) is drawn from the population

    z_i ~ Normal(a + b . x_i, tau^2),

``x_i`` up to two covariates (standardised over the calibration rotors). With
the geometry integrated analytically (:mod:`.likelihood`) and ``z_i``
integrated by quadrature on its grid (cell weights are exact normal
probabilities, the two end cells reaching to -+inf where the frequencies are
saturated), the posterior is over ``phi = (a, b, log tau, log sigma_model)``
only (:func:`log_posterior`), exact given the surrogate; with ``mode_bias``
also ``bias_j``, a relative discrepancy of the j-th mode shared by every rotor
(the core model's systematic error on this product line: on the paper rotors the
first modes come out low and the third high on most rotors, which no core
parameter can move apart). Priors
(:class:`Priors`): ``a ~ N(z_default, s_a^2)``, ``b_c ~ N(0, s_a^2)``,
``tau ~ HalfNormal(s_a)`` with ``s_a`` a quarter of the parameter's z range (``z_default``:
the range's centre, :func:`rotor_id.fleet.calibration.population_priors`);
``sigma_model ~ HalfNormal(0.10)`` (a relative frequency discrepancy of about
10 % is the scale; a model within 1 % gets little penalty); ``bias_j ~ N(0, 0.10^2)``.

:func:`laplace` finds the posterior mode (BFGS on the closed-form gradient of
:func:`log_posterior_and_gradient`) and the Gaussian at it;
:func:`sample` runs emcee from there and reports R-hat and ESS (ArviZ,
walkers as chains).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
import scipy.optimize
from scipy.special import ndtr

from .likelihood import RotorData, RotorStack, log_likelihood_and_gradient, log_likelihood_grid, log_likelihood_stack, stack_rotors

__all__ = ["Priors", "FleetData", "fleet_data", "log_posterior", "PosteriorDraws", "laplace", "sample", "Diagnostics", "rotor_z_posterior", "SIGMA_MODEL_SCALE", "default_starts",
           "log_posterior_and_gradient"]

#: Scale of the half-normal prior of sigma_model (relative frequency discrepancy).
SIGMA_MODEL_SCALE = 0.10
#: Prior sd of the mode-wise bias shared by the product line (relative): the same scale as sigma_model.
MODE_BIAS_SD = 0.10


@dataclass(frozen=True)
class Priors:
    """Hyperpriors (z units).

    Attributes
    ----------
    a_mean: prior mean of the population mean (z; the calibration's: the centre of the model's range).
    a_sd: its sd, also the sd of each covariate slope and the scale of tau's half-normal.
    sigma_model_scale: scale of sigma_model's half-normal.
    bias_sd: sd of each mode's shared relative bias (normal, mean 0).
    """

    a_mean: float
    a_sd: float
    sigma_model_scale: float = SIGMA_MODEL_SCALE
    bias_sd: float = MODE_BIAS_SD


@dataclass(frozen=True, eq=False)
class FleetData:
    """The rotors of one calibration.

    Attributes
    ----------
    rotors: per-rotor data.
    covariate_names: names of the covariates (up to two).
    covariate_centre, covariate_scale: standardisation, shape (n_covariates,).
    priors: the hyperpriors.
    n_bias: number of mode-wise biases (0: none; else the modes of the calibration,
        bias_j shared by every rotor's j-th mode paired by order).
    stacks: the rotors grouped by shared grid (:func:`~.likelihood.stack_rotors`), made from ``rotors``.
    """

    rotors: tuple[RotorData, ...]
    covariate_names: tuple[str, ...]
    covariate_centre: np.ndarray
    covariate_scale: np.ndarray
    priors: Priors
    n_bias: int = 0
    stacks: tuple[RotorStack, ...] = field(init=False, repr=False)

    def __post_init__(self):
        object.__setattr__(self, "stacks", stack_rotors(self.rotors))

    @property
    def n_parameters(self) -> int:
        return 3 + len(self.covariate_names) + self.n_bias

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return ("a", *(f"b_{c}" for c in self.covariate_names), "log_tau", "log_sigma_model", *(f"bias_{j + 1}" for j in range(self.n_bias)))

    def standardised(self, x) -> np.ndarray:
        """Covariates (raw) -> standardised, shape (n_covariates,)."""
        return (np.asarray(x, float) - self.covariate_centre) / self.covariate_scale


def fleet_data(rotors: Sequence[RotorData], priors: Priors, covariate_names: Sequence[str] = (), *, mode_bias: bool = False) -> FleetData:
    """Bundle rotors; covariates standardised by their mean and sd over these rotors; ``mode_bias`` adds the mode-wise biases."""
    names = tuple(covariate_names)
    if len(names) > 2:
        raise ValueError(f"at most two covariates (nine rotors cannot carry more), got {names}")
    x = np.array([r.covariates for r in rotors], float).reshape(len(rotors), len(names))
    centre = x.mean(axis=0) if names else np.zeros(0)
    scale = x.std(axis=0) if names else np.ones(0)
    scale = np.where(scale > 0, scale, 1.0)
    return FleetData(tuple(rotors), names, centre, scale, priors, max(r.y.size for r in rotors) if mode_bias else 0)


def logsumexp(a: np.ndarray, axis: int, keepdims: bool = False) -> np.ndarray:
    """log(sum(exp(a))) along ``axis``, shifted by the maximum (a row of only -inf gives -inf).

    SciPy's ``scipy.special.logsumexp`` computes the same, but its array-API dispatch costs about
    0.9 ms a call here, against tens of microseconds for these small arrays; the posterior's mode
    search calls it about 10^5 times per calibration (measured: 105 of 193 s of a nine-rotor
    calibration with leave one out).
    """
    a = np.asarray(a, dtype=float)
    m = np.max(a, axis=axis, keepdims=True)
    m = np.where(np.isfinite(m), m, 0.0)
    e = np.subtract(a, m)
    np.exp(e, out=e)  # in place: one array fewer (0.43 -> 0.29 ms on the posterior's (8, 16, 301), measured)
    with np.errstate(divide="ignore"):
        out = np.log(np.sum(e, axis=axis, keepdims=True)) + m
    return out if keepdims else np.squeeze(out, axis=axis)


def _cell_probabilities(zq: np.ndarray, mean: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(u, P): the cell edges around zq (open end cells) standardised, ``u = (edge - mean) / tau`` (W, Q + 1), and
    P(z in cell q) for z ~ N(mean, tau) (W, Q).

    From the smaller tail ``t = Phi(-|u|)`` at each edge: cells below the mean ``t_{q+1} - t_q``, above it
    ``t_q - t_{q+1}``, the one holding it ``1 - t_q - t_{q+1}``. The difference of two values of ``Phi``
    near 1 would keep no digits of a cell far in the upper tail (8 sd: ``1 - Phi = 6e-16``), a staircase
    the posterior's gradient does not follow.
    """
    edges = np.concatenate([[-np.inf], 0.5 * (zq[1:] + zq[:-1]), [np.inf]])
    u = (edges[None, :] - mean[:, None]) / tau[:, None]
    t = ndtr(-np.abs(u))
    lo, hi = t[:, :-1], t[:, 1:]
    cell = np.where(u[:, 1:] <= 0.0, hi - lo, np.where(u[:, :-1] > 0.0, lo - hi, 1.0 - lo - hi))
    return u, np.maximum(cell, 0.0)


def _cell_log_weights(zq: np.ndarray, mean: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """log P(z in cell q) for z ~ N(mean, tau) (W,), cells around zq with open end cells, shape (W, Q)."""
    with np.errstate(divide="ignore"):
        return np.log(_cell_probabilities(zq, mean, tau)[1])


def _split(fleet: FleetData, phi: np.ndarray):
    """(a, b, tau, sigma_model, bias or None) of phi (W, P)."""
    c = len(fleet.covariate_names)
    bias = phi[:, 3 + c :] if fleet.n_bias else None
    return phi[:, 0], phi[:, 1 : 1 + c], np.exp(phi[:, 1 + c]), np.exp(phi[:, 2 + c]), bias


def log_prior(fleet: FleetData, phi) -> np.ndarray:
    """log prior density of phi (W, P), with the Jacobians of log tau and log sigma_model, shape (W,)."""
    phi = np.atleast_2d(phi)
    p = fleet.priors
    a, b, tau, sm, bias = _split(fleet, phi)
    out = -0.5 * ((a - p.a_mean) / p.a_sd) ** 2 - 0.5 * np.sum((b / p.a_sd) ** 2, axis=1)
    if bias is not None:
        out = out - 0.5 * np.sum((bias / p.bias_sd) ** 2, axis=1)
    out += -0.5 * (tau / p.a_sd) ** 2 + np.log(tau)
    out += -0.5 * (sm / p.sigma_model_scale) ** 2 + np.log(sm)
    return out


def _stack_means(fleet: FleetData, st: RotorStack, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The population mean ``a + b . x_i`` of each rotor of ``st`` and each row of phi, shape (R, W); without
    covariates one row for the whole stack, shape (1, W)."""
    if not fleet.covariate_names:
        return a[None, :]
    return a[None, :] + fleet.standardised(st.covariates) @ b.T


def log_posterior(fleet: FleetData, phi, *, exclude: int | None = None) -> np.ndarray:
    """Unnormalised log posterior of phi (W, P) -> (W,); ``exclude`` leaves one rotor out.

    The rotors sharing a grid are evaluated together (:class:`~.likelihood.RotorStack`); without
    covariates their population weights are one array for the whole stack.
    """
    phi = np.atleast_2d(np.asarray(phi, dtype=float))
    a, b, tau, sm, bias = _split(fleet, phi)
    out = log_prior(fleet, phi)
    terms = np.empty((len(fleet.rotors), phi.shape[0]))
    for st in fleet.stacks:
        means = _stack_means(fleet, st, a, b)
        logw = _cell_log_weights(st.zq, means.reshape(-1), np.tile(tau, means.shape[0])).reshape(*means.shape, -1)
        terms[st.members] = logsumexp(logw + log_likelihood_stack(st, sm, bias), axis=-1)
    for i in range(len(fleet.rotors)):
        if i != exclude:
            out = out + terms[i]
    return np.where(np.isfinite(out), out, -np.inf)


def _cell_log_weights_and_slopes(zq: np.ndarray, mean: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`_cell_log_weights` at each (mean, tau) (n,) and its d/d mean and d/d log tau, each shape (n, Q); slopes 0 on empty cells.

    ``P_q = Phi(u_{q+1}) - Phi(u_q)`` with ``u = (edge - mean) / tau``: ``dP/dmean = (phi(u_q) - phi(u_{q+1})) / tau``,
    ``dP/dlog tau = u_q phi(u_q) - u_{q+1} phi(u_{q+1})`` (both terms 0 at the open ends).
    """
    u, cell = _cell_probabilities(zq, mean, tau)
    with np.errstate(over="ignore", divide="ignore"):  # u^2 past the float range: phi(u) = 0; an empty cell: log 0
        pdf = np.exp(-0.5 * u**2) / np.sqrt(2.0 * np.pi)
        log_cell = np.log(cell)
    updf = np.where(np.isfinite(u), u, 0.0) * pdf  # u phi(u) -> 0 at the open ends
    full = cell > 0.0
    safe = np.where(full, cell, 1.0)
    d_mean = np.where(full, (pdf[:, :-1] - pdf[:, 1:]) / tau[:, None] / safe, 0.0)
    return log_cell, d_mean, np.where(full, (updf[:, :-1] - updf[:, 1:]) / safe, 0.0)


def _log_prior_gradient(fleet: FleetData, phi: np.ndarray) -> np.ndarray:
    """Gradient of :func:`log_prior` at phi (P,), shape (P,)."""
    p = fleet.priors
    c = len(fleet.covariate_names)
    a, b, tau, sm, bias = (None if v is None else v[0] for v in _split(fleet, phi[None]))
    g = np.zeros(phi.size)
    g[0] = -(a - p.a_mean) / p.a_sd**2
    g[1 : 1 + c] = -b / p.a_sd**2
    g[1 + c] = 1.0 - (tau / p.a_sd) ** 2
    g[2 + c] = 1.0 - (sm / p.sigma_model_scale) ** 2
    if bias is not None:
        g[3 + c :] = -bias / p.bias_sd**2
    return g


def log_posterior_and_gradient(fleet: FleetData, phi, *, exclude: int | None = None) -> tuple[float, np.ndarray]:
    """:func:`log_posterior` at one phi (P,) and its gradient (P,) in closed form.

    Each rotor's term is ``logsumexp_q(w_q + l_q)``, so its gradient is the mean of ``grad w_q + grad l_q``
    over the rotor's z posterior on its cells (softmax of ``w + l``): ``w_q`` the cell's log population weight
    (:func:`_cell_log_weights_and_slopes`), ``l_q`` the likelihood (:func:`~.likelihood.log_likelihood_and_gradient`);
    the population mean ``a + b . x_i`` carries ``d/d mean`` to ``a`` and to each slope times ``x_i``.
    The rotors sharing a grid are evaluated together, as in :func:`log_posterior` (the same value to the bit).
    A point of zero posterior density gives ``(-inf, 0)``.
    """
    phi = np.asarray(phi, dtype=float)
    c = len(fleet.covariate_names)
    a, b, tau, sm, bias = _split(fleet, phi[None])
    g = _log_prior_gradient(fleet, phi)
    totals = np.empty(len(fleet.rotors))
    for st in fleet.stacks:
        means = _stack_means(fleet, st, a, b)[:, 0]
        log_cell, d_mean, d_log_tau = _cell_log_weights_and_slopes(st.zq, means, np.full(means.size, tau[0]))
        ll, d_log_sigma, d_bias = log_likelihood_and_gradient(st, sm[0], None if bias is None else bias[0])
        terms = log_cell + ll  # (R, Q); log_cell has one row without covariates
        total = logsumexp(terms, axis=-1)
        totals[st.members] = total
        keep = np.isfinite(total) & (st.members != (-1 if exclude is None else exclude))
        if not keep.any():
            continue
        w = np.exp(terms[keep] - total[keep, None])
        g_mean = np.sum(w * (d_mean if d_mean.shape[0] == 1 else d_mean[keep]), axis=-1)
        g[0] += g_mean.sum()
        if c:
            g[1 : 1 + c] += g_mean @ fleet.standardised(st.covariates)[keep]
        g[1 + c] += np.sum(w * (d_log_tau if d_log_tau.shape[0] == 1 else d_log_tau[keep]))
        g[2 + c] += np.sum(w * d_log_sigma[keep])
        if bias is not None:
            g[3 + c : 3 + c + st.rho.shape[1]] += np.einsum("rq,rjq->j", w, d_bias[keep])
    out = float(log_prior(fleet, phi[None])[0])
    for i in range(len(fleet.rotors)):
        if i != exclude:
            out += float(totals[i])
    if not np.isfinite(out):
        return -np.inf, np.zeros(phi.size)
    return out, g


def rotor_z_posterior(fleet: FleetData, index: int, phi_draws: np.ndarray) -> np.ndarray:
    """Posterior probability of rotor ``index``'s z on its quadrature cells, averaged over phi draws (S, P); shape (Q,)."""
    a, b, tau, sm, bias = _split(fleet, np.atleast_2d(phi_draws))
    r = fleet.rotors[index]
    mean = a + b @ fleet.standardised(r.covariates) if fleet.covariate_names else a
    logw = _cell_log_weights(r.zq, mean, tau) + log_likelihood_grid(r, sm, bias)
    logw -= logsumexp(logw, axis=1, keepdims=True)
    return np.mean(np.exp(logw), axis=0)


@dataclass(frozen=True, eq=False)
class PosteriorDraws:
    """Draws of phi and how they were obtained.

    Attributes
    ----------
    method: ``"laplace"`` or ``"emcee"``.
    names: parameter names (``FleetData.parameter_names``).
    draws: shape (S, P).
    mode: the posterior mode found, shape (P,).
    covariance: the Laplace covariance at the mode, shape (P, P).
    diagnostics: the sampler's diagnostics (``emcee``) or ``None``.
    """

    method: str
    names: tuple[str, ...]
    draws: np.ndarray
    mode: np.ndarray
    covariance: np.ndarray
    diagnostics: "Diagnostics | None" = None


def _hessian(f_batch, x: np.ndarray, step: float = 1e-3) -> np.ndarray:
    """Central second differences of ``f_batch`` (rows of points (W, P) -> (W,)) at ``x`` (P,), shape (P, P):
    the diagonal from ``x +- step e_i``, the rest from the four points ``x +- step e_i +- step e_j``, all
    ``1 + 2 P^2`` points in one vectorised call."""
    n = x.size
    e = np.eye(n) * step
    iu, ju = np.triu_indices(n, 1)
    pts = [x[None], x + e, x - e]
    pts += [x + s * e[iu] + t * e[ju] for s, t in ((1, 1), (1, -1), (-1, 1), (-1, -1))]
    f = f_batch(np.vstack(pts))
    f0, fp, fm = f[0], f[1 : 1 + n], f[1 + n : 1 + 2 * n]
    fpp, fpm, fmp, fmm = np.split(f[1 + 2 * n :], 4)
    h = np.diag((fp - 2 * f0 + fm) / step**2)
    h[iu, ju] = h[ju, iu] = (fpp - fpm - fmp + fmm) / (4 * step**2)
    return h


def default_starts(fleet: FleetData) -> list[np.ndarray]:
    """Three search starts from the priors alone (population mean at its prior mean and +-1 prior sd): no data enter."""
    p = fleet.priors
    c = len(fleet.covariate_names)
    out = []
    for da in (-1.0, 0.0, 1.0):
        out.append(np.array([p.a_mean + da * p.a_sd, *([0.0] * c), np.log(0.5 * p.a_sd), np.log(0.05), *([0.0] * fleet.n_bias)]))
    return out


def laplace(fleet: FleetData, *, exclude: int | None = None, n_draws: int = 1000, seed: int = 0, starts: Sequence[np.ndarray] | None = None) -> PosteriorDraws:
    """Posterior mode of phi (best BFGS from ``starts``, default three spread ones, on the closed-form gradient
    :func:`log_posterior_and_gradient`) and draws from the Gaussian at it (Hessian by central differences)."""

    def neg(x):
        value, grad = log_posterior_and_gradient(fleet, x, exclude=exclude)
        return -value, -grad

    best = None
    for x0 in default_starts(fleet) if starts is None else starts:
        res = scipy.optimize.minimize(neg, x0, jac=True, method="BFGS", options={"gtol": 1e-5})
        if best is None or res.fun < best.fun:
            best = res
    h = _hessian(lambda phi: -log_posterior(fleet, phi, exclude=exclude), best.x)
    try:
        cov = np.linalg.inv(h)
        np.linalg.cholesky(cov)
    except np.linalg.LinAlgError:
        w, v = np.linalg.eigh(h)
        cov = (v / np.maximum(w, 1e-8)) @ v.T
    rng = np.random.default_rng(seed)
    draws = rng.multivariate_normal(best.x, cov, size=n_draws)
    return PosteriorDraws("laplace", fleet.parameter_names, draws, best.x, cov)


@dataclass(frozen=True)
class Diagnostics:
    """Sampler diagnostics (ArviZ, the walkers taken as chains).

    Attributes
    ----------
    r_hat: per parameter, the rank-normalised split R-hat.
    ess_bulk: per parameter, the bulk effective sample size.
    acceptance: mean acceptance fraction.
    n_walkers, n_steps, n_burn: the run.
    """

    r_hat: dict[str, float]
    ess_bulk: dict[str, float]
    acceptance: float
    n_walkers: int
    n_steps: int
    n_burn: int

    @property
    def converged(self) -> bool:
        """R-hat below 1.05 and bulk ESS above 100 for every parameter."""
        return all(v < 1.05 for v in self.r_hat.values()) and all(v > 100 for v in self.ess_bulk.values())


def sample(fleet: FleetData, *, exclude: int | None = None, n_walkers: int = 16, n_steps: int = 1500, n_burn: int = 500, seed: int = 0, start: PosteriorDraws | None = None) -> PosteriorDraws:
    """emcee (affine-invariant ensemble, vectorised) from around the Laplace mode; ArviZ R-hat and ESS."""
    import warnings

    import emcee

    with warnings.catch_warnings():  # ArviZ announces its refactor on import
        warnings.simplefilter("ignore", FutureWarning)
        import arviz as az

    start = laplace(fleet, exclude=exclude, seed=seed) if start is None else start
    rng = np.random.default_rng(seed)
    p = fleet.n_parameters
    sd = np.sqrt(np.clip(np.diag(start.covariance), 1e-6, 1.0))
    x0 = start.mode[None, :] + 0.5 * sd[None, :] * rng.standard_normal((n_walkers, p))
    sampler = emcee.EnsembleSampler(n_walkers, p, lambda x: log_posterior(fleet, x, exclude=exclude), vectorize=True)
    sampler.random_state = np.random.RandomState(seed).get_state()
    sampler.run_mcmc(x0, n_steps, progress=False)
    chain = sampler.get_chain()[n_burn:]  # (steps, walkers, P)
    posterior = {name: chain[:, :, k].T for k, name in enumerate(fleet.parameter_names)}
    ds = az.convert_to_dataset(posterior)
    rhat, ess = az.rhat(ds), az.ess(ds, method="bulk")
    diag = Diagnostics(
        {n: float(rhat[n]) for n in fleet.parameter_names},
        {n: float(ess[n]) for n in fleet.parameter_names},
        float(np.mean(sampler.acceptance_fraction)),
        n_walkers,
        n_steps,
        n_burn,
    )
    flat = chain.reshape(-1, p)
    return PosteriorDraws("emcee", fleet.parameter_names, flat, start.mode, start.covariance, diag)
