"""What every fit result shares: the status vocabulary, the solver's outcome, the chi-square and the parameter summary.

:class:`FitSummary` is the common part of :class:`~rotor_id.fit.result.FitResult` (one rotor) and
:class:`~rotor_id.fit.joint_result.JointResult` (a shared value for several rotors): its fields
are keyword-only, so each result keeps its own fields first. A result gives its fitted values,
standard errors and 95 % intervals through :meth:`FitSummary.fitted_arrays`; ``params`` is made
from them once, at construction.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..io.json_out import finite_or_none
from ..parameter import Parameters

__all__ = ["FLAGS", "FitSummary", "matrix_or_none"]

#: The fixed vocabulary of the results' ``flags``, in the order flags are listed.
FLAGS: tuple[str, ...] = (
    "not_converged",
    "at_bound",
    "unreachable",
    "multimodal",
    "flat",
    "ill_conditioned",
    "ambiguous_pairing",
    "close_modes",
    "lack_of_fit",
)


@dataclass(frozen=True, eq=False, kw_only=True)
class FitSummary:
    """The fields a per-rotor fit and a calibration across rotors share (keyword-only).

    evaluations: eigen-solves spent by the fit.
    converged, status: the local solver reported convergence; ``status`` says how or why not.
    chi2, dof: the sum of squared weighted residuals at the optimum and its degrees of freedom
        (both parts with shapes: stations minus one fitted shape scale per mode).
    warnings: sentences for a reader, one per problem found.
    flags: machine-readable status, names from :data:`FLAGS` (a name outside it is a ``ValueError``).
    covariance, correlation: of the fitted values, shape (n_fitted, n_fitted), SI units (``None`` when not computed).
    specs: the fitted parameters' :class:`~rotor_id.parameter.ParameterSpec` with the bounds the fit used.
    uses_shapes: whether measured mode shapes entered the residual.
    chi2_frequencies, chi2_shapes: the frequency and shape parts of ``chi2`` (``chi2_shapes`` ``None`` without shapes).
    params: the fitted values by name, a :class:`~rotor_id.parameter.Parameters` made once from
        :meth:`fitted_arrays`, set with ``.value``, ``.stderr``, ``.ci95``.
    """

    evaluations: int
    converged: bool
    status: str
    chi2: float
    dof: int
    warnings: tuple[str, ...] = ()
    flags: tuple[str, ...] = ()
    covariance: np.ndarray | None = None
    correlation: np.ndarray | None = None
    specs: tuple = ()
    uses_shapes: bool = False
    chi2_frequencies: float = float("nan")
    chi2_shapes: float | None = None
    params: Parameters = field(init=False, repr=False)

    def __post_init__(self) -> None:
        unknown = [f for f in self.flags if f not in FLAGS]
        if unknown:
            raise ValueError(f"unknown status flag(s) {unknown}; the vocabulary is {FLAGS}")
        object.__setattr__(self, "flags", tuple(self.flags))
        object.__setattr__(self, "params", Parameters.fitted(self.specs, *self.fitted_arrays()))

    def fitted_arrays(self) -> tuple:
        """``(values (n_fitted,), stderr (n_fitted,), ci95 (n_fitted, 2))``, SI units, in ``specs`` order."""
        raise NotImplementedError


def matrix_or_none(m: np.ndarray | None) -> list[list[float | None]] | None:
    """A matrix as JSON-ready rows (NaN as ``None``), or ``None``."""
    if m is None:
        return None
    return [[finite_or_none(x) for x in row] for row in np.asarray(m, float)]
