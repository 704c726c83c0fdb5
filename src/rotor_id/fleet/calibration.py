"""Hierarchical calibration of a product line: :func:`calibrate_fleet` and its result.

Steps: a surrogate table per rotor (:mod:`.table`, the costly part, spread by
``executor``), the multilevel posterior of the population (:mod:`.population`;
``method="laplace"`` the default, ``"emcee"`` the sampler), per-rotor posteriors
of the core parameter and of the geometry nuisances, profile intervals, and
leave-one-rotor-out predictions: each rotor predicted from the population
calibrated on the others, as an untested rotor would be, scored (:mod:`.scores`)
beside the baselines of :mod:`.baselines`.

No leakage into a fold: the hyperpriors are fixed before any data (:func:`population_priors`:
the centre of the model's admissible range, not a value fitted to these rotors), and each fold
starts its search from those priors only (:func:`~.population.default_starts`), never from the
full-data posterior. Chosen after seeing the paper's nine rotors, and so not a test of them:
the mode-wise bias (the paper rotors' residuals showed modes 1-2 low and mode 3 high on most rotors)
and :data:`MODE_BIAS_MIN_ROTORS` (:data:`DESIGN_AFTER_DATA`, in the report).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Sequence

import numpy as np

from ..errors import InputError
from ..fit.noise import standard_uncertainty_hz
from ..measured import MeasuredModes
from ..models import ModelOptions
from ..models.spec import ModelSpec, as_model_spec
from ..parallel import map_cases
from .covariates import covariate_values
from .geometry import GeometryPrior
from .likelihood import RotorData, rotor_data
from .ceiling_prior import ceiling_case
from .baselines import BASELINES, bare_shaft_log_frequencies, baseline_folds, table5_fold_values
from .population import FleetData, PosteriorDraws, Priors, default_starts, fleet_data, laplace, log_posterior, rotor_z_posterior, sample
from .predict import predictive_draws
from .scores import paired_difference, score_draws, summarise_scores
from .profile import profile_interval
from .table import build_table

__all__ = ["FleetCalibration", "calibrate_fleet", "fleet_model", "METHODS", "N_STORED_DRAWS", "MODE_BIAS_MIN_ROTORS", "population_priors", "DESIGN_AFTER_DATA", "PRIOR_SOURCE"]

METHODS = ("laplace", "emcee")
#: Posterior draws of the hyperparameters kept in the result (and CAL.json) for prediction.
N_STORED_DRAWS = 400
#: Fewest rotors for the mode-wise bias by default: each leave-one-out fold then learns it from at least
#: four. Measured on three paper rotors (no geometry nuisances, branched): with the bias the held-out
#: error fell from 18.1 % to 8.7 % but the 95 % bands covered 8 of 11 frequencies (0.73; without: 0.91).
MODE_BIAS_MIN_ROTORS = 5
#: emcee walkers: 32 for the 7 parameters of a population with mode biases (at least 4 per parameter).
SAMPLER_WALKERS = 32
#: Where the population's hyperprior comes from (no rotor's data; stated in CAL.json and the report).
PRIOR_SOURCE = "centre of the model's admissible range in z, sd a quarter of the range (no rotor's data)"
#: Design choices made after seeing the paper's nine rotors' residuals (named in the report: not tested by them).
DESIGN_AFTER_DATA = (
    "mode-wise bias shared by the rotors: added after the nine paper rotors' residuals showed modes 1-2 low and mode 3 high",
    f"mode-wise bias on from {MODE_BIAS_MIN_ROTORS} rotors: chosen on three paper rotors' held-out coverage",
)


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
    leave_one_out: per rotor name, predicted / bands / measured / error % / inside 50 and 95 % / scores,
        and the fold's prior and search starts (or ``None``).
    leave_one_out_summary: :func:`~.scores.summarise_scores` of the folds (or ``None``).
    baselines: ``methods`` (per baseline and ``hierarchical``, its summary), ``paired_vs_hierarchical``,
        ``per_rotor``, ``fixed_value_source``, ``prior_source``, ``design_after_data`` (or ``None``).
    reconstructed: the rotors that are reconstructions of the paper's (their core values are the reconstructions').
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
    baselines: dict | None = None
    reconstructed: tuple[str, ...] = ()
    fleet: FleetData | None = None

    def to_dict(self) -> dict:
        from .calibration_json import calibration_to_dict

        return calibration_to_dict(self)


def population_priors(parameter: str, z_lo: float, z_hi: float) -> Priors:
    """Hyperpriors fixed before any data (:data:`PRIOR_SOURCE`): mean at the centre of ``[z_lo, z_hi]``, sd a quarter of it.

    The paper's Table 5 average, the prior mean before, was fitted to the same nine rotors a fold holds out.
    """
    return Priors(0.5 * (z_lo + z_hi), (z_hi - z_lo) / 4.0)


def _posterior(fleet: FleetData, method: str, exclude: int | None, seed: int, sampler_steps: int) -> PosteriorDraws:
    """The full posterior (``exclude=None``) or a fold's, each searched from the priors' own starts."""
    lap = laplace(fleet, exclude=exclude, seed=seed, starts=default_starts(fleet))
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
        "prior": {"a_mean": fleet.priors.a_mean, "a_sd": fleet.priors.a_sd, "source": PRIOR_SOURCE},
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


def _loo_fold(args) -> tuple[dict, object]:
    fleet, k, method, seed, steps = args
    post = _posterior(fleet, method, k, seed, steps)
    r = fleet.rotors[k]
    xs = fleet.standardised(r.covariates) if fleet.covariate_names else ()
    scores = score_draws(predictive_draws(r.table, post.draws, covariates_std=xs, n_modes=r.y.size, relative_std=r.s, seed=seed), r.frequencies_hz)
    p = fleet.priors
    setup = {"prior": {"a_mean": p.a_mean, "a_sd": p.a_sd, "sigma_model_scale": p.sigma_model_scale, "bias_sd": p.bias_sd},
             "starts": [x.tolist() for x in default_starts(fleet)]}  # fmt: skip
    return {**scores.to_dict(), **setup}, scores


def _loo(fleet: FleetData, method: str, seed: int, steps: int, run: dict) -> tuple[dict, dict, dict]:
    jobs = [(fleet, k, method, seed, steps) for k in range(len(fleet.rotors))]
    folds = map_cases(_loo_fold, jobs, **run)
    per = {r.name: f[0] for r, f in zip(fleet.rotors, folds)}
    scored = {r.name: f[1] for r, f in zip(fleet.rotors, folds)}
    return per, summarise_scores(scored, seed=seed), scored


def _baselines(fleet: FleetData, geometries: Sequence[GeometryPrior], parameter: str, hierarchical: dict, seed: int, element_length_m) -> dict:
    """The baselines of :mod:`.baselines` beside the hierarchical folds ``hierarchical`` (rotor -> FrequencyScores)."""
    t = fleet.rotors[0].table.transform
    names = [r.name for r in fleet.rotors]
    values, source = table5_fold_values(parameter, names)
    bare = [bare_shaft_log_frequencies(g.rotor, r.y.size, element_length_m=element_length_m) for g, r in zip(geometries, fleet.rotors)]
    folds = {**baseline_folds(fleet.rotors, bare, [t.to_z(v) for v in values], seed=seed), "hierarchical": hierarchical}
    return {
        "methods": {name: summarise_scores(f, seed=seed) for name, f in folds.items()},
        "paired_vs_hierarchical": {name: paired_difference(folds[name], hierarchical, seed=seed) for name in BASELINES},
        "per_rotor": {name: {rotor: s.to_dict() for rotor, s in f.items()} for name, f in folds.items() if name != "hierarchical"},
        "fixed_value_source": source,
        "fixed_values": dict(zip(names, values.tolist())),
        "prior_source": PRIOR_SOURCE,
        "design_after_data": list(DESIGN_AFTER_DATA) if fleet.n_bias else list(DESIGN_AFTER_DATA[1:]),
    }


def _source(geometries: Sequence[GeometryPrior]) -> str:
    """``"paper"`` if any rotor's nuisances are the reconstruction's, else ``"uncertainty"`` if any file's, else ``"none"``."""
    sources = {g.source for g in geometries}
    return "paper" if "paper" in sources else "uncertainty" if "uncertainty" in sources else "none"


