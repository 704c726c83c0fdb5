"""Fits whose sigma is the error budget (:mod:`rotor_id.budget`): the package's default noise model.

``noise_model="budget"``: each measured frequency's sigma is the budget's total (measurement,
repeatability, discretisation, model form, geometry, root-sum-square). Discretisation and model
form depend on the fitted point, so the fit iterates:

1. fit with the start budget (measurement, repeatability, geometry at the start values);
2. the full budget at that fit's optimum; refit with its total as sigma;
3. the budget at the refit: when no mode's total moved by more than :data:`BUDGET_RTOL` (1 %)
   from the sigma that refit used, stop; else refit with it, at most :data:`MAX_BUDGET_REFITS`
   refits (a warning if the totals still move).

**With measured shapes** whose every used mode has ``amplitude_std``, the shapes' noise is the
shapes' budget (:class:`~rotor_id.budget.ShapeErrorBudget`: the same parts, from the same solves)
as a covariance per mode over its stations (:meth:`~rotor_id.budget.ShapeErrorBudget.as_noise`:
measurement and repeatability independent per station, each model term a signed rank-one term; the
residual whitened by its Cholesky factor, :mod:`rotor_id.modal.shapes.covariance`): the start one
(measurement and repeatability), then the full one at each fitted point, with the pairing and the
scaling of that fit's residual; the iteration stops when neither budget's per-station total
(``sqrt(diag C)``) moved by more than :data:`BUDGET_RTOL`. Shapes without ``amplitude_std`` keep the
estimate of :mod:`rotor_id.modal.shapes.sigma` (a note says so); a ``shape_sigma`` passed in is
used as given.

The result carries the budget(s) its sigma came from, the noise test and the ``lack_of_fit`` flag
(:mod:`rotor_id.fit.lack_of_fit`). ``noise_model="measured"``: the file's ``std_hz`` (the 1 %
default where empty), exactly the fit of :func:`rotor_id.fit.single.fit_rotor`.
"""

from __future__ import annotations

import dataclasses
from typing import Mapping, Sequence

import numpy as np

from ..budget.budget import ErrorBudget
from ..budget.compute import BudgetModels, budget_models as build_budget_models, checked_shape_pct, error_budgets, start_budget
from ..budget.shape_budget import ShapeErrorBudget
from ..budget.shape_parts import start_shape_budget
from ..errors import InputError
from ..measured import MeasuredModes, MeasuredShapes
from ..modal.shapes import given_sigma, shape_pairing_map
from ..models.base import FEModel
from . import single
from .lack_of_fit import with_noise_test
from .options import NOISE_MODELS, FitOptions
from .parameters import Parameters
from .result import FitResult

__all__ = ["NOISE_MODELS", "BUDGET_RTOL", "MAX_BUDGET_REFITS", "fit_rotor", "fit_with", "with_sigma",
           "check_noise_model", "start_values"]

#: The iteration stops when no mode's budget total moves by more than this fraction.
BUDGET_RTOL = 0.01
#: Refits at most after the first fit.
MAX_BUDGET_REFITS = 3


def check_noise_model(noise_model: str) -> str:
    if noise_model not in NOISE_MODELS:
        raise InputError(f"noise_model must be one of {NOISE_MODELS}, got {noise_model!r}", field="noise_model")
    return noise_model


def with_sigma(measured: MeasuredModes, sigma_hz: np.ndarray) -> MeasuredModes:
    """``measured`` with ``std_hz`` replaced by ``sigma_hz`` (Hz, per mode): every sigma stated."""
    return dataclasses.replace(measured, std_hz=np.asarray(sigma_hz, float).copy())


def start_values(model: FEModel, params: Parameters | None) -> tuple[float, ...]:
    """The model's full parameter vector a fit starts from (SI units): ``params``' values, else the defaults."""
    start = dict(zip(model.parameter_names, (float(v) for v in model.default_values())))
    if params is not None:
        start.update({n: float(params[n].value) for n in params.names if n in start})
    return tuple(start[n] for n in model.parameter_names)


