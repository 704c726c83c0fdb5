"""Fitting core-model parameters: per rotor and jointly across rotors.

``fit_rotor`` (:mod:`.budgeted`) fits with the error budget as sigma by default
(``noise_model="budget"``; ``"measured"``: the file's ``std_hz``, :func:`.single.fit_rotor`);
``calibrate_budgeted`` is the calibration across rotors under the budgets, ``calibrate`` the one
on the stated sigma.
"""

from .._lazy import lazy_exports

#: Exports loaded on first use (module ``__getattr__``): importing one submodule, e.g.
#: ``rotor_id.fit.noise`` for the fleet's predictions, does not import the whole fit stack
#: (SciPy's statistics and optimisers, cvxpy). Name -> its submodule.
_LAZY = {
    **dict.fromkeys(("ModalEvaluator",), "evaluation"),
    **dict.fromkeys(("DEFAULT_RELATIVE_STD", "standard_uncertainty_hz"), "noise"),
    # the pairing lives with the other shape comparisons, in rotor_id.modal.shapes (".modal.shapes": from rotor_id)
    **dict.fromkeys(("MAC_MARGIN", "MAC_MIN", "Pairing", "mac_matrix", "pair_by_mac", "pair_by_order"), ".modal.shapes"),
    **dict.fromkeys(("FitResult", "LocalMinimum"), "result"),
    **dict.fromkeys(("Parameter", "Parameters", "parameters_for"), "parameters"),
    **dict.fromkeys(("FrequencyBlock", "ResidualBlock"), "blocks"),
    **dict.fromkeys(("FitProblem", "minimise", "summarise"), "engine"),
    **dict.fromkeys(("JointResult",), "joint_result"),
    **dict.fromkeys(("calibrate",), "joint"),
    **dict.fromkeys(("fit_rotor", "NOISE_MODELS"), "budgeted"),
    **dict.fromkeys(("FitOptions", "SOLVERS"), "options"),
    **dict.fromkeys(("fit_many", "calibrate_many", "FitCaseError"), "batch"),
    **dict.fromkeys(("calibrate_budgeted", "BudgetedCalibration"), "budgeted_joint"),
}


__getattr__, __dir__ = lazy_exports(__name__, globals(), _LAZY)

__all__ = [
    "ModalEvaluator",
    "DEFAULT_RELATIVE_STD",
    "standard_uncertainty_hz",
    "MAC_MARGIN",
    "MAC_MIN",
    "Pairing",
    "mac_matrix",
    "pair_by_mac",
    "pair_by_order",
    "FitResult",
    "LocalMinimum",
    "fit_rotor",
    "NOISE_MODELS",
    "FitOptions",
    "SOLVERS",
    "fit_many",
    "calibrate_many",
    "FitCaseError",
    "calibrate_budgeted",
    "BudgetedCalibration",
    "JointResult",
    "calibrate",
    "Parameter",
    "Parameters",
    "parameters_for",
    "FrequencyBlock",
    "ResidualBlock",
    "FitProblem",
    "minimise",
    "summarise",
]
