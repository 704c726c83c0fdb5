"""Hierarchical calibration of a product line: :func:`calibrate_fleet` and its result.

Steps: a surrogate table per rotor (:mod:`.table`, the costly part, spread by
``executor``), the multilevel posterior of the population (:mod:`.population`;
``method="laplace"`` the default, ``"emcee"`` the sampler), per-rotor posteriors
of the core parameter and of the geometry nuisances, profile intervals, and
leave-one-rotor-out predictions: each rotor predicted from the population
calibrated on the others, as an untested rotor would be.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..errors import InputError
from ..fit.noise import standard_uncertainty_hz
from ..measured import MeasuredModes
from ..models import build_model
from ..parallel import map_cases
from .covariates import covariate_values
from .geometry import GeometryPrior
from .likelihood import RotorData, rotor_data
from .population import FleetData, PosteriorDraws, Priors, fleet_data, laplace, log_posterior, rotor_z_posterior, sample
from .predict import predictive_draws, summarise
from .profile import profile_interval
from .table import build_table
from .transforms import core_transform

__all__ = ["FleetCalibration", "calibrate_fleet", "METHODS", "N_STORED_DRAWS", "MODE_BIAS_MIN_ROTORS", "population_priors"]

METHODS = ("laplace", "emcee")
#: Posterior draws of the hyperparameters kept in the result (and CAL.json) for prediction.
N_STORED_DRAWS = 400
#: Fewest rotors for the mode-wise bias by default: each leave-one-out fold then learns it from at least
#: four. Measured on three paper rotors (no geometry nuisances, branched): with the bias the held-out
#: error fell from 18.1 % to 8.7 % but the 95 % bands covered 8 of 11 frequencies (0.73; without: 0.91).
MODE_BIAS_MIN_ROTORS = 5
#: emcee walkers: 32 for the 7 parameters of a population with mode biases (at least 4 per parameter).
SAMPLER_WALKERS = 32
#: Table 5 averages (the models' defaults): the prior mean of the population.
_DEFAULTS = {"Kc": 5.1e10, "E_core": 12.0e9, "pt": 0.312}


@dataclass(frozen=True, eq=False)
class FleetCalibration:
    """The result of :func:`calibrate_fleet` (JSON: :mod:`.calibration_json`).

    Attributes
    ----------
    model, parameter, unit: the core model and its parameter.
    method: ``"laplace"`` or ``"emcee"``.
    geometry_source: ``"uncertainty"``, ``"paper"`` or ``"none"`` (how nuisances were set up).
    covariate_names, covariate_centre, covariate_scale: the population's covariates.
    element_length_m: mesh option used (``None``: the default).
    n_modes: model modes tabulated per rotor.
    posterior: the hyperparameter draws (full fit).
    population: summary dict (see :func:`_population_summary`).
    per_rotor: per rotor name, a summary dict (core parameter, profile interval, geometry).
    leave_one_out: per rotor name, predicted / measured / error % / inside 95 % (or ``None``).
    leave_one_out_summary: ``mean_abs_error_pct``, ``coverage_95``, ``n_frequencies`` (or ``None``).
    fleet: the data and surrogates the posterior was computed from (not in the JSON).
    """

    model: str
    parameter: str
    unit: str
    method: str
    geometry_source: str
    covariate_names: tuple[str, ...]
    covariate_centre: np.ndarray
    covariate_scale: np.ndarray
    element_length_m: float | None
    n_modes: int
    posterior: PosteriorDraws
    population: dict
    per_rotor: dict
    leave_one_out: dict | None
    leave_one_out_summary: dict | None
    fleet: FleetData | None = None

    def to_dict(self) -> dict:
        from .calibration_json import calibration_to_dict

        return calibration_to_dict(self)


def population_priors(parameter: str, z_lo: float, z_hi: float) -> Priors:
    """Hyperpriors: mean at the Table 5 average, sd a quarter of the z range."""
    return Priors(float(core_transform(parameter).to_z(_DEFAULTS[parameter])), (z_hi - z_lo) / 4.0)


def _posterior(fleet: FleetData, method: str, exclude: int | None, seed: int, sampler_steps: int, start: np.ndarray | None = None) -> PosteriorDraws:
    """The full posterior (``exclude=None``) or a fold's; a fold starts from the full fit's mode."""
    lap = laplace(fleet, exclude=exclude, seed=seed, starts=None if start is None else [start])
    if method == "laplace":
        return lap
    return sample(fleet, exclude=exclude, seed=seed, n_walkers=SAMPLER_WALKERS, n_steps=sampler_steps, n_burn=sampler_steps // 3, start=lap)


def _population_summary(fleet: FleetData, post: PosteriorDraws) -> dict:
    """Population summary; ``log_posterior_at_mode`` feeds the Laplace evidence."""
    t = fleet.rotors[0].table.transform
    d = post.draws
    c = len(fleet.covariate_names)
    a, tau, sm = d[:, 0], np.exp(d[:, 1 + c]), np.exp(d[:, 2 + c])
    rng = np.random.default_rng(1)
    z_new = a + tau * rng.standard_normal(a.size)  # at the covariates' centre
    q = lambda x: [float(v) for v in np.quantile(x, [0.025, 0.5, 0.975])]  # noqa: E731
    return {
        "z_mean": {"mean": float(a.mean()), "sd": float(a.std()), "q": q(a)},
        "z_sd": {"mean": float(tau.mean()), "sd": float(tau.std()), "q": q(tau)},
        "slopes": {name: {"mean": float(d[:, 1 + k].mean()), "sd": float(d[:, 1 + k].std())} for k, name in enumerate(fleet.covariate_names)},
        "sigma_model": {"mean": float(sm.mean()), "q": q(sm)},
        "mode_bias": [{"mean": float(d[:, 3 + c + j].mean()), "sd": float(d[:, 3 + c + j].std())} for j in range(fleet.n_bias)],
        "value_median": float(t.to_value(np.median(a))),
        "value_predictive_95": [float(t.to_value(v)) for v in np.quantile(z_new, [0.025, 0.975])],
        "transform": t.kind,
        "log_posterior_at_mode": float(log_posterior(fleet, post.mode[None])[0]),
    }


def _geometry_posterior(r: RotorData, cell_p: np.ndarray, sigma_model: float, bias: np.ndarray) -> dict:
    """Per nuisance: posterior mean and sd in prior-sd units, mixed over the rotor's z posterior."""
    names = r.table.nuisances
    if not names:
        return {}
    keep = np.flatnonzero(cell_p > 1e-4 * cell_p.max())
    w = cell_p[keep] / cell_p[keep].sum()
    jac = r.table.jacobian(r.zq[keep])[:, : r.y.size, :]
    dinv = 1.0 / (r.s**2 + sigma_model**2)
    prec = np.eye(len(names))[None] + np.einsum("qmk,m,qml->qkl", jac, dinv, jac)
    cov = np.linalg.inv(prec)
    base = r.table.log_frequencies(r.zq[keep])[:, : r.y.size]  # the linear model's mean (no curvature)
    mean = np.einsum("qkl,qml,m,qm->qk", cov, jac, dinv, r.y[None] - base - bias[None, : r.y.size])
    m = w @ mean
    second = np.einsum("q,qkl->kl", w, cov + mean[:, :, None] * mean[:, None, :])
    sd = np.sqrt(np.maximum(np.diag(second) - m**2, 0.0))
    return {n: {"posterior_mean_sd_units": float(m[k]), "posterior_sd_ratio": float(sd[k])} for k, n in enumerate(names)}