def _moved(budget: ErrorBudget, sigma_hz: np.ndarray) -> float:
    return float(np.max(np.abs(budget.total_hz - sigma_hz) / sigma_hz))


def fit_rotor(
    model: FEModel,
    measured: MeasuredModes,
    shapes: MeasuredShapes | None = None,
    *,
    noise_model: str = "budget",
    repeatability_pct: float | None = None,
    params: Parameters | None = None,
    solver: str = "scipy",
    per_mode: bool = True,
    model_modes: Sequence[int] | None = None,
    max_iterations: int | None = None,
    shape_sigma: Mapping[int, np.ndarray] | None = None,
    tolerance: float | None = None,
    shape_repeatability_pct: float | None = None,
    budget_models: BudgetModels | None = None,
) -> FitResult:
    """:func:`rotor_id.fit.single.fit_rotor` (every other argument as there) with the noise model:
    ``"budget"`` (default; ``repeatability_pct`` the budget's floor, default
    :data:`rotor_id.budget.DEFAULT_REPEATABILITY_PCT`; ``shape_repeatability_pct`` the shapes'
    floor, default :data:`rotor_id.budget.DEFAULT_SHAPE_REPEATABILITY_PCT`) or ``"measured"`` (the
    file's ``std_hz`` and ``amplitude_std``). The settings are checked as one
    :class:`~rotor_id.fit.options.FitOptions` (:func:`fit_with`). ``budget_models``: the budget's
    models of ``model`` (:func:`rotor_id.budget.compute.budget_models`: the refined mesh, the
    model-form swaps, the geometry's moved models), built once by the caller for many fits of the
    same model (a Monte-Carlo study); by default each budgeted fit builds its own."""
    options = FitOptions(solver=solver, per_mode=per_mode, max_iterations=max_iterations, tolerance=tolerance,
                         noise_model=noise_model, repeatability_pct=repeatability_pct,
                         shape_repeatability_pct=shape_repeatability_pct)
    return fit_with(model, measured, shapes, options, params=params, model_modes=model_modes, shape_sigma=shape_sigma,
                    budget_models=budget_models)


