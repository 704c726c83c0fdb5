"""The discrepancy diagnosis on the paper's nine rotors, and a joint study of shared extended models.

Numerics only (the notebook ``notebooks/discrepancy_study.ipynb`` tells the story).

* :func:`diagnose_paper_rotors` runs :func:`rotor_id.discrepancy.diagnose` on the
  nine rotors of Table 3 (``measurements/modes_table3.csv``) for each base model,
  on the nominal reconstruction and on the shaft-layout variants of
  :func:`~rotor_id.paper.reconstruction.layout_variants`. Table 3 gives no
  ``std_hz``, so every noise test uses the **default noise model, 1 % of each
  frequency** - a guess, not a measured uncertainty.
* :func:`cause_stability` says, per rotor and base model, which cause each
  reconstruction names and whether it is ``STABLE`` (the same on every
  variant) or ``FLIPS``. A cause that flips depends on geometry the paper does
  not publish and is not a finding.
* :func:`joint_extended_leave_one_out` asks whether a base model plus one
  extension, with **one shared value of each of the two parameters** for all
  rotors, predicts a held-out rotor better than the one-parameter joint fit
  (:func:`rotor_id.fit.calibrate`, ``lsq``) and the paper's Table 6.
"""

from __future__ import annotations

import dataclasses
import time
from collections import Counter
from concurrent.futures import Executor
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from ..discrepancy.diagnose import SPURIOUS, diagnose
from ..errors import RotorIdError
from ..fit.engine import minimise
from ..fit.batch import model_for
from ..fit.evaluation import ModalEvaluator, from_fit_variable, to_fit_variable
from ..fit.joint import calibrate, joint_problem
from ..fit.parameters import Parameters, parameters_for
from ..geometry import Rotor
from ..io import load_modes
from ..io.modes_csv import MeasuredModes
from ..models import build_model
from ..models.base import ModelOptions
from ..models.extensions import EXTENSIONS
from ..parallel import map_cases
from .reconstruction import Assumptions, layout_variants, reconstruct_all
from .tables import modes_table3_path, table6

__all__ = [
    "BASE_MODELS",
    "NOMINAL_VARIANT",
    "NOISE_MODEL_NOTE",
    "STABLE",
    "FLIPS",
    "diagnose_paper_rotors",
    "cause_stability",
    "named_causes",
    "JointLOO",
    "joint_extended_leave_one_out",
    "joint_lsq_leave_one_out",
    "table6_errors",
    "summary_section",
]

BASE_MODELS = ("equivalent", "unbranched", "branched")
NOMINAL_VARIANT = "two_step"
NOISE_MODEL_NOTE = ("Table 3 gives no standard deviations (std_hz empty): every noise test uses the default "
                    "noise model, 1 % of each frequency, which is a guess")
STABLE, FLIPS = "STABLE", "FLIPS"
_PAPER_COLUMN = {"equivalent": "model01_pct", "unbranched": "model02_pct", "branched": "model03_pct"}


# ====================================================================== diagnoses
def _cause_label(causes: Sequence[str]) -> str:
    """Canonical label: a pair is named in sorted order, so core_mass+shaft_modulus and its reverse are one cause."""
    return "+".join(sorted(causes)) if causes else "none"


def _diagnose_job(job: tuple) -> dict:
    variant, assumptions, rotor_name, model, measured, heldout = job
    rotor = next(r for r in reconstruct_all(assumptions) if r.name == rotor_name)
    t0 = time.perf_counter()
    d = diagnose(rotor, measured, model, heldout=heldout)
    seconds = time.perf_counter() - t0
    out = d.to_dict()
    return {
        "rotor": rotor_name,
        "base_model": model,
        "variant": variant,
        "verdict": d.verdict,
        "cause": _cause_label(d.causes),
        # the best refitted candidate, even when it fails the noise test (then the cause is "unexplained")
        "best_candidate": _cause_label(d.chosen.causes),
        "alternatives": list(d.alternatives),
        "estimates": out["estimates"],
        "best_candidate_estimates": out["chosen"]["estimates"],
        "base_p_value": out["base_p_value"],
        "chosen_p_value": out["chosen"]["p_value"],
        "base_chi2": float(d.base.chi2),
        "chosen_chi2": float(d.chosen.chi2),
        "error_before_pct": float(d.error_before_pct),
        "error_after_pct": float(d.error_after_pct),
        "best_candidate_error_pct": float(d.chosen.mean_abs_error_pct),
        "heldout_error_before_pct": out["heldout_error_before_pct"],
        "heldout_error_after_pct": out["heldout_error_after_pct"],
        "screening_order": list(d.screening_order),
        "noise_model": d.noise_model,
        "notes": list(d.notes),
        "seconds": seconds,
    }


