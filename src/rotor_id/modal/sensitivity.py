"""Exact eigenvalue sensitivities from CasADi's dK/dp and dM/dp.

For a mass-normalised mode ``phi_i`` of a simple eigenvalue ``lambda_i``::

    d lambda_i / d p_j = phi_i^T (dK/dp_j - lambda_i dM/dp_j) phi_i

and ``f = sqrt(lambda) / (2 pi)`` gives ``df/dp = dlambda/dp / (8 pi^2 f)``.
"""

from __future__ import annotations

import numpy as np

from .eigen import ModalResult

__all__ = ["eigenvalue_sensitivities", "frequency_sensitivities"]


def eigenvalue_sensitivities(modes: ModalResult) -> np.ndarray:
    """d lambda_i / d p_j at the modes' parameter values, shape (n_modes, n_parameters), rad^2/s^2 per unit."""
    dk, dm = modes.model.derivative_quadratic_forms(modes.parameter_values, modes.shapes)
    return (dk - dm * modes.eigenvalues[None, :]).T


def frequency_sensitivities(modes: ModalResult) -> np.ndarray:
    """d f_i / d p_j, shape (n_modes, n_parameters), Hz per parameter unit."""
    return eigenvalue_sensitivities(modes) / (8.0 * np.pi**2 * modes.frequencies_hz)[:, None]
