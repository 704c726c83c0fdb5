"""Free-free modal analysis, exact sensitivities, and the frequencies as a CasADi Function."""

from .eigen import ModalResult, solve_eigenproblem, solve_modes
from .function import FrequencyCallback, frequency_function
from .sensitivity import eigenvalue_sensitivities, frequency_sensitivities

__all__ = [
    "ModalResult",
    "solve_modes",
    "solve_eigenproblem",
    "eigenvalue_sensitivities",
    "frequency_sensitivities",
    "frequency_function",
    "FrequencyCallback",
]
