"""The error budget of measured frequencies (per mode, Hz) and shapes (per mode and station), in named parts.

Between ``modal`` and ``fit`` in the layers: it solves models (``models``, ``modal``) at a given
parameter point and never fits. :class:`ErrorBudget` (:mod:`.budget`) holds the parts; each part
has its own module (:mod:`.measurement`, :mod:`.repeatability`, :mod:`.discretisation`,
:mod:`.model_form`, :mod:`.geometry`); :func:`error_budget` (:mod:`.compute`) puts them
together. The shapes' budget, :class:`ShapeErrorBudget` (:mod:`.shape_budget`), has the same parts
per station (:mod:`.shape_parts`), made by :func:`error_budgets` from the same solves. The
estimators, their sources and what they cannot know: ``docs/error_budget.md``.
"""

from .._lazy import lazy_exports

#: Exports loaded on first use: ``rotor_id.budget.measurement`` (the fit's noise default) does
#: not import the models. Name -> its submodule.
_LAZY = {
    **dict.fromkeys(("PARTS", "ErrorBudget"), "budget"),
    **dict.fromkeys(("error_budget", "error_budgets", "start_budget", "budget_models", "BudgetModels"), "compute"),
    "ShapeErrorBudget": "shape_budget",
    **dict.fromkeys(("DEFAULT_REPEATABILITY_PCT", "DEFAULT_SHAPE_REPEATABILITY_PCT"), "repeatability"),
    "DEFAULT_RELATIVE_STD": "measurement",
}

__getattr__, __dir__ = lazy_exports(__name__, globals(), _LAZY)

__all__ = ["PARTS", "ErrorBudget", "ShapeErrorBudget", "error_budget", "error_budgets", "start_budget", "budget_models",
           "BudgetModels",
           "DEFAULT_REPEATABILITY_PCT", "DEFAULT_SHAPE_REPEATABILITY_PCT", "DEFAULT_RELATIVE_STD"]