def diagnose_paper_rotors(
    models: Sequence[str] = BASE_MODELS,
    variants: Sequence[str] | None = None,
    heldout: bool = False,
    *,
    band_models: Sequence[str] | None = None,
    rotors: Sequence[str] | None = None,
    measured: Mapping[str, MeasuredModes] | None = None,
    executor: Executor | None = None,
    workers: int | None = None,
    progress: bool = False,
) -> list[dict]:
    """One row per (rotor, base model, reconstruction variant): verdict, cause, estimates, errors.

    ``variants`` are names from :func:`layout_variants` (default: all four; ``"two_step"`` is the
    nominal reconstruction, the committed ``measurements/rotors`` files). Non-nominal variants are
    run only for ``band_models`` (default: every model). ``rotors`` restricts the rotors (default:
    the nine of Table 3); ``measured`` defaults to Table 3 (no std_hz: the 1 % default noise model).
    One diagnosis per task (:func:`rotor_id.parallel.map_cases`): on ``executor``, on a local pool of
    ``workers`` processes, or, with neither, in this process; ``progress`` shows a tqdm bar on stderr.
    Rows come in a fixed order, with the same numbers, whatever the executor (``seconds`` is wall time).
    """
    all_variants = layout_variants()
    variants = tuple(all_variants) if variants is None else tuple(variants)
    unknown = [v for v in variants if v not in all_variants]
    if unknown:
        raise ValueError(f"unknown variant(s) {unknown}; known: {list(all_variants)}")
    band = tuple(models) if band_models is None else tuple(band_models)
    data = dict(measured) if measured is not None else load_modes(modes_table3_path())
    names = [r.name for r in reconstruct_all(all_variants[NOMINAL_VARIANT])]
    names = [n for n in names if rotors is None or n in rotors]
    jobs = []
    for model in models:
        for variant in variants:
            if variant != NOMINAL_VARIANT and model not in band:
                continue
            for name in names:
                jobs.append((variant, all_variants[variant], name, model, data[name], heldout))
    return map_cases(_diagnose_job, jobs, executor=executor, workers=workers, progress=progress, desc="diagnose")


def cause_stability(rows: Sequence[Mapping], *, key: str = "cause") -> list[dict]:
    """Per (rotor, base model): the cause named on each reconstruction and whether it is STABLE or FLIPS.

    ``key`` chooses the column compared (``"cause"``, or ``"best_candidate"`` for the best refit even
    when it fails the noise test). With one reconstruction only, the status is ``"nominal only"``.
    """
    groups: dict[tuple[str, str], dict[str, str]] = {}
    for row in rows:
        groups.setdefault((row["rotor"], row["base_model"]), {})[row["variant"]] = row[key]
    out = []
    for (rotor, model), per_variant in groups.items():
        causes = set(per_variant.values())
        status = "nominal only" if len(per_variant) < 2 else (STABLE if len(causes) == 1 else FLIPS)
        out.append({
            "rotor": rotor,
            "base_model": model,
            "nominal": per_variant.get(NOMINAL_VARIANT),
            "per_variant": dict(per_variant),
            "status": status,
            "cause": next(iter(causes)) if status == STABLE else None,
        })
    return out


def named_causes(rows: Sequence[Mapping], base_model: str | None = None, *, key: str = "best_candidate") -> list[tuple[str, int]]:
    """Extensions named most often (one count per mechanism per row), spurious modes and 'none'/'unexplained' left out."""
    counts: Counter[str] = Counter()
    for row in rows:
        if base_model is not None and row["base_model"] != base_model:
            continue
        for c in row[key].split("+"):
            if c in EXTENSIONS:
                counts[c] += 1
    return counts.most_common()