def fit_with(model: FEModel, measured: MeasuredModes, shapes: MeasuredShapes | None, options: FitOptions, *,
             params: Parameters | None = None, model_modes: Sequence[int] | None = None,
             shape_sigma: Mapping[int, np.ndarray] | None = None,
             budget_models: BudgetModels | None = None) -> FitResult:
    """:func:`fit_rotor` with its settings as one :class:`~rotor_id.fit.options.FitOptions`."""
    if not isinstance(options, FitOptions):
        raise InputError(f"options must be FitOptions (rotor_id.fit.FitOptions), got {type(options).__name__}",
                         field="options")
    _check_budget_models(budget_models, model, options)
    stated = dataclasses.replace(options, noise_model="measured", repeatability_pct=None, shape_repeatability_pct=None)

    def fit(data: MeasuredModes, with_per_mode: bool = options.per_mode,
            shape_budget: ShapeErrorBudget | None = None) -> FitResult:
        return single.fit_with(model, data, shapes, dataclasses.replace(stated, per_mode=with_per_mode), params=params,
                               model_modes=model_modes,
                               shape_sigma=shape_budget.as_noise() if shape_budget is not None else shape_sigma)

    if options.noise_model == "measured":
        return fit(measured)
    if not isinstance(model, FEModel) or not isinstance(measured, MeasuredModes) or len(measured) == 0:
        return fit(measured)  # fit_rotor's own checks name the problem
    repeatability_pct = options.repeatability_pct
    shape_labels, shape_note = _budgeted_shapes(measured, shapes, shape_sigma)
    shape_pct = checked_shape_pct(options.shape_repeatability_pct)
    order = tuple(model_modes) if model_modes is not None else tuple(range(len(measured)))
    used = start_budget(model, measured, start_values(model, params), order, repeatability_pct=repeatability_pct)
    used_shapes = start_shape_budget(shapes, shape_labels, shape_pct) if shape_labels else None
    result = fit(with_sigma(measured, used.total_hz), False, used_shapes)  # refitted as a rule: no per-mode values yet
    # after the first fit has checked the arguments; built once for every budget of this fit (or given)
    models = budget_models if budget_models is not None else build_budget_models(model)

    def budgets_at(fitted: FitResult) -> tuple[ErrorBudget, ShapeErrorBudget | None, float]:
        pairing = shape_pairing_map(measured, shapes, fitted.pairing) if used_shapes is not None else None
        budget, shape_budget = error_budgets(
            model, measured, fitted.all_values, fitted.pairing.model_modes, repeatability_pct=repeatability_pct,
            models=models, shapes=shapes if pairing else None, shape_pairing=pairing,
            shape_scale_sigma=used_shapes.as_noise() if used_shapes is not None else None,
            shape_repeatability_pct=shape_pct)
        moved = _moved(budget, used.total_hz)
        if shape_budget is not None:
            moved = max(moved, shape_budget.moved_from(used_shapes.as_noise()))
        return budget, shape_budget, moved

    refits = 0
    for _ in range(MAX_BUDGET_REFITS):
        budget, shape_budget, moved = budgets_at(result)
        if moved <= BUDGET_RTOL:
            break
        used, used_shapes = budget, shape_budget
        result = fit(with_sigma(measured, used.total_hz), shape_budget=used_shapes)
        refits += 1
    else:
        budget, shape_budget, moved = budgets_at(result)
    if refits == 0 and options.per_mode:  # the start budget held: the same fit again, with its per-mode values
        result = fit(with_sigma(measured, used.total_hz), shape_budget=used_shapes)
    if moved > BUDGET_RTOL:
        result = dataclasses.replace(result, warnings=result.warnings + (
            f"the error budget still moved by {moved:.1%} (> {BUDGET_RTOL:.0%}) after {MAX_BUDGET_REFITS} refits: "
            "the fitted point and the budget are not yet consistent",))
    if shape_note:
        result = dataclasses.replace(result, notes=result.notes + (shape_note,))
    return with_noise_test(result, used, used_shapes)


def _check_budget_models(given: BudgetModels | None, model: FEModel, options: FitOptions) -> None:
    """Refuse ``budget_models`` that are not the full budget models of this very ``model``."""
    if given is None:
        return
    if options.noise_model == "measured":
        raise InputError("budget_models are the error budget's models; noise_model='measured' uses none",
                         field="budget_models")
    if not isinstance(given, BudgetModels) or given.model is not model or given.fine is None or given.swapped is None:
        raise InputError("budget_models must be rotor_id.budget.compute.budget_models(model) of the model fitted "
                         f"(full, with its refined and swapped models), got {type(given).__name__}",
                         field="budget_models")


def _budgeted_shapes(measured: MeasuredModes, shapes: MeasuredShapes | None,
                     shape_sigma: Mapping[int, np.ndarray] | None) -> tuple[tuple[int, ...], str | None]:
    """The measured modes whose shapes get the shapes' budget (every one with a shape, when each has
    ``amplitude_std`` and no ``shape_sigma`` is given), and a note when shapes are left out of it."""
    if shapes is None or not isinstance(shapes, MeasuredShapes) or shape_sigma is not None:
        return (), None
    labels = tuple(int(lab) for lab in measured.labels if lab in shapes.labels)
    if not labels:
        return (), None
    if given_sigma(shapes, labels) is None:
        return (), ("the shapes' error budget needs amplitude_std for every measured mode's shape: without it the "
                    "shapes' sigma is the pooled estimate at the frequency-only fit (which absorbs the model's own "
                    "error in the shapes), as under noise_model='measured'")
    return labels, None
