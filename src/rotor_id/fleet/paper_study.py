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
averaged over rotors: 1 = nothing learned).

:func:`fleet_summary_markdown` is what the ``reproduce`` summary can print.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..fit import calibrate
from ..io import load_modes
from ..models import build_model
from ..paper.reconstruction import reconstruct
from ..paper.tables import modes_table3_path, paper_rotor_names, table6
from .calibration import FleetCalibration, calibrate_fleet
from .geometry import paper_geometry

__all__ = ["FleetModelRow", "FleetPaperStudy", "fleet_paper_study", "fleet_summary_markdown", "reproduce_section", "log_evidence", "PAPER_MODELS"]

PAPER_MODELS = ("equivalent", "unbranched", "branched")
_TABLE6_COLUMN = {"equivalent": "model01_pct", "unbranched": "model02_pct", "branched": "model03_pct"}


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


@dataclass(frozen=True, eq=False)
class FleetPaperStudy:
    """Rows per core model, and the rotors used."""

    rows: tuple[FleetModelRow, ...]
    rotors: tuple[str, ...]
    method: str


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
    executor=None,
    workers: int | None = None,
) -> FleetPaperStudy:
    """Run the fleet calibration of each core model on the paper rotors (default all nine)."""
    names = tuple(paper_rotor_names() if rotors is None else rotors)
    measured = load_modes(modes_table3_path())
    geometries = [paper_geometry(n) for n in names]
    rows = []
    for model in models:
        cal = calibrate_fleet(
            geometries, [measured[n] for n in names], model, covariates=(covariates or {}).get(model, ()),
            method=method, sampler_steps=sampler_steps, executor=executor, workers=workers,
        )  # fmt: skip
        t6 = float(np.mean([getattr(table6()[n], _TABLE6_COLUMN[model]) for n in names]))
        rows.append(FleetModelRow(
            model=model, calibration=cal, loo_mean_abs_error_pct=cal.leave_one_out_summary["mean_abs_error_pct"],
            coverage_95=cal.leave_one_out_summary["coverage_95"],
            lsq_loo_mean_abs_error_pct=_lsq_loo(model, names, measured) if lsq else float("nan"),
            table6_mean_pct=t6, sigma_model=cal.population["sigma_model"]["mean"], log_evidence=log_evidence(cal),
            pinned=_mean_over_rotors(cal, "posterior_sd_ratio"), shifted=_mean_over_rotors(cal, "posterior_mean_sd_units"),
        ))  # fmt: skip
    return FleetPaperStudy(tuple(rows), names, method)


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
    return "\n".join(lines) + "\n"


def reproduce_section(*, executor=None, workers: int | None = None) -> str:
    """The ``reproduce`` summary's fleet section: the three core models on the nine rotors (Laplace; minutes)."""
    return "## Fleet calibration (geometry as an unknown)\n\n" + fleet_summary_markdown(fleet_paper_study(executor=executor, workers=workers))