# ====================================================================== joint extended study
@dataclass(frozen=True)
class JointLOO:
    """Leave one rotor out with shared values of (base parameter, extension parameter).

    ``per_rotor``: rotor -> mean |error| % of that rotor predicted with the values fitted on the others;
    ``values``: rotor -> the shared values (SI) fitted without it; ``fit_seconds``: wall time.
    """

    base_model: str
    extension: str | None
    parameters: tuple[str, ...]
    per_rotor: dict[str, float]
    values: dict[str, dict[str, float]]
    fit_seconds: float

    @property
    def mean_pct(self) -> float:
        return float(np.mean(list(self.per_rotor.values())))


def _fit_shared(models, data, params: Parameters, starts_ext: Sequence[float | None], n_grid: int) -> np.ndarray:
    """Shared fit variables of several rotors (the engine's stacked weighted least squares).

    Starts: the best point of a ``n_grid`` grid of the base variable at each extension start.
    """
    problem = joint_problem(models, data, params)
    lo, hi = problem.lower, problem.upper
    grid = np.linspace(lo[0], hi[0], n_grid)
    starts = []
    for e in starts_ext:
        tail = [] if e is None else [float(np.clip(e, lo[1], hi[1]))]
        costs = []
        for g in grid:
            try:
                costs.append(problem.chi2(np.array([g, *tail])))
            except RotorIdError:
                costs.append(np.inf)
        starts.append(np.array([grid[int(np.argmin(costs))], *tail]))
    if len(starts[0]) == 1:  # one shared variable: the engine searches the whole range itself
        starts = starts[:1]
    return minimise(problem, starts, basis="residual").best.u


def _extended_loo_case(job: tuple) -> tuple[dict[str, float], float]:
    """Rotor ``i`` held out: the shared values fitted on the others, and its mean |error| % with them."""
    rotors, data, i, base_model, options, varied, fixed, starts, n_grid = job
    models = [model_for(r, base_model, options) for r in rotors]
    train = [j for j in range(len(rotors)) if j != i]
    params = parameters_for(models[0])
    for p in params.values():
        p.vary = p.name in varied
    for name, v in (fixed or {}).items():
        params[name].set(value=v)
    u = _fit_shared([models[j] for j in train], [data[j] for j in train], params, starts, n_grid)
    ev = ModalEvaluator(models[i], len(data[i]), varied, fixed)
    lo_i, hi_i = ev.bounds()
    f = ev.frequencies(np.clip(u, lo_i, hi_i))
    f_meas = np.asarray(data[i].frequencies_hz, float)
    values = {n: from_fit_variable(s, x) for n, s, x in zip(varied, ev.specs, u)}
    return values, float(np.mean(np.abs(f - f_meas) / f_meas) * 100.0)


def joint_extended_leave_one_out(
    base_model: str,
    extension: str | None,
    rotors: Sequence[Rotor],
    measured: Mapping[str, MeasuredModes],
    *,
    options: ModelOptions | None = None,
    hold_extension_at: float | None = None,
    n_grid: int = 9,
    executor: Executor | None = None,
    workers: int | None = None,
    progress: bool = False,
) -> JointLOO:
    """For each rotor, fit the shared (base, extension) values on the others and predict it.

    The fit is the package's engine (:func:`rotor_id.fit.joint.joint_problem`, one frequency
    block per rotor, :func:`rotor_id.fit.engine.minimise`) over the fit variables of both
    parameters (log10 for log-scale ones); starts: the best point of a base-variable grid at
    the extension's neutral value and at its probe value. The shared
    extension value is kept within every rotor's bounds. ``extension=None`` or
    ``hold_extension_at`` (extension parameter fixed there) fits the base parameter only.
    One held-out rotor per task (:func:`rotor_id.parallel.map_cases`: ``executor``,
    ``workers``, ``progress`` as there); the same numbers for any executor.
    """
    t0 = time.perf_counter()
    exts = () if extension is None else (extension,)
    options = dataclasses.replace(options or ModelOptions(), extensions=exts)
    models = [model_for(r, base_model, options) for r in rotors]
    data = [measured[r.name] for r in rotors]
    names = models[0].parameter_names
    fixed = None
    if extension is not None and hold_extension_at is not None:
        varied, fixed = names[:1], {names[1]: float(hold_extension_at)}
        starts: list = [None]
    else:
        varied = names
        if extension is None:
            starts = [None]
        else:
            spec = models[0].parameters[1]
            probe = EXTENSIONS[extension].probe_values(rotors[0])[0] if not extension.startswith("end_mass") else None
            starts = [to_fit_variable(spec, spec.default)]
            if probe is not None:
                starts.append(to_fit_variable(spec, probe))
            else:  # end mass: a probe as a fraction of each rotor's mass means nothing shared; use a small share of the bound
                starts.append(0.25 * min(m.parameters[1].upper for m in models))
    rotors = list(rotors)
    jobs = [(rotors, data, i, base_model, options, varied, fixed, starts, n_grid) for i in range(len(rotors))]
    held = map_cases(_extended_loo_case, jobs, executor=executor, workers=workers, progress=progress,
                     desc=f"{base_model} + {extension or 'nothing'}")
    per_rotor = {r.name: err for r, (_, err) in zip(rotors, held)}
    values = {r.name: vals for r, (vals, _) in zip(rotors, held)}
    return JointLOO(base_model, extension, tuple(varied), per_rotor, values, time.perf_counter() - t0)


