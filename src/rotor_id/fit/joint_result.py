"""The result of a calibration across rotors (:func:`rotor_id.fit.joint.calibrate`)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..io.json_out import finite_or_none
from .result_common import FitSummary, matrix_or_none

__all__ = ["JointResult"]


@dataclass(frozen=True, eq=False)
class JointResult(FitSummary):
    """A shared parameter value for several rotors.

    The fields shared with :class:`~rotor_id.fit.result.FitResult` are
    :class:`~rotor_id.fit.result_common.FitSummary`'s, keyword-only; all are listed here.

    Attributes
    ----------
    model, parameter, unit: the core model and its parameter.
    objective: ``"lsq"``, ``"minimax"`` or ``"paper_rule"``.
    value: the shared value, SI units.
    stderr, ci95: standard error and 95 % interval (``lsq`` only, residual-scaled
        with Student-t, cut at the bounds; NaN otherwise). They assume one true value for all rotors.
    rotors: rotor names, in the order given.
    errors_pct: per rotor, (model - measured)/measured x 100 per mode at ``value``.
    mean_abs_error_pct: per rotor, the paper's criterion at ``value``.
    worst_abs_error_pct: the largest |error| over all rotors and modes.
    leave_one_out: per rotor, ``(value calibrated on the others, that rotor's mean |error| %)``;
        ``None`` when not computed.
    evaluations: eigen-solves spent (all rotors, not counting leave-one-out or per-rotor fits).
    converged, status: solver outcome.
    at_bound: ``"lower"``/``"upper"``/``None``.
    warnings, flags: as :class:`~rotor_id.fit.result.FitResult`'s (same vocabulary
        :data:`~rotor_id.fit.result.FLAGS`, same tests; ``multimodal`` for ``lsq`` only).
    covariance, correlation: (1, 1) arrays (``lsq``; NaN otherwise), SI units.
    chi2, dof: the weighted residual sum at ``value`` and its degrees of freedom (both parts
        with shapes, one fitted shape scale per mode off).
    uses_shapes: whether measured shapes entered the residual (``calibrate(..., shapes=)``);
    chi2_frequencies, chi2_shapes: the two parts of ``chi2`` (``chi2_shapes`` ``None`` without shapes);
    shape_sigma_basis: per rotor with shapes, as :attr:`FitResult.shape_sigma_basis` (estimated
        at the frequency-only joint base fit when the file gives no ``amplitude_std``);
    mac: per rotor, the MAC of each measured mode with its paired model mode (``None`` where no shape).
    """

    model: str
    parameter: str
    unit: str
    objective: str
    value: float
    stderr: float
    ci95: tuple[float, float]
    rotors: tuple[str, ...]
    errors_pct: dict[str, np.ndarray]
    mean_abs_error_pct: dict[str, float]
    worst_abs_error_pct: float
    leave_one_out: dict[str, tuple[float, float]] | None
    at_bound: str | None
    shape_sigma_basis: dict[str, str] = field(default_factory=dict)
    mac: dict[str, tuple[float | None, ...]] = field(default_factory=dict)

    def fitted_arrays(self) -> tuple[list[float], list[float], list[tuple[float, float]]]:
        """``([value], [stderr], [ci95])``: the one shared parameter (:meth:`FitSummary.fitted_arrays`)."""
        return [self.value], [self.stderr], [self.ci95]

    def fit_report(self) -> str:
        """The readable table (as ``rotor-id calibrate`` prints), then the status flags and warnings."""
        from ..report.calibration import format_calibration_text

        lines = [format_calibration_text(self), "status flags: " + (", ".join(self.flags) if self.flags else "none")]
        lines += [f"warning: {w}" for w in self.warnings]
        return "\n".join(lines)

    def to_dict(self) -> dict:
        num = finite_or_none

        return {
            "model": self.model,
            "parameter": {"name": self.parameter, "unit": self.unit},
            "objective": self.objective,
            "value": num(self.value),
            "stderr": num(self.stderr),
            "ci95": [num(self.ci95[0]), num(self.ci95[1])],
            "rotors": list(self.rotors),
            "per_rotor": {r: num(self.mean_abs_error_pct[r]) for r in self.rotors},
            "errors_pct": {r: [num(e) for e in self.errors_pct[r]] for r in self.rotors},
            "worst_abs_error_pct": num(self.worst_abs_error_pct),
            "leave_one_out": None
            if self.leave_one_out is None
            else {r: num(v[1]) for r, v in self.leave_one_out.items()},
            "leave_one_out_values": None
            if self.leave_one_out is None
            else {r: num(v[0]) for r, v in self.leave_one_out.items()},
            "evaluations": self.evaluations,
            "converged": self.converged,
            "status": self.status,
            "at_bound": self.at_bound,
            "chi2": num(self.chi2),
            "dof": self.dof,
            "uses_shapes": self.uses_shapes,
            "chi2_frequencies": num(self.chi2_frequencies),
            "chi2_shapes": num(self.chi2_shapes),
            "shape_sigma_basis": dict(self.shape_sigma_basis),
            "mac": {r: [num(v) for v in m] for r, m in self.mac.items()},
            "covariance": matrix_or_none(self.covariance),
            "correlation": matrix_or_none(self.correlation),
            "warnings": list(self.warnings),
            "flags": sorted(self.flags),
        }
