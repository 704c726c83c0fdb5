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

The numbers are numerics only; :mod:`rotor_id.paper.reproduce` writes them.
"""

from __future__ import annotations

from concurrent.futures import Executor
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import scipy.optimize

from ..core_models import core_model, paper_core_models
from ..fit.batch import calibrate_subset, calibration_jobs, calibration_results
from ..fit.evaluation import ModalEvaluator
from ..fit.joint_result import JointResult
from ..fit.noise import standard_uncertainty_hz
from ..fit.single import fit_rotor
from ..errors import InputError
from ..geometry import Rotor
from ..measured import MeasuredModes
from ..models.base import FEModel
from ..models.spec import PROCESS_MODELS, ModelSpec, as_model_spec
from ..parallel import executor_scope, map_cases
from .tables import table5

__all__ = [
    "PAPER_MODELS",
    "OBJECTIVES",
    "RotorFit",
    "ErrorCurve",
    "StudyResult",
    "StudySpec",
    "run_study",
    "run_studies",
    "CURVE_POINTS",
    "OPTIMUM_CHECK_RTOL",
]

#: Our model name -> the paper's model number.
#: The paper's three core models -> its label of each (their :class:`~rotor_id.core_models.CoreModel` records).
PAPER_MODELS = {m: core_model(m).paper_label for m in paper_core_models()}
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
    return getattr(table5()["Average"], core_model(model).paper_value_field)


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
    values = np.array([spec.from_internal(u) for u in grid])
    return ErrorCurve(measured.rotor or model.rotor.name, model.name, spec.name, values, np.array(errs), np.array(chi2)), ev


def _min_mae(ev: ModalEvaluator, measured: MeasuredModes, u_start: float, grid_u: np.ndarray | None,
             kinks_u: Sequence[tuple[int, float]] = ()) -> tuple[float, float]:
    """Minimum of the mean |relative error| (%) near the best of the start and the grid minimum.

    The search interval is a sixtieth of the range either side of the best candidate. The criterion
    has a kink where a mode's error changes sign: ``kinks_u`` are ``(mode index, u)`` of those points
    (the fit's per-mode values). The minimum lay at one on every paper rotor and model (scipy's
    bounded search ended within 1.3e-7 of one after 18 to 36 evaluations): the lowest kink inside the
    interval that is below the best candidate and whose exact one-sided slopes point away from it
    (down on the left, up on the right) is a local minimum there and is returned without the search;
    otherwise the bounded search runs.
    """
    f_meas = np.asarray(measured.frequencies_hz, float)
    lo, hi = (b[0] for b in ev.bounds())

    def mae(u: float) -> float:
        return float(np.mean(np.abs(ev.frequencies([u]) - f_meas) / f_meas) * 100.0)

    candidates = [u_start] if grid_u is None else [u_start, *grid_u]
    u0 = min(candidates, key=mae)
    step = (hi - lo) / 60.0
    a, b = max(lo, u0 - step), min(hi, u0 + step)
    inside = sorted(((mae(u), float(u), k) for k, u in kinks_u if a < u < b), key=lambda t: t[:2])
    if inside and inside[0][0] <= mae(u0) and _kink_is_minimum(ev, f_meas, inside[0][1], inside[0][2]):
        return inside[0][1], inside[0][0]
    res = scipy.optimize.minimize_scalar(mae, bounds=(a, b), method="bounded", options={"xatol": 1e-9 * (hi - lo)})
    best = min((u0, mae(u0)), (float(res.x), float(res.fun)), key=lambda t: t[1])
    return best


#: Other modes' relative errors smaller than this at a kink leave their sign, and so the test, unsure.
_KINK_SIGN_TOLERANCE = 1e-9


def _kink_is_minimum(ev: ModalEvaluator, f_meas: np.ndarray, u: float, mode: int) -> bool:
    """Whether the mean |relative error| has a local minimum at ``u``, where ``mode``'s error is zero.

    Its one-sided slopes there are ``(S -+ |g_mode|) / n`` with ``g_i`` the exact slope of mode i's
    relative error and ``S`` the sum of ``sign(e_i) g_i`` over the other modes: a minimum iff
    ``|S| < |g_mode|``.
    """
    e = (ev.frequencies([u]) - f_meas) / f_meas
    g = ev.jacobian([u])[:, 0] / f_meas
    others = np.arange(e.size) != mode
    if np.any(np.abs(e[others]) < _KINK_SIGN_TOLERANCE):
        return False
    return bool(abs(float(np.sum(np.sign(e[others]) * g[others]))) < abs(float(g[mode])))


def _rotor_case(rotor: Rotor, d: MeasuredModes, model_spec: ModelSpec, curve_points: int
                ) -> tuple[RotorFit, ErrorCurve | None]:
    """One rotor, one model: the least-squares fit, the error curve (``curve_points`` points; 0: none)
    and the minimum of the criterion (the model from the process's :data:`~rotor_id.models.spec.PROCESS_MODELS`)."""
    model_name = model_spec.name
    model = PROCESS_MODELS.get(model_spec, rotor)
    res = fit_rotor(model, d)
    curve, ev = (None, ModalEvaluator(model, len(d)))
    grid_u = None
    check = None
    if curve_points:
        curve, ev = _curve(model, d, curve_points)
        spec = model.parameters[0]
        grid_u = np.array([spec.to_internal(v) for v in curve.values])
        check = bool(res.chi2 <= curve.chi2.min() * (1.0 + OPTIMUM_CHECK_RTOL) + 1e-12)
    u_fit = model.parameters[0].to_internal(res.value)
    kinks = [(i, model.parameters[0].to_internal(v)) for i, values in enumerate(res.per_mode_values) for v in values]
    u_min, mae_min = _min_mae(ev, d, u_fit, grid_u, kinks)
    fit = RotorFit(
        rotor=model.rotor.name,
        model=model_name,
        parameter=res.parameter,
        unit=res.units[0],
        value=res.value,
        ci95=(float(res.ci95[0, 0]), float(res.ci95[0, 1])),
        at_bound=res.at_bound[0],
        lsq_mae_pct=res.mean_abs_error_pct,
        min_mae_pct=mae_min,
        value_at_min_mae=model.parameters[0].from_internal(u_min),
        errors_pct=tuple(float(e) for e in res.errors_pct),
        per_mode_values=res.per_mode_values,
        evaluations=res.evaluations,
        converged=res.converged,
        optimum_check_ok=check,
        n_modes=len(d),
    )
    return fit, curve


def _paper_values(model_spec: ModelSpec, rotors: Sequence[Rotor], measured: Sequence[MeasuredModes]) -> dict[str, float]:
    """Rotor -> mean |error| % at the paper's Table 5 average (clamped to each rotor's bounds)."""
    avg = _paper_average(model_spec.name)
    out = {}
    for rotor, d in zip(rotors, measured):
        model = PROCESS_MODELS.get(model_spec, rotor)
        spec = model.parameters[0]
        v = min(max(avg, spec.lower), spec.upper)
        f = ModalEvaluator(model, len(d)).frequencies([spec.to_internal(v)])
        out[model.rotor.name] = float(np.mean(np.abs(f - d.frequencies_hz) / d.frequencies_hz) * 100.0)
    return out


@dataclass(frozen=True)
class StudySpec:
    """One study of :func:`run_studies`: a set of rotors (one reconstruction variant) and its options."""

    variant: str
    rotors: tuple[Rotor, ...]
    curve_points: int = CURVE_POINTS
    leave_one_out: bool = True


def run_study(
    rotors: Sequence[Rotor],
    measured: dict[str, MeasuredModes],
    *,
    variant: str = "nominal",
    models: Sequence[ModelSpec | str] = tuple(PAPER_MODELS),
    curve_points: int = CURVE_POINTS,
    leave_one_out: bool = True,
    executor: Executor | None = None,
    workers: int | None = None,
    progress: bool = False,
) -> StudyResult:
    """Fit every rotor with every model, then calibrate one value per model across rotors.

    One task per model (the per-rotor fits and the joint calibrations, each objective and
    each rotor left out, as :func:`~rotor_id.fit.batch.calibrate_many`'s) through
    :func:`rotor_id.parallel.map_cases`: ``executor``, ``workers`` and ``progress`` as there;
    the result is the same, float for float, for any executor. ``models``:
    :class:`~rotor_id.models.spec.ModelSpec` s (or core model names for ``ModelSpec(name)``) with
    distinct names; results are keyed by the name.
    """
    spec = StudySpec(variant, tuple(rotors), curve_points, leave_one_out)
    return run_studies([spec], measured, models=models, executor=executor, workers=workers,
                       progress=progress)[variant]


def run_studies(
    specs: Sequence[StudySpec],
    measured: dict[str, MeasuredModes],
    *,
    models: Sequence[ModelSpec | str] = tuple(PAPER_MODELS),
    executor: Executor | None = None,
    workers: int | None = None,
    progress: bool = False,
) -> dict[str, StudyResult]:
    """:func:`run_study` of several studies at once: variant -> its :class:`StudyResult`, the same
    float for float as one :func:`run_study` each.

    One task per study and model (:class:`_ModelStudyJob`), the studies with the most rotors
    first: its per-rotor fits, its least-squares and minimax calibrations, then its paper-rule
    calibrations (the mean of its per-rotor optima). A task's computations share one process's
    models and solves and no other task's, so a pool computes nothing twice (before, with a
    task per fit and per calibration, both workers of a pool of 2 built most models and solved
    the leave-one-out calibrations' common points each: the README's main job took 39.8 s of
    CPU on a pool of 2 against 28.8 s in one process).
    """
    variants = [s.variant for s in specs]
    if len(set(variants)) != len(variants):
        raise ValueError(f"variant names must be distinct, got {variants}")
    model_specs = {m.name: m for m in (as_model_spec(m, argument="models") for m in models)}
    if len(model_specs) != len(models):
        raise InputError(f"models must have distinct names, got {[as_model_spec(m).name for m in models]}",
                         field="models")
    jobs = [_ModelStudyJob(s, tuple(measured[r.name] for r in s.rotors), model)
            for model in model_specs.values() for s in specs]
    # the slowest first (the most rotors, then the given order), so that the last task to finish is short
    jobs.sort(key=lambda j: -len(j.study.rotors))
    with executor_scope(executor, workers) as pool:
        done = map_cases(_model_study, jobs, executor=pool, progress=progress, desc="studies: one model of one study")
    by_key = {(j.study.variant, j.model.name): d for j, d in zip(jobs, done)}
    return {s.variant: _study_result(s, by_key, models=tuple(model_specs)) for s in specs}


@dataclass(frozen=True)
class _ModelStudyJob:
    """One task of :func:`run_studies`: every computation of one study (``study``, its rotors'
    ``measured`` modes) with one model. They run in one process, where they share its models
    (:data:`~rotor_id.models.spec.PROCESS_MODELS`) and its solves (the leave-one-out
    calibrations solve the same rotors at the same points); the tasks of other models and studies
    share nothing with them, so nothing is computed twice on a pool."""

    study: StudySpec
    measured: tuple[MeasuredModes, ...]
    model: ModelSpec


@dataclass(frozen=True)
class _ModelStudy:
    """What a :class:`_ModelStudyJob` computed: per rotor its fit and curve (``rotor_cases``, in the
    study's rotor order), every calibration by its key of :func:`~rotor_id.fit.batch.calibration_jobs`
    (``calibrations``) and the errors at the paper's Table 5 average (``paper_values``, rotor -> %)."""

    rotor_cases: tuple[tuple[RotorFit, ErrorCurve | None], ...]
    calibrations: dict
    paper_values: dict[str, float]


def _model_study(job: _ModelStudyJob) -> _ModelStudy:
    """The per-rotor fits and curves, the least-squares and minimax calibrations, then the paper-rule
    ones (the mean of the per-rotor optima) and the paper's own values, of one study and one model."""
    s, data = job.study, list(job.measured)
    cases = tuple(_rotor_case(r, d, job.model, s.curve_points) for r, d in zip(s.rotors, data))
    calibrations = {}
    values = [fit.value_at_min_mae for fit, _ in cases]
    for objective, per_rotor in (("minimax", None), ("lsq", None), ("paper_rule", values)):
        found, keys = calibration_jobs(s.rotors, data, job.model, (objective,), leave_one_out=s.leave_one_out,
                                       per_rotor_values=per_rotor)
        calibrations.update(zip(keys, (calibrate_subset(j) for j in found)))
    paper = _paper_values(job.model, s.rotors, job.measured)
    return _ModelStudy(cases, calibrations, paper)


def _study_result(spec: StudySpec, done: dict, *, models: Sequence[str]) -> StudyResult:
    """One study's result from its tasks' results ``done`` ((variant, model) -> :class:`_ModelStudy`)."""
    mine = [done[(spec.variant, m)] for m in models]
    per_rotor = [case for d in mine for case in d.rotor_cases]
    fits = tuple(f for f, _ in per_rotor)
    curves = tuple(c for _, c in per_rotor if c is not None)
    joint: dict[tuple[str, str], JointResult] = {}
    paper_values: dict[str, dict[str, float]] = {}
    for model_name, d in zip(models, mine):
        results = calibration_results(spec.rotors, OBJECTIVES, d.calibrations, leave_one_out=spec.leave_one_out)
        joint.update({(model_name, o): results[o] for o in OBJECTIVES})
        paper_values[model_name] = d.paper_values
    return StudyResult(spec.variant, tuple(r.name for r in spec.rotors), fits, curves, joint, paper_values)