def _reconstructed(geometries: Sequence[GeometryPrior]) -> tuple[str, ...]:
    """Names of the rotors that are paper reconstructions (by their nuisances' source or their name)."""
    from ..paper.tables import paper_rotor_names

    names = set(paper_rotor_names())
    return tuple(g.rotor.name for g in geometries if g.source == "paper" or g.rotor.name in names)


@dataclass(frozen=True)
class _TableJob:
    """One task of :func:`_table_job`: a rotor's geometry prior, the model, the modes, the tabulated z range."""

    geometry: GeometryPrior
    model: ModelSpec
    n_modes: int
    z_range: tuple[float, float] | None


def _table_job(job: _TableJob):
    return build_table(job.geometry, job.model.name, job.n_modes, element_length_m=job.model.element_length_m,
                       z_range=job.z_range)


def fleet_model(model: ModelSpec | str) -> ModelSpec:
    """``model`` as a :class:`ModelSpec` a fleet calibration can record (its name and ``element_length_m``);
    an :class:`InputError` naming the other options set."""
    spec = as_model_spec(model)
    plain = ModelOptions(element_length_m=spec.element_length_m)
    other = [f.name for f in fields(ModelOptions) if getattr(spec.options, f.name) != getattr(plain, f.name)]
    if other:
        raise InputError(f"a fleet calibration records the model as its name and element_length_m only (CAL.json); "
                         f"options {', '.join(other)} are not supported", field="model.options")
    return spec


