"""The paper's nine rotors under the fleet calibration, side by side with Table 6 and our least squares.

For each core model: leave-one-rotor-out posterior-predictive error and 95 %
coverage of the multilevel calibration with the reconstruction's free choices
as geometry nuisances (:func:`rotor_id.fleet.geometry.paper_geometry`); the
paper's Table 6 (its own geometries, the parameter fixed at the Table 5
average: in-sample); our joint least-squares leave-one-rotor-out on the
nominal reconstructions (:func:`rotor_id.fit.calibrate`); the model error
``sigma_model``; the Laplace log evidence (which core model the data prefer
once geometry is free; the hyperpriors are each model's own); and how much
each geometry nuisance is pinned by the data (posterior sd / prior sd,
averaged over rotors: 1 = nothing learned); the baselines of :mod:`.baselines` on the same
folds with every score (:mod:`.scores`); and per rotor and mode the probability that the measured
frequency lies above the physical ceiling over the reconstruction's prior (:mod:`.ceiling_prior`).

:func:`fleet_summary_markdown` is what the ``reproduce`` summary can print, with what the nine
reconstructed rotors can and cannot tell (:func:`what_the_rotors_tell`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..core_models import core_model, paper_core_models
from ..fit import calibrate
from ..io import load_modes
from ..models import build_model
from ..paper.reconstruction import reconstruct
from ..paper.tables import modes_table3_path, paper_rotor_names, table6
from ..parallel import map_cases
from .calibration import FleetCalibration, calibrate_fleet
from .ceiling_prior import N_CEILING_DRAWS, CeilingProbability, ceiling_case
from .geometry import paper_geometry

__all__ = ["FleetModelRow", "FleetPaperStudy", "fleet_paper_study", "fleet_summary_markdown", "reproduce_section", "log_evidence", "PAPER_MODELS",
           "baselines_markdown", "ceiling_markdown", "what_the_rotors_tell", "paper_ceilings"]  # fmt: skip

PAPER_MODELS = paper_core_models()


@dataclass(frozen=True, eq=False)
class FleetModelRow:
    """One core model on the paper rotors.

    Attributes
    ----------
    model: core model.
    calibration: the full fleet calibration (with its leave-one-out).
    loo_mean_abs_error_pct, coverage_95: leave-one-rotor-out, posterior predictive.
    lsq_loo_mean_abs_error_pct: our joint least squares, leave-one-rotor-out, nominal reconstructions (NaN if not run).
    table6_mean_pct: the paper's Table 6 mean over the rotors studied.
    sigma_model: posterior mean of the relative model error.
    log_evidence: Laplace approximation of log p(data | model).
    pinned: per geometry nuisance, posterior sd / prior sd averaged over rotors.
    shifted: per geometry nuisance, posterior mean - prior mean in prior sds, averaged over rotors.
    baselines: the calibration's ``baselines`` (per method its leave-one-rotor-out scores).
    """

    model: str
    calibration: FleetCalibration
    loo_mean_abs_error_pct: float
    coverage_95: float
    lsq_loo_mean_abs_error_pct: float
    table6_mean_pct: float
    sigma_model: float
    log_evidence: float
    pinned: dict[str, float]
    shifted: dict[str, float]
    baselines: dict


@dataclass(frozen=True, eq=False)
class FleetPaperStudy:
    """Rows per core model, the rotors used, and per rotor its ceiling probabilities over the reconstruction's prior (empty if not run)."""

    rows: tuple[FleetModelRow, ...]
    rotors: tuple[str, ...]
    method: str
    ceiling: tuple[CeilingProbability, ...] = ()


def log_evidence(cal: FleetCalibration) -> float:
    """Laplace log evidence: log posterior at the mode + P/2 log 2 pi + 1/2 log det(covariance)."""
    return float(cal.population.get("log_posterior_at_mode", np.nan) + 0.5 * (cal.posterior.mode.size * np.log(2 * np.pi) + np.linalg.slogdet(cal.posterior.covariance)[1]))


def _mean_over_rotors(cal: FleetCalibration, key: str) -> dict[str, float]:
    values: dict[str, list[float]] = {}
    for r in cal.per_rotor.values():
        for name, g in r["geometry"].items():
            values.setdefault(name, []).append(g[key])
    return {k: float(np.mean(v)) for k, v in values.items()}


