"""Fitting core-model parameters: per rotor and jointly across rotors."""

import importlib

#: Exports loaded on first use (module ``__getattr__``): importing one submodule, e.g.
#: ``rotor_id.fit.noise`` for the fleet's predictions, does not import the whole fit stack
#: (SciPy's statistics and optimisers, cvxpy). Name -> its submodule.
_LAZY = {
    **dict.fromkeys(("ModalEvaluator", "from_fit_variable", "to_fit_variable"), "evaluation"),
    **dict.fromkeys(("DEFAULT_RELATIVE_STD", "standard_uncertainty_hz"), "noise"),
    **dict.fromkeys(("MAC_MARGIN", "MAC_MIN", "Pairing", "mac_matrix", "pair_by_mac", "pair_by_order"), "pairing"),
    **dict.fromkeys(("FitResult", "LocalMinimum"), "result"),
    **dict.fromkeys(("Parameter", "Parameters", "parameters_for"), "parameters"),
    **dict.fromkeys(("FrequencyBlock", "ResidualBlock"), "blocks"),
    **dict.fromkeys(("FitProblem", "minimise", "summarise"), "engine"),
    **dict.fromkeys(("JointResult", "calibrate"), "joint"),
    "fit_rotor": "single",
}


def __getattr__(name: str):
    """The package's exports, each imported from its submodule on first access."""
    if name in _LAZY:
        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "ModalEvaluator",
    "from_fit_variable",
    "to_fit_variable",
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
