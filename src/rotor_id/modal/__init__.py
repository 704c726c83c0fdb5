"""Free-free modal analysis, exact sensitivities (eigenvalues and mode shapes), station deflections, MAC,
the frequencies as a CasADi Function, warm-started solves from a nearby solve (``refine_modes``), and
the explicit store of solves shared between fits (``SolveCache``)."""

from .eigen import ModalResult, solve_eigenproblem, solve_modes
from .function import FrequencyCallback, frequency_function
from .mac import mac, mac_matrix
from .sensitivity import eigenvalue_sensitivities, frequency_sensitivities
from .shape_sensitivity import mode_shape_sensitivities
from .solve_cache import SolveCache
from .stations import station_matrix, station_matrix_derivatives
from .warm import refine_modes

__all__ = [
    "ModalResult",
    "solve_modes",
    "solve_eigenproblem",
    "refine_modes",
    "SolveCache",
    "eigenvalue_sensitivities",
    "frequency_sensitivities",
    "frequency_function",
    "FrequencyCallback",
    "mode_shape_sensitivities",
    "station_matrix",
    "station_matrix_derivatives",
    "mac",
    "mac_matrix",
]