def _lsq_loo(model: str, names: Sequence[str], measured) -> float:
    models = [build_model(reconstruct(n), model) for n in names]
    res = calibrate(models, [measured[n] for n in names], "lsq")
    return float(np.mean([v[1] for v in res.leave_one_out.values()]))


def fleet_paper_study(
    models: Sequence[str] = PAPER_MODELS,
    *,
    rotors: Sequence[str] | None = None,
    method: str = "laplace",
    covariates: dict[str, Sequence[str]] | None = None,
    lsq: bool = True,
    sampler_steps: int = 3000,
    ceiling_draws: int = N_CEILING_DRAWS,
    executor=None,
    workers: int | None = None,
) -> FleetPaperStudy:
    """Run the fleet calibration of each core model on the paper rotors (default all nine); ``ceiling_draws`` prior draws per rotor (0: none)."""
    names = tuple(paper_rotor_names() if rotors is None else rotors)
    measured = load_modes(modes_table3_path())
    geometries = [paper_geometry(n) for n in names]
    rows = []
    for model in models:
        cal = calibrate_fleet(
            geometries, [measured[n] for n in names], model, covariates=(covariates or {}).get(model, ()),
            method=method, sampler_steps=sampler_steps, executor=executor, workers=workers,
        )  # fmt: skip
        t6 = float(np.mean([getattr(table6()[n], core_model(model).paper_error_column) for n in names]))
        rows.append(FleetModelRow(
            model=model, calibration=cal, loo_mean_abs_error_pct=cal.leave_one_out_summary["mean_abs_error_pct"],
            coverage_95=cal.leave_one_out_summary["coverage_95"],
            lsq_loo_mean_abs_error_pct=_lsq_loo(model, names, measured) if lsq else float("nan"),
            table6_mean_pct=t6, sigma_model=cal.population["sigma_model"]["mean"], log_evidence=log_evidence(cal),
            pinned=_mean_over_rotors(cal, "posterior_sd_ratio"), shifted=_mean_over_rotors(cal, "posterior_mean_sd_units"),
            baselines=cal.baselines,
        ))  # fmt: skip
    ceiling = paper_ceilings(names, draws=ceiling_draws, executor=executor, workers=workers) if ceiling_draws else ()
    return FleetPaperStudy(tuple(rows), names, method, ceiling)


def paper_ceilings(rotors: Sequence[str] | None = None, *, draws: int = N_CEILING_DRAWS, executor=None,
                   workers: int | None = None) -> tuple[CeilingProbability, ...]:  # fmt: skip
    """Per paper rotor (default all nine) its ceiling probability over the reconstruction's prior, ``draws`` draws each.

    ``python -c "from rotor_id.fleet.paper_study import *; print(ceiling_markdown(paper_ceilings()))"`` prints the table.
    """
    names = tuple(paper_rotor_names() if rotors is None else rotors)
    measured = load_modes(modes_table3_path())
    jobs = [(paper_geometry(n), measured[n], draws, None) for n in names]
    return tuple(map_cases(ceiling_case, jobs, executor=executor, workers=workers))


