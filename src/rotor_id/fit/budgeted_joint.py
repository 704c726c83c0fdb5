"""A calibration across rotors whose sigma is each rotor's error budget (:mod:`rotor_id.budget`).

The same iteration as :mod:`rotor_id.fit.budgeted`: each rotor's start budget (measurement,
repeatability, geometry at the model default), the calibration, each rotor's full budget at the
shared value, a recalibration, until no rotor's mode total moves by more than
:data:`~rotor_id.fit.budgeted.BUDGET_RTOL` (at most
:data:`~rotor_id.fit.budgeted.MAX_BUDGET_REFITS` recalibrations). The leave-one-rotor-out
calibrations use the budgets at the shared value. The joint ``lsq`` interval is already scaled by
the residual (Student-t): it is the Birge-scaled one; the noise test under the budgets adds the
``lack_of_fit`` flag when the joint chi-square fails at 1 %.
"""

from __future__ import annotations

import dataclasses
import math
from concurrent.futures import Executor
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
import scipy.special  # chdtrc is scipy.stats.chi2.sf: scipy.stats costs about 1 s of a calibrate's start

from ..budget.budget import ErrorBudget
from ..budget.compute import BudgetModels, budget_models, error_budget, start_budget
from ..geometry import Rotor
from ..measured import MeasuredModes
from ..models.spec import ModelSpec, as_model_spec
from .batch import calibrate_many
from .budgeted import BUDGET_RTOL, MAX_BUDGET_REFITS, with_sigma
from .joint_result import JointResult
from .lack_of_fit import NOISE_TEST_LEVEL

__all__ = ["BudgetedCalibration", "calibrate_budgeted"]


@dataclass(frozen=True, eq=False)
class BudgetedCalibration:
    """A :class:`~rotor_id.fit.joint_result.JointResult` under the budgets: ``budgets`` per rotor (the sigma
    the final calibration used), the noise test's ``p_value`` (NaN without dof) and its ``result``
    with the ``lack_of_fit`` flag and sentence where it failed."""

    result: JointResult
    budgets: tuple[ErrorBudget, ...]
    p_value: float

    def to_dict(self) -> dict[str, Any]:
        r = self.result
        p = self.p_value if math.isfinite(self.p_value) else None
        return {**r.to_dict(), "noise_model": "budget",
                "error_budget": {name: b.to_dict() for name, b in zip(r.rotors, self.budgets)},
                "noise_test": {"chi2": r.chi2, "dof": r.dof, "p_value": p, "level": NOISE_TEST_LEVEL,
                               "failed": "lack_of_fit" in r.flags}}


def _budgets(models: list[BudgetModels], measured, value: float | None, repeatability_pct) -> list[ErrorBudget]:
    out = []
    for built, data in zip(models, measured):
        order, model = tuple(range(len(data))), built.model
        if value is None:
            out.append(start_budget(model, data, model.default_values(), order, repeatability_pct=repeatability_pct,
                                    models=built))
        else:
            out.append(error_budget(model, data, [value], order, repeatability_pct=repeatability_pct, models=built))
    return out


def _moved(new: list[ErrorBudget], used: list[ErrorBudget]) -> float:
    return max(float(np.max(np.abs(a.total_hz - b.total_hz) / b.total_hz)) for a, b in zip(new, used))


def calibrate_budgeted(rotors: Sequence[Rotor], measured: Sequence[MeasuredModes], model: ModelSpec | str,
                       objective: str = "lsq", *, repeatability_pct: float | None = None,
                       leave_one_out: bool = True, executor: Executor | None = None, workers: int | None = None,
                       progress: bool = False) -> BudgetedCalibration:
    """:func:`~rotor_id.fit.batch.calibrate_many` of one ``objective`` with each rotor's budget total as sigma
    (``model``: a :class:`~rotor_id.models.spec.ModelSpec`, or a core model's name for ``ModelSpec(name)``)."""
    spec = as_model_spec(model)
    models = [budget_models(spec.build(r)) for r in rotors]

    def run(budgets: list[ErrorBudget]) -> JointResult:
        data = [with_sigma(m, b.total_hz) for m, b in zip(measured, budgets)]
        return calibrate_many(rotors, data, spec, (objective,), leave_one_out=leave_one_out,
                              executor=executor, workers=workers, progress=progress)[objective]

    used = _budgets(models, measured, None, repeatability_pct)
    result = run(used)
    moved = math.inf
    for k in range(MAX_BUDGET_REFITS + 1):
        new = _budgets(models, measured, result.value, repeatability_pct)
        moved = _moved(new, used)
        if moved <= BUDGET_RTOL or k == MAX_BUDGET_REFITS:
            break
        used = new
        result = run(used)
    warnings = list(result.warnings)
    if moved > BUDGET_RTOL:
        warnings.append(f"the error budgets still moved by {moved:.1%} (> {BUDGET_RTOL:.0%}) after "
                        f"{MAX_BUDGET_REFITS} recalibrations")
    p = float(scipy.special.chdtrc(result.dof, result.chi2)) if result.dof > 0 and math.isfinite(result.chi2) else math.nan
    flags = list(result.flags)
    if math.isfinite(p) and p < NOISE_TEST_LEVEL:
        flags.append("lack_of_fit")
        warnings.append(f"lack of fit: chi-square {result.chi2:.4g} on {result.dof} dof under the error budgets "
                        f"(p = {p:.2g} < {NOISE_TEST_LEVEL:g}): one shared value does not explain the rotors within "
                        "their budgets; the interval quoted is already scaled by the residual (Birge)")
    from .result import FLAGS

    result = dataclasses.replace(result, flags=tuple(f for f in FLAGS if f in flags),
                                 warnings=tuple(dict.fromkeys(warnings)))
    return BudgetedCalibration(result, tuple(used), p)