def _per_rotor(fleet: FleetData, post: PosteriorDraws) -> dict:
    t = fleet.rotors[0].table.transform
    c = len(fleet.covariate_names)
    sm = float(np.median(np.exp(post.draws[:, 2 + c])))
    bias = np.concatenate([np.median(post.draws[:, 3 + c :], axis=0), np.zeros(max(r.y.size for r in fleet.rotors))])
    sub = post.draws[:: max(1, post.draws.shape[0] // 200)]
    out = {}
    for i, r in enumerate(fleet.rotors):
        p = rotor_z_posterior(fleet, i, sub)
        cdf = np.cumsum(p)
        zq = [float(r.zq[min(np.searchsorted(cdf, x), r.zq.size - 1)]) for x in (0.025, 0.5, 0.975)]
        mean = float(p @ r.zq)
        out[r.name] = {
            "z_mean": mean,
            "z_sd": float(np.sqrt(max(p @ r.zq**2 - mean**2, 0.0))),
            "value_median": float(t.to_value(zq[1])),
            "value_ci95": [float(t.to_value(zq[0])), float(t.to_value(zq[2]))],
            "profile_95": profile_interval(r, sm, bias[: r.y.size]).to_dict(),
            "geometry": _geometry_posterior(r, p, sm, bias),
        }
    return out


def _loo_fold(args) -> dict:
    fleet, k, method, seed, steps, start = args
    post = _posterior(fleet, method, k, seed, steps, start)
    r = fleet.rotors[k]
    xs = fleet.standardised(r.covariates) if fleet.covariate_names else ()
    pred = summarise(r.name, predictive_draws(r.table, post.draws, covariates_std=xs, n_modes=r.y.size, relative_std=r.s, seed=seed))
    f = r.frequencies_hz
    inside = (f >= pred.band95_hz[0]) & (f <= pred.band95_hz[1])
    return {
        "predicted_hz": pred.median_hz.tolist(),
        "band95_hz": [list(x) for x in zip(pred.band95_hz[0].tolist(), pred.band95_hz[1].tolist())],
        "measured_hz": f.tolist(),
        "error_pct": ((pred.median_hz - f) / f * 100.0).tolist(),
        "inside_95": inside.tolist(),
    }


def _loo(fleet: FleetData, method: str, seed: int, steps: int, run: dict, start: np.ndarray) -> tuple[dict, dict]:
    jobs = [(fleet, k, method, seed, steps, start) for k in range(len(fleet.rotors))]
    folds = map_cases(_loo_fold, jobs, **run)
    per = {r.name: f for r, f in zip(fleet.rotors, folds)}
    errs = [np.mean(np.abs(f["error_pct"])) for f in folds]
    inside = [x for f in folds for x in f["inside_95"]]
    summary = {"mean_abs_error_pct": float(np.mean(errs)), "coverage_95": float(np.mean(inside)), "n_frequencies": len(inside)}
    return per, summary


def _source(geometries: Sequence[GeometryPrior]) -> str:
    """``"paper"`` if any rotor's nuisances are the reconstruction's, else ``"uncertainty"`` if any file's, else ``"none"``."""
    sources = {g.source for g in geometries}
    return "paper" if "paper" in sources else "uncertainty" if "uncertainty" in sources else "none"


def _table_job(args):
    geometry, model, n_modes, element_length_m, z_range = args
    return build_table(geometry, model, n_modes, element_length_m=element_length_m, z_range=z_range)


def calibrate_fleet(
    geometries: Sequence[GeometryPrior],
    measured: Sequence[MeasuredModes],
    model: str,
    *,
    covariates: Sequence[str] = (),
    method: str = "laplace",
    leave_one_out: bool = True,
    mode_bias: bool | None = None,
    element_length_m: float | None = None,
    sampler_steps: int = 3000,
    seed: int = 0,
    z_range: tuple[float, float] | None = None,
    executor=None,
    workers: int | None = None,
) -> FleetCalibration:
    """Multilevel calibration of ``model``'s core parameter over the rotors ``geometries[i]`` with data ``measured[i]``.

    Measured modes pair with the model's lowest modes by order. The per-rotor
    tables and the leave-one-out folds run through :func:`rotor_id.parallel.map_cases`
    (``executor``: any ``concurrent.futures`` executor; ``workers``: a local pool; default in this process).
    ``mode_bias`` adds a relative bias per mode index shared by the rotors (a
    systematic discrepancy of the core model on this product line, learned from
    the calibration rotors and carried into predictions); ``None`` (default): on
    from :data:`MODE_BIAS_MIN_ROTORS` rotors. ``z_range`` narrows the tabulated core coordinate (default: the parameter's
    bounds; beyond a narrowed range the frequencies are held at its ends, so
    narrow it only where the data say nothing outside). ``sampler_steps`` is the
    emcee run length per walker (a third burnt).
    """
    if method not in METHODS:
        raise InputError(f"unknown method {method!r}; valid: {', '.join(METHODS)}", field="method")
    if len(geometries) != len(measured) or len(geometries) < 2:
        raise InputError(f"a hierarchical calibration needs at least two rotors with data; got {len(geometries)} rotors, {len(measured)} sets")
    n_modes = max(len(d) for d in measured)
    if mode_bias is None:
        mode_bias = len(geometries) >= MODE_BIAS_MIN_ROTORS
    jobs = [(g, model, n_modes, element_length_m, z_range) for g in geometries]
    run = {"executor": executor, "workers": workers}
    tables = map_cases(_table_job, jobs, **run)
    rotors = [
        rotor_data(t, d.frequencies_hz, standard_uncertainty_hz(d.frequencies_hz, d.std_hz) / d.frequencies_hz, covariate_values(g.rotor, covariates))
        for t, d, g in zip(tables, measured, geometries)
    ]
    spec = build_model(geometries[0].rotor, model, element_length_m=element_length_m).parameters[0]
    fleet = fleet_data(rotors, population_priors(spec.name, *tables[0].transform.z_bounds(spec.lower, spec.upper)), covariates, mode_bias=mode_bias)
    post = _posterior(fleet, method, None, seed, sampler_steps)
    loo, loo_summary = _loo(fleet, method, seed, sampler_steps, run, post.mode) if leave_one_out else (None, None)
    keep = post.draws[np.linspace(0, post.draws.shape[0] - 1, min(N_STORED_DRAWS, post.draws.shape[0])).astype(int)]
    stored = PosteriorDraws(post.method, post.names, keep, post.mode, post.covariance, post.diagnostics)
    return FleetCalibration(
        model=model, parameter=spec.name, unit=spec.unit, method=method, geometry_source=_source(geometries),
        covariate_names=tuple(covariates), covariate_centre=fleet.covariate_centre, covariate_scale=fleet.covariate_scale,
        element_length_m=element_length_m, n_modes=n_modes, posterior=stored, population=_population_summary(fleet, post),
        per_rotor=_per_rotor(fleet, post), leave_one_out=loo, leave_one_out_summary=loo_summary, fleet=fleet,
    )  # fmt: skip