def fleet_summary_markdown(study: FleetPaperStudy) -> str:
    """Markdown: per model, fleet LOO error and coverage vs Table 6 and our lsq LOO; evidence; pinned geometry."""
    lines = [
        f"Fleet calibration ({study.method}), {len(study.rotors)} rotors, reconstruction's free choices as geometry nuisances; "
        "leave-one-rotor-out = each rotor predicted from the population calibrated on the others.",
        "",
        "| model | fleet LOO mean abs error % | fleet LOO 95 % coverage | lsq LOO % (nominal geometry) | paper Table 6 % (in-sample, own geometry) | sigma_model % | log evidence |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in study.rows:
        lines.append(
            f"| {r.model} | {r.loo_mean_abs_error_pct:.1f} | {r.coverage_95:.2f} | {r.lsq_loo_mean_abs_error_pct:.1f} | "
            f"{r.table6_mean_pct:.1f} | {r.sigma_model * 100:.1f} | {r.log_evidence:.1f} |"
        )
    best = max(study.rows, key=lambda r: r.log_evidence)
    lines += ["", f"Evidence prefers **{best.model}** (Laplace log evidence; differences under ~1 are not decisive).", ""]
    names = list(study.rows[0].pinned)
    lines += ["Geometry: posterior sd / prior sd (1 = not pinned by the data) and posterior mean shift in prior sds, mean over rotors.", "",
              "| geometry nuisance | " + " | ".join(f"{r.model}: sd ratio / shift" for r in study.rows) + " |", "|---|" + "---|" * len(study.rows)]  # fmt: skip
    for n in names:
        lines.append(f"| {n} | " + " | ".join(f"{r.pinned.get(n, float('nan')):.2f} / {r.shifted.get(n, float('nan')):+.2f}" for r in study.rows) + " |")
    lines += ["", baselines_markdown(study), ""]
    if study.ceiling:
        lines += [ceiling_markdown(study.ceiling), ""]
    lines += [what_the_rotors_tell(study)]
    return "\n".join(lines) + "\n"


_METHOD_LABELS = (("bare_shaft_mode_bias", "bare shaft + mode bias"), ("fixed_value_mode_bias", "fixed value + mode bias"),
                  ("lsq_shared_value", "lsq shared value"), ("hierarchical", "hierarchical"))  # fmt: skip


def _pair(v) -> str:
    return f"[{v[0]:.2f}, {v[1]:.2f}]"


def baselines_markdown(study: FleetPaperStudy) -> str:
    """Markdown: per core model the four methods' leave-one-rotor-out scores side by side."""
    b0 = study.rows[0].baselines
    lines = [
        "Baselines beside the hierarchical calibration, leave-one-rotor-out on the same folds and the same nominal geometry "
        f"(the reconstruction's stepped layout). Mean |error| of the predictive median; IS95: the 95 % interval score "
        f"(Gneiting & Raftery 2007: width + 2/0.05 x the miss), CRPS: continuous ranked probability score, both in per cent "
        f"of the measured frequency, smaller is better; coverages with 95 % intervals from a bootstrap over rotors; "
        f"the last column: the method's IS95 minus the hierarchical one's, its bootstrap 95 % interval. "
        f"Fixed value: {b0['fixed_value_source']}. Hierarchical prior: {b0['prior_source']}.",
        "",
        "| model | method | mean abs error % | IS95 % | CRPS % | coverage 50 | coverage 95 | 95 % band width % | IS95 minus hierarchical |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in study.rows:
        for key, label in _METHOD_LABELS:
            m = r.baselines["methods"][key]
            d = r.baselines["paired_vs_hierarchical"].get(key, {}).get("interval_score_95_pct")
            diff = "-" if d is None else f"{d['mean']:+.1f} [{d['bootstrap_95'][0]:+.1f}, {d['bootstrap_95'][1]:+.1f}]"
            lines.append(
                f"| {r.model} | {label} | {m['mean_abs_error_pct']:.2f} | {m['interval_score_95_pct']:.1f} | {m['crps_pct']:.2f} | "
                f"{m['coverage_50']:.2f} {_pair(m['coverage_50_bootstrap_95'])} | {m['coverage_95']:.2f} {_pair(m['coverage_95_bootstrap_95'])} | "
                f"{m['mean_band95_width_pct']:.1f} | {diff} |"
            )  # fmt: skip
    notes = b0.get("design_after_data", [])
    if notes:
        lines += ["", "Chosen after seeing these rotors' residuals, so not tested by them: " + "; ".join(notes) + "."]
    return "\n".join(lines)


def ceiling_markdown(ceiling: Sequence[CeilingProbability]) -> str:
    """Markdown: per rotor and mode, measured / nominal ceiling / probability above the ceiling (its Monte Carlo se) over the reconstruction's prior."""
    n = max(c.measured_hz.size for c in ceiling)
    d = ceiling[0].n_draws
    lines = [
        f"Physical ceiling (core bonded, as stiff as the shaft steel) over the reconstruction's prior ({d} draws per rotor, each rebuilt): "
        "per mode the measured frequency / the ceiling at the nominal choices (Hz) / P(measured above the ceiling) +- its Monte Carlo "
        "standard error (an upper bound), with the measurement's 1 % uncertainty; modes paired by order; valid draws in the last column.",
        "",
        "| rotor | " + " | ".join(f"mode {j + 1}" for j in range(n)) + " | valid draws |",
        "|---|" + "---|" * (n + 1),
    ]
    for c in ceiling:
        cells = [f"{f:.0f} / {x:.0f} / {p:.2f} +- {e:.2f}" for f, x, p, e in zip(c.measured_hz, c.nominal_ceiling_hz, c.p_above, c.p_above_se)]
        lines.append(f"| {c.rotor} | " + " | ".join(cells + ["-"] * (n - len(cells))) + f" | {c.n_valid}/{c.n_draws} |")
    above = [sum(c.nominal_above[j] for c in ceiling if c.measured_hz.size > j) for j in range(n)]
    likely = [sum(c.p_above[j] > 0.5 for c in ceiling if c.measured_hz.size > j) for j in range(n)]
    lines += ["", "Rotors above the nominal ceiling per mode: " + ", ".join(f"mode {j + 1} {a}" for j, a in enumerate(above))
              + f"; with P(above) > 0.5: " + ", ".join(f"mode {j + 1} {a}" for j, a in enumerate(likely)) + f" (of {len(ceiling)})."]  # fmt: skip
    return "\n".join(lines)


def what_the_rotors_tell(study: FleetPaperStudy) -> str:
    """A paragraph, from this run's numbers: what the nine reconstructed rotors can and cannot tell."""
    out = ["**What the reconstructed rotors can and cannot tell.** The geometries are reconstructions from Tables 1-2, "
           "not drawings: a fitted core value on them is a property of the reconstruction, not of the real rotor."]  # fmt: skip
    for r in study.rows:
        p = r.baselines["paired_vs_hierarchical"]
        m = r.baselines["methods"]
        h = m["hierarchical"]
        best = min(p, key=lambda k: m[k]["interval_score_95_pct"])
        lo, hi = p[best]["interval_score_95_pct"]["bootstrap_95"]
        verdict = ("better than" if hi < 0 else "worse than" if lo > 0 else "not distinguishable from")
        out.append(
            f"{r.model}: hierarchical {h['mean_abs_error_pct']:.1f} % mean |error|, IS95 {h['interval_score_95_pct']:.1f} %, "
            f"95 % bands {h['mean_band95_width_pct']:.0f} % wide on average; the best baseline by IS95, {best.replace('_', ' ')}, "
            f"{m[best]['mean_abs_error_pct']:.1f} % and {m[best]['interval_score_95_pct']:.1f} %: {verdict} the hierarchical "
            f"(paired IS95 difference {p[best]['interval_score_95_pct']['mean']:+.1f}, bootstrap 95 % [{lo:+.1f}, {hi:+.1f}])."
        )  # fmt: skip
    bare = study.rows[0].baselines["methods"]["bare_shaft_mode_bias"]
    beaten = [r.model for r in study.rows if r.baselines["paired_vs_hierarchical"]["bare_shaft_mode_bias"]["interval_score_95_pct"]["bootstrap_95"][0] > 0]
    out.append(f"A bare shaft with no core at all, plus the learned mode bias, predicts at {bare['mean_abs_error_pct']:.1f} % "
               f"(IS95 {bare['interval_score_95_pct']:.1f} %): "
               + (f"the hierarchical model beats it beyond the bootstrap spread with the {', '.join(beaten)} core model(s) only."
                  if beaten else "no core model beats it beyond the bootstrap spread, so these rotors' held-out frequencies "
                  "do not show that the core model matters.")
               + (" The mode bias carries most of the hierarchical model's gain over the least squares, and it was designed after "
                  "seeing these rotors." if len(study.rows[0].baselines.get("design_after_data", ())) > 1 else ""))  # fmt: skip
    return " ".join(out)


def reproduce_section(*, executor=None, workers: int | None = None) -> str:
    """The ``reproduce`` summary's fleet section: the three core models on the nine rotors (Laplace; minutes)."""
    return "## Fleet calibration (geometry as an unknown)\n\n" + fleet_summary_markdown(fleet_paper_study(executor=executor, workers=workers))