def joint_lsq_leave_one_out(base_model: str, rotors: Sequence[Rotor], measured: Mapping[str, MeasuredModes],
                            *, options: ModelOptions | None = None) -> dict[str, float]:
    """The one-parameter joint least-squares leave-one-out of :func:`rotor_id.fit.calibrate` (rotor -> mean |error| %)."""
    res = calibrate([build_model(r, base_model, options) for r in rotors], [measured[r.name] for r in rotors], "lsq")
    return {k: float(v[1]) for k, v in res.leave_one_out.items()}


def table6_errors(base_model: str) -> dict[str, float]:
    """The paper's Table 6 (parameter fixed at its Table 5 average), rotor -> mean |error| %."""
    return {k: float(getattr(v, _PAPER_COLUMN[base_model])) for k, v in table6().items()}


# ====================================================================== summary
def summary_section(rows: Sequence[Mapping], joint: Sequence[JointLOO] = (), lsq_loo: Mapping[str, Mapping[str, float]] | None = None) -> str:
    """Markdown section for the reproduce summary: verdicts, causes and their stability, joint leave-one-out."""
    L = ["## Discrepancy diagnosis (rotor_id.discrepancy)", "",
         f"{NOISE_MODEL_NOTE}. Cause per rotor and base model on the nominal reconstruction ({NOMINAL_VARIANT}); "
         "**STABLE**: the same cause on every shaft-layout reconstruction run; **FLIPS**: it changes, so it depends on "
         "geometry the paper does not publish and is not a finding. In brackets: the best refitted candidate when the "
         "cause is 'unexplained'.", ""]
    stab = {(s["rotor"], s["base_model"]): s for s in cause_stability(rows)}
    best = {(s["rotor"], s["base_model"]): s for s in cause_stability(rows, key="best_candidate")}
    models = [m for m in BASE_MODELS if any(r["base_model"] == m for r in rows)]
    rotors = list(dict.fromkeys(r["rotor"] for r in rows))
    nominal = {(r["rotor"], r["base_model"]): r for r in rows if r["variant"] == NOMINAL_VARIANT}
    L.append("| rotor | " + " | ".join(models) + " |")
    L.append("|---|" + "---|" * len(models))
    for rot in rotors:
        cells = []
        for m in models:
            row = nominal.get((rot, m))
            if row is None:
                cells.append("")
                continue
            c = row["cause"] + (f" [{row['best_candidate']}]" if row["cause"] == "unexplained" else "")
            s, b = stab[(rot, m)]["status"], best[(rot, m)]["status"]
            cells.append(f"{c}; {s}" + (f" (best candidate {b})" if row["cause"] == "unexplained" and s != "nominal only" else "")
                         + f"; {row['error_before_pct']:.1f} -> {row['best_candidate_error_pct']:.1f} %")
        L.append(f"| {rot} | " + " | ".join(cells) + " |")
    if joint:
        L += ["", "Leave one rotor out with shared values (mean over rotors of the held-out rotor's mean |error|, %):", ""]
        for j in joint:
            ref = (lsq_loo or {}).get(j.base_model)
            paper = float(np.mean(list(table6_errors(j.base_model).values())))
            L.append(f"- {j.base_model} + {j.extension or 'nothing'}: {j.mean_pct:.1f} %"
                     + (f" (one-parameter joint lsq {np.mean(list(ref.values())):.1f} %" if ref else " (")
                     + f"; paper's Table 6 {paper:.1f} %)")
    return "\n".join(L) + "\n"
