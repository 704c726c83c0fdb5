"""One rotor's :class:`~rotor_id.budget.budget.ErrorBudget` at a model parameter point.

Cost: the models a budget solves (:class:`BudgetModels`: the refined mesh, one per model-form
swap, two per ``[uncertainty]`` path) are built once per model, then one eigen-solve each per
parameter point, plus one of the model itself. With measured shapes, :func:`error_budgets` makes
the shapes' budget (:mod:`.shape_parts`) from the same solves (:class:`~.solves.PointSolves`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from ..measured import MeasuredModes, MeasuredShapes
from ..models.base import FEModel
from ..models.spec import ModelCache
from .budget import ErrorBudget
from .discretisation import discretisation_hz, refined
from .geometry import MovedModels, geometry_parts, moved_models
from .measurement import measurement_hz
from .model_form import model_form_note, model_form_parts, swapped_models
from .repeatability import DEFAULT_SHAPE_REPEATABILITY_PCT, checked_repeatability_pct, repeatability_hz
from .shape_budget import ShapeErrorBudget
from .shape_parts import shape_error_budget
from .solves import PointSolves, paired_hz

__all__ = ["BudgetModels", "budget_models", "error_budget", "error_budgets", "start_budget", "checked_shape_pct"]


@dataclass(frozen=True, eq=False)
class BudgetModels:
    """The models one rotor's budget solves besides ``model``: ``fine`` (the refined mesh),
    ``swapped`` (name, model) per model-form swap, ``moved`` per geometry path; ``None`` until built."""

    model: FEModel
    fine: FEModel | None = None
    swapped: tuple[tuple[str, FEModel], ...] | None = None
    moved: MovedModels | None = None


def budget_models(model: FEModel, *, with_geometry: bool = True, full: bool = True,
                  cache: ModelCache | None = None) -> BudgetModels:
    """Build the budget's models of ``model`` once (the geometry's, and the refined and swapped ones when
    ``full``); with ``cache`` (a :class:`~rotor_id.models.spec.ModelCache`, e.g. a diagnosis's) each is
    taken from it, so the diagnoses of one rotor in a process build them once."""
    return BudgetModels(model, refined(model, cache=cache) if full else None,
                        swapped_models(model, cache=cache) if full else None,
                        moved_models(model, cache=cache) if with_geometry else None)


def _common(measured: MeasuredModes, repeatability_pct: float | None) -> tuple[dict, list[str]]:
    f = np.asarray(measured.frequencies_hz, float)
    meas, defaulted = measurement_hz(f, measured.std_hz)
    pct = checked_repeatability_pct(repeatability_pct)
    notes = []
    if np.any(defaulted):
        notes.append(f"std_hz not given for mode(s) {', '.join(str(l) for l, d in zip(measured.labels, defaulted) if d)}: "
                     "the measurement part is the 1 % default, which already covers test-to-test scatter "
                     "(the repeatability is then counted twice)")
    return dict(mode_labels=tuple(int(v) for v in measured.labels), measured_hz=f, measurement_hz=meas,
                repeatability_hz=repeatability_hz(f, pct), measurement_defaulted=tuple(bool(d) for d in defaulted),
                repeatability_pct=pct), notes


def _geometry(models: BudgetModels, values, model_modes, notes: list[str],
              solves: PointSolves | None = None) -> tuple[tuple[str, ...], np.ndarray]:
    moved = models.moved if models.moved is not None else moved_models(models.model)
    if not moved:
        notes.append("the rotor file has no [uncertainty] table: the geometry part is zero")
    return geometry_parts(moved, values, model_modes, solves=solves)


def checked_shape_pct(value: float | None) -> float:
    """The shapes' repeatability floor (% of each mode's largest |amplitude|), or its default for ``None``."""
    return checked_repeatability_pct(value, default=DEFAULT_SHAPE_REPEATABILITY_PCT, field="shape_repeatability_pct")


def error_budget(model: FEModel, measured: MeasuredModes, values: Sequence[float], model_modes: Sequence[int], *,
                 repeatability_pct: float | None = None, models: BudgetModels | None = None) -> ErrorBudget:
    """Every part of the budget of ``measured`` against ``model`` at parameter ``values`` (SI, the
    model's full vector), the measured modes paired with the 0-based elastic ``model_modes``
    (``models``: :func:`budget_models` of ``model``, built once for several points)."""
    return error_budgets(model, measured, values, model_modes, repeatability_pct=repeatability_pct, models=models)[0]


def error_budgets(model: FEModel, measured: MeasuredModes, values: Sequence[float], model_modes: Sequence[int], *,
                  repeatability_pct: float | None = None, models: BudgetModels | None = None,
                  shapes: MeasuredShapes | None = None, shape_pairing: Mapping[int, int] | None = None,
                  shape_scale_sigma: Mapping[int, np.ndarray] | None = None,
                  shape_repeatability_pct: float | None = None) -> tuple[ErrorBudget, ShapeErrorBudget | None]:
    """:func:`error_budget` and, with ``shapes``, the shapes' budget at the same point from the same
    solves (:func:`~rotor_id.budget.shape_parts.shape_error_budget`: ``shape_pairing`` label -> 0-based
    model mode of each measured mode with a shape, every one with ``amplitude_std``;
    ``shape_scale_sigma`` the shapes' sigma the residual is scaled with, default their
    ``amplitude_std``; ``shape_repeatability_pct`` default
    :data:`~rotor_id.budget.repeatability.DEFAULT_SHAPE_REPEATABILITY_PCT`)."""
    models = models if models is not None and models.fine is not None else budget_models(model)
    common, notes = _common(measured, repeatability_pct)
    values = tuple(float(v) for v in values)
    paired = [int(k) for k in model_modes] + ([int(k) for k in shape_pairing.values()] if shape_pairing else [])
    solves = PointSolves(values, max(paired) + 1)
    f_model = paired_hz(model, values, model_modes, solves=solves)
    swaps, by_swap = model_form_parts(models.swapped, values, model_modes, model_hz=f_model, solves=solves)
    paths, by_path = _geometry(models, values, model_modes, notes, solves)
    notes.append(model_form_note(model, swaps))
    budget = ErrorBudget(**common, discretisation_hz=discretisation_hz(model, values, model_modes, model_hz=f_model,
                                                                       fine=models.fine, solves=solves),
                         model_form_hz=np.sqrt(np.sum(by_swap**2, axis=0)),
                         geometry_hz=np.sqrt(np.sum(by_path**2, axis=0)), model_form_swaps=swaps,
                         model_form_by_swap=by_swap, geometry_paths=paths, geometry_by_path=by_path,
                         parameter_names=tuple(model.parameter_names), values=values, notes=tuple(notes))
    if shapes is None or not shape_pairing:
        return budget, None
    scale = shape_scale_sigma if shape_scale_sigma is not None else {
        lab: shapes.std_for_mode(lab) for lab in shape_pairing}
    moved = models.moved if models.moved is not None else moved_models(model)
    return budget, shape_error_budget(model, models.fine, models.swapped, moved, shapes, shape_pairing, solves,
                                      scale_sigma=scale, repeatability_pct=checked_shape_pct(shape_repeatability_pct))


def start_budget(model: FEModel, measured: MeasuredModes, values: Sequence[float], model_modes: Sequence[int], *,
                 repeatability_pct: float | None = None, models: BudgetModels | None = None) -> ErrorBudget:
    """The budget a fit starts from: measurement, repeatability and geometry at the start ``values``;
    discretisation and model form (which depend on the fitted point) zero."""
    common, notes = _common(measured, repeatability_pct)
    values = tuple(float(v) for v in values)
    paths, by_path = _geometry(models if models is not None else BudgetModels(model), values, model_modes, notes)
    zero = np.zeros(len(common["mode_labels"]))
    notes.append("start budget: discretisation and model form not yet evaluated (zero)")
    return ErrorBudget(**common, discretisation_hz=zero, model_form_hz=zero, geometry_hz=np.sqrt(np.sum(by_path**2, axis=0)),
                       geometry_paths=paths, geometry_by_path=by_path, parameter_names=tuple(model.parameter_names),
                       values=values, notes=tuple(notes))
