"""Fitting core-model parameters: per rotor and jointly across rotors."""

from .evaluation import ModalEvaluator, from_fit_variable, to_fit_variable
from .noise import DEFAULT_RELATIVE_STD, standard_uncertainty_hz
from .pairing import MAC_MARGIN, MAC_MIN, Pairing, mac_matrix, pair_by_mac, pair_by_order
from .result import FitResult, LocalMinimum
from .parameters import Parameter, Parameters, parameters_for
from .blocks import FrequencyBlock, ResidualBlock
from .engine import FitProblem, minimise, summarise
from .joint import JointResult, calibrate
from .single import fit_rotor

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
