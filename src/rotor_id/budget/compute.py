"""One rotor's :class:`~rotor_id.budget.budget.ErrorBudget` at a model parameter point.

Cost: the models a budget solves (:class:`BudgetModels`: the refined mesh, one per model-form
swap, two per ``[uncertainty]`` path) are built once per model, then one eigen-solve each per
parameter point, plus one of the model itself.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..measured import MeasuredModes
from ..models.base import FEModel
from .budget import ErrorBudget
from .discretisation import discretisation_hz, refined
from .geometry import MovedModels, geometry_parts, moved_models
from .measurement import measurement_hz
from .model_form import model_form_note, model_form_parts, swapped_models
from .repeatability import checked_repeatability_pct, repeatability_hz
from .solves import paired_hz

__all__ = ["BudgetModels", "budget_models", "error_budget", "start_budget"]


@dataclass(frozen=True, eq=False)
class BudgetModels:
    """The models one rotor's budget solves besides ``model``: ``fine`` (the refined mesh),
    ``swapped`` (name, model) per model-form swap, ``moved`` per geometry path; ``None`` until built."""

    model: FEModel
    fine: FEModel | None = None
    swapped: tuple[tuple[str, FEModel], ...] | None = None
    moved: MovedModels | None = None


def budget_models(model: FEModel, *, with_geometry: bool = True, full: bool = True) -> BudgetModels:
    """Build the budget's models of ``model`` once (the geometry's, and the refined and swapped ones when ``full``)."""
    return BudgetModels(model, refined(model) if full else None, swapped_models(model) if full else None,
                        moved_models(model) if with_geometry else None)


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


def _geometry(models: BudgetModels, values, model_modes, notes: list[str]) -> tuple[tuple[str, ...], np.ndarray]:
    moved = models.moved if models.moved is not None else moved_models(models.model)
    if not moved:
        notes.append("the rotor file has no [uncertainty] table: the geometry part is zero")
    return geometry_parts(moved, values, model_modes)


def error_budget(model: FEModel, measured: MeasuredModes, values: Sequence[float], model_modes: Sequence[int], *,
                 repeatability_pct: float | None = None, models: BudgetModels | None = None) -> ErrorBudget:
    """Every part of the budget of ``measured`` against ``model`` at parameter ``values`` (SI, the
    model's full vector), the measured modes paired with the 0-based elastic ``model_modes``
    (``models``: :func:`budget_models` of ``model``, built once for several points)."""
    models = models if models is not None and models.fine is not None else budget_models(model)
    common, notes = _common(measured, repeatability_pct)
    values = tuple(float(v) for v in values)
    f_model = paired_hz(model, values, model_modes)
    swaps, by_swap = model_form_parts(models.swapped, values, model_modes, model_hz=f_model)
    paths, by_path = _geometry(models, values, model_modes, notes)
    notes.append(model_form_note(model, swaps))
    return ErrorBudget(**common, discretisation_hz=discretisation_hz(model, values, model_modes, model_hz=f_model,
                                                                     fine=models.fine),
                       model_form_hz=np.sqrt(np.sum(by_swap**2, axis=0)), geometry_hz=np.sqrt(np.sum(by_path**2, axis=0)),
                       model_form_swaps=swaps, model_form_by_swap=by_swap, geometry_paths=paths, geometry_by_path=by_path,
                       parameter_names=tuple(model.parameter_names), values=values, notes=tuple(notes))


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
