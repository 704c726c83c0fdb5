"""The paper's study, redone by optimisation: Tables 4, 5 and 6 and the error curves.

For every rotor and each of the three core models (``equivalent`` = Model 01,
``unbranched`` = Model 02, ``branched`` = Model 03) :func:`run_study`

* fits the parameter by weighted least squares (:func:`~rotor_id.fit.fit_rotor`);
* finds the minimum of the paper's criterion, the mean |relative error| over the
  modes, starting from the least-squares optimum (our Table 4 and 5 counterparts);
* computes the error curves of Figs. 7 to 9 on a grid, and checks that the
  optimiser's optimum is no worse than any grid point (a cross-check of the
  optimiser, which must sit at the curve's minimum);
* calibrates one shared value per model by the paper's rule (mean of the
  per-rotor optima), joint least squares and minimax, with leave-one-rotor-out
  predictions (Table 6), and evaluates the paper's own average values.

The numbers are numerics only; :mod:`rotor_id.paper.outputs` writes them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
import scipy.optimize

from ..fit.evaluation import ModalEvaluator, from_fit_variable, to_fit_variable
from ..fit.joint import JointResult, calibrate
from ..fit.noise import standard_uncertainty_hz
from ..fit.single import fit_rotor
from ..geometry import Rotor
from ..io.modes_csv import MeasuredModes
from ..models import build_model
from ..models.base import FEModel, ModelOptions
from .tables import table5

__all__ = [
    "PAPER_MODELS",
    "OBJECTIVES",
    "RotorFit",
    "ErrorCurve",
    "StudyResult",
    "run_study",
    "CURVE_POINTS",
    "OPTIMUM_CHECK_RTOL",
]

#: Our model name -> the paper's model number.
PAPER_MODELS = {"equivalent": "Model 01", "unbranched": "Model 02", "branched": "Model 03"}
OBJECTIVES = ("paper_rule", "lsq", "minimax")
#: Grid points of each error curve (in the fit variable: log10 for E_core and Kc).
CURVE_POINTS = 61
#: The least-squares optimum must not exceed the smallest grid cost by more than this (relative).
OPTIMUM_CHECK_RTOL = 1e-9


@dataclass(frozen=True)
class RotorFit:
    """One rotor, one model: our counterparts of a Table 4 and a Table 5 entry.

    ``value`` (SI) and ``ci95`` are the least-squares fit's; ``lsq_mae_pct`` is the
    paper's criterion there; ``min_mae_pct`` and ``value_at_min_mae`` are the
    minimum of the criterion itself (what the paper's Table 4 and 5 report).
    """

    rotor: str
    model: str
    parameter: str
    unit: str
    value: float
    ci95: tuple[float, float]
    at_bound: str | None
    lsq_mae_pct: float
    min_mae_pct: float
    value_at_min_mae: float
    errors_pct: tuple[float, ...]
    per_mode_values: tuple[tuple[float, ...], ...]
    evaluations: int
    converged: bool
    optimum_check_ok: bool | None
    n_modes: int


@dataclass(frozen=True)
class ErrorCurve:
    """|error| per mode along the parameter grid (Figs. 7 to 9), and the mean (the red line)."""

    rotor: str
    model: str
    parameter: str
    values: np.ndarray
    abs_errors_pct: np.ndarray  # (n_points, n_modes)
    chi2: np.ndarray  # (n_points,)

    @property
    def mean_abs_error_pct(self) -> np.ndarray:
        return self.abs_errors_pct.mean(axis=1)


@dataclass(frozen=True)
class StudyResult:
    """The whole study for one set of rotors (one reconstruction variant)."""

    variant: str
    rotors: tuple[str, ...]
    fits: tuple[RotorFit, ...]
    curves: tuple[ErrorCurve, ...]
    joint: dict[tuple[str, str], JointResult]
    paper_values: dict[str, dict[str, float]]  # model -> rotor -> mean |error| % at the paper's Table 5 average

    def fit(self, rotor: str, model: str) -> RotorFit:
        for f in self.fits:
            if f.rotor == rotor and f.model == model:
                return f
        raise KeyError((rotor, model))


def _paper_average(model: str) -> float:
    avg = table5()["Average"]
    return {"equivalent": avg.pt, "unbranched": avg.e_core_pa, "branched": avg.kc_n_per_m}[model]


def _curve(model: FEModel, measured: MeasuredModes, n_points: int) -> tuple[ErrorCurve, ModalEvaluator]:
    ev = ModalEvaluator(model, len(measured))
    lo, hi = ev.bounds()
    grid = np.linspace(lo[0], hi[0], n_points)
    f_meas = np.asarray(measured.frequencies_hz, float)
    sigma = standard_uncertainty_hz(f_meas, measured.std_hz)
    errs, chi2 = [], []
    for u in grid:
        f = ev.frequencies([u])
        errs.append(np.abs(f - f_meas) / f_meas * 100.0)
        chi2.append(float(np.sum(((f - f_meas) / sigma) ** 2)))
    spec = model.parameters[0]
    values = np.array([from_fit_variable(spec, u) for u in grid])
    return ErrorCurve(measured.rotor or model.rotor.name, model.name, spec.name, values, np.array(errs), np.array(chi2)), ev


def _min_mae(ev: ModalEvaluator, measured: MeasuredModes, u_start: float, grid_u: np.ndarray | None) -> tuple[float, float]:
    """Minimum of the mean |relative error| (%) near the best of the start and the grid minimum."""
    f_meas = np.asarray(measured.frequencies_hz, float)
    lo, hi = (b[0] for b in ev.bounds())

    def mae(u: float) -> float:
        return float(np.mean(np.abs(ev.frequencies([u]) - f_meas) / f_meas) * 100.0)

    candidates = [u_start] if grid_u is None else [u_start, *grid_u]
    u0 = min(candidates, key=mae)
    step = (hi - lo) / 60.0
    a, b = max(lo, u0 - step), min(hi, u0 + step)
    res = scipy.optimize.minimize_scalar(mae, bounds=(a, b), method="bounded", options={"xatol": 1e-9 * (hi - lo)})
    best = min((u0, mae(u0)), (float(res.x), float(res.fun)), key=lambda t: t[1])
    return best


def run_study(
    rotors: Sequence[Rotor],
    measured: dict[str, MeasuredModes],
    *,
    variant: str = "nominal",
    models: Sequence[str] = tuple(PAPER_MODELS),
    curve_points: int = CURVE_POINTS,
    leave_one_out: bool = True,
    options: ModelOptions | None = None,
) -> StudyResult:
    """Fit every rotor with every model, then calibrate one value per model across rotors."""
    fits: list[RotorFit] = []
    curves: list[ErrorCurve] = []
    joint: dict[tuple[str, str], JointResult] = {}
    paper_values: dict[str, dict[str, float]] = {}
    names = tuple(r.name for r in rotors)
    for model_name in models:
        built = [build_model(r, model_name, options) for r in rotors]
        data = [measured[r.name] for r in rotors]
        per_rotor_values = []
        for model, d in zip(built, data):
            res = fit_rotor(model, d)
            curve, ev = (None, ModalEvaluator(model, len(d)))
            grid_u = None
            check = None
            if curve_points:
                curve, ev = _curve(model, d, curve_points)
                curves.append(curve)
                spec = model.parameters[0]
                grid_u = np.array([to_fit_variable(spec, v) for v in curve.values])
                check = bool(res.chi2 <= curve.chi2.min() * (1.0 + OPTIMUM_CHECK_RTOL) + 1e-12)
            u_fit = to_fit_variable(model.parameters[0], res.value)
            u_min, mae_min = _min_mae(ev, d, u_fit, grid_u)
            fits.append(
                RotorFit(
                    rotor=model.rotor.name,
                    model=model_name,
                    parameter=res.parameter,
                    unit=res.units[0],
                    value=res.value,
                    ci95=(float(res.ci95[0, 0]), float(res.ci95[0, 1])),
                    at_bound=res.at_bound[0],
                    lsq_mae_pct=res.mean_abs_error_pct,
                    min_mae_pct=mae_min,
                    value_at_min_mae=from_fit_variable(model.parameters[0], u_min),
                    errors_pct=tuple(float(e) for e in res.errors_pct),
                    per_mode_values=res.per_mode_values,
                    evaluations=res.evaluations,
                    converged=res.converged,
                    optimum_check_ok=check,
                    n_modes=len(d),
                )
            )
            per_rotor_values.append(fits[-1].value_at_min_mae)
        for objective in OBJECTIVES:
            joint[(model_name, objective)] = calibrate(
                built, data, objective, leave_one_out=leave_one_out,
                per_rotor_values=per_rotor_values if objective == "paper_rule" else None,
            )
        avg = _paper_average(model_name)
        paper_values[model_name] = {}
        for model, d in zip(built, data):
            spec = model.parameters[0]
            v = min(max(avg, spec.lower), spec.upper)
            f = ModalEvaluator(model, len(d)).frequencies([to_fit_variable(spec, v)])
            paper_values[model_name][model.rotor.name] = float(np.mean(np.abs(f - d.frequencies_hz) / d.frequencies_hz) * 100.0)
    return StudyResult(variant, names, tuple(fits), tuple(curves), joint, paper_values)