def calibrate_fleet(
    geometries: Sequence[GeometryPrior],
    measured: Sequence[MeasuredModes],
    model: ModelSpec | str,
    *,
    covariates: Sequence[str] = (),
    method: str = "laplace",
    leave_one_out: bool = True,
    mode_bias: bool | None = None,
    sampler_steps: int = 3000,
    seed: int = 0,
    z_range: tuple[float, float] | None = None,
    baselines: bool = True,
    ceiling_draws: int = 0,
    executor=None,
    workers: int | None = None,
) -> FleetCalibration:
    """Multilevel calibration of ``model``'s core parameter over the rotors ``geometries[i]`` with data ``measured[i]``.

    ``model``: a :class:`~rotor_id.models.spec.ModelSpec` (or a core model's name for ``ModelSpec(name)``);
    the calibration (and CAL.json, which predictions rebuild the model from) records the model by its name
    and its options' ``element_length_m``, so other options are refused (:func:`fleet_model`).

    Measured modes pair with the model's lowest modes by order. The per-rotor
    tables and the leave-one-out folds run through :func:`rotor_id.parallel.map_cases`
    (``executor``: any ``concurrent.futures`` executor; ``workers``: a local pool; default in this process).
    ``mode_bias`` adds a relative bias per mode index shared by the rotors (a
    systematic discrepancy of the core model on this product line, learned from
    the calibration rotors and carried into predictions); ``None`` (default): on
    from :data:`MODE_BIAS_MIN_ROTORS` rotors. ``z_range`` narrows the tabulated core coordinate (default: the parameter's
    bounds; beyond a narrowed range the frequencies are held at its ends, so
    narrow it only where the data say nothing outside). ``sampler_steps`` is the
    emcee run length per walker (a third burnt). ``baselines`` (with ``leave_one_out``) scores
    the baselines of :mod:`.baselines` on the same folds. ``ceiling_draws`` > 0 adds to each rotor's
    ``per_rotor`` entry its ``ceiling``: the probability that each measured frequency lies above the
    physical ceiling over its geometry prior (:func:`~.ceiling_prior.ceiling_probability`, that many draws).
    """
    spec = fleet_model(model)
    model, element_length_m = spec.name, spec.element_length_m
    if method not in METHODS:
        raise InputError(f"unknown method {method!r}; valid: {', '.join(METHODS)}", field="method")
    if len(geometries) != len(measured) or len(geometries) < 2:
        raise InputError(f"a hierarchical calibration needs at least two rotors with data; got {len(geometries)} rotors, {len(measured)} sets")
    n_modes = max(len(d) for d in measured)
    if mode_bias is None:
        mode_bias = len(geometries) >= MODE_BIAS_MIN_ROTORS
    jobs = [_TableJob(g, spec, n_modes, z_range) for g in geometries]
    run = {"executor": executor, "workers": workers}
    tables = map_cases(_table_job, jobs, **run)
    rotors = [
        rotor_data(t, d.frequencies_hz, standard_uncertainty_hz(d.frequencies_hz, d.std_hz) / d.frequencies_hz, covariate_values(g.rotor, covariates))
        for t, d, g in zip(tables, measured, geometries)
    ]
    core = spec.build(geometries[0].rotor).parameters[0]
    fleet = fleet_data(rotors, population_priors(core.name, *tables[0].transform.z_bounds(core.lower, core.upper)), covariates, mode_bias=mode_bias)
    post = _posterior(fleet, method, None, seed, sampler_steps)
    loo, loo_summary, scored = _loo(fleet, method, seed, sampler_steps, run) if leave_one_out else (None, None, None)
    base = _baselines(fleet, geometries, core.name, scored, seed, element_length_m) if leave_one_out and baselines else None
    per_rotor = _per_rotor(fleet, post)
    if ceiling_draws > 0:
        ceilings = map_cases(ceiling_case, [(g, d, ceiling_draws, element_length_m) for g, d in zip(geometries, measured)], **run)
        for r, c in zip(fleet.rotors, ceilings):
            per_rotor[r.name]["ceiling"] = c.to_dict()
    keep = post.draws[np.linspace(0, post.draws.shape[0] - 1, min(N_STORED_DRAWS, post.draws.shape[0])).astype(int)]
    stored = PosteriorDraws(post.method, post.names, keep, post.mode, post.covariance, post.diagnostics)
    return FleetCalibration(
        model=model, parameter=core.name, unit=core.unit, method=method, geometry_source=_source(geometries),
        covariate_names=tuple(covariates), covariate_centre=fleet.covariate_centre, covariate_scale=fleet.covariate_scale,
        element_length_m=element_length_m, n_modes=n_modes, posterior=stored, population=_population_summary(fleet, post),
        per_rotor=per_rotor, leave_one_out=loo, leave_one_out_summary=loo_summary, baselines=base,
        reconstructed=_reconstructed(geometries), fleet=fleet,
    )  # fmt: skip
