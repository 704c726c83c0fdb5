"""The ceiling probability over a fleet geometry prior: a file's ``[uncertainty]`` table or the reconstruction's free choices.

The computation (:mod:`rotor_id.modal.ceiling_prior`) is per rotor and lives below ``fit``, so that
``rotor-id fit`` reports it too; here it runs over a :class:`~.geometry.GeometryPrior` (on 225IIP the
journal diameter share alone, +-3 prior sd, moves the mode-1 ceiling from 627 to 796 Hz), with the
measured frequency's own standard uncertainty (``std_hz``, else 1 %). Measured mode ``j`` is compared
with ceiling mode ``j`` (pairing by order, as the fleet calibration pairs them).
"""

from __future__ import annotations

from ..fit.noise import standard_uncertainty_hz
from ..measured import MeasuredModes
from ..modal.ceiling import ceiling_hz
from ..modal.ceiling_prior import CeilingProbability, ceiling_probability_over
from .geometry import GeometryPrior

__all__ = ["CeilingProbability", "ceiling_hz", "ceiling_probability", "ceiling_case", "N_CEILING_DRAWS"]

#: Prior draws per rotor (each a rebuild and one solve): P's Monte Carlo standard error <= 0.05.
N_CEILING_DRAWS = 100


def ceiling_probability(geometry: GeometryPrior, measured: MeasuredModes, *, n_draws: int = N_CEILING_DRAWS, seed: int = 0,
                        element_length_m: float | None = None) -> CeilingProbability:  # fmt: skip
    """``P(measured above ceiling)`` per measured mode of ``geometry.rotor`` over its nuisances (modes by order)."""
    f = measured.frequencies_hz
    return ceiling_probability_over(geometry.rotor, geometry.rebuild, geometry.n, geometry.source, f,
                                    standard_uncertainty_hz(f, measured.std_hz), n_draws=n_draws, seed=seed,
                                    element_length_m=element_length_m)  # fmt: skip


def ceiling_case(args) -> CeilingProbability:
    """``(geometry, measured, n_draws, element_length_m)`` -> :func:`ceiling_probability` (one case for :func:`rotor_id.parallel.map_cases`)."""
    geometry, measured, n_draws, element_length_m = args
    return ceiling_probability(geometry, measured, n_draws=n_draws, element_length_m=element_length_m)
