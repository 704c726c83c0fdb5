"""The result of a fit: a fixed schema, documented field by field."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..budget.budget import ErrorBudget
from ..budget.shape_budget import ShapeErrorBudget
from ..io.json_out import finite_or_none
from ..modal.shapes import Pairing
from .result_common import FLAGS, FitSummary, matrix_or_none

__all__ = ["FitResult", "LocalMinimum", "FLAGS", "per_mode_spread"]


def per_mode_spread(per_mode_values) -> tuple[float, float] | None:
    """(min, max) over every per-mode value (all roots of every mode); ``None`` when fewer than two modes have one.

    The package's one definition, used by fit and diagnosis reports alike.

    >>> per_mode_spread(((1.0,), (), (3.0, 0.5)))
    (0.5, 3.0)
    >>> per_mode_spread(((1.0,), ())) is None
    True
    """
    finite = [[float(v) for v in vals if v is not None and np.isfinite(v)] for vals in per_mode_values]
    if sum(1 for vals in finite if vals) < 2:
        return None
    every = [v for vals in finite for v in vals]
    return (min(every), max(every))


@dataclass(frozen=True)
class LocalMinimum:
    """A local minimum of the fit's cost found from the bracketing grid."""

    values: tuple[float, ...]
    chi2: float
    mean_abs_error_pct: float


@dataclass(frozen=True, eq=False)
class FitResult(FitSummary):
    """A model's parameter(s) fitted to one rotor's measured frequencies.

    The fields shared with :class:`~rotor_id.fit.joint_result.JointResult` (``evaluations``,
    ``converged``, ``status``, ``chi2``, ``dof``, ``warnings``, ``flags``, ``covariance``,
    ``correlation``, ``specs``, ``uses_shapes``, ``chi2_frequencies``, ``chi2_shapes``, ``params``)
    are :class:`~rotor_id.fit.result_common.FitSummary`'s, keyword-only; all are listed here.

    Attributes
    ----------
    rotor, model: names of the rotor and of the core model.
    parameters: names of the fitted parameters; ``units`` their SI units.
    values: fitted values, shape (n_fitted,), SI units.
    stderr: standard errors, shape (n_fitted,), SI units (delta method through
        the fit variable, which is log10 for log-scale parameters).
    ci95: 95 % intervals, shape (n_fitted, 2), SI units; exact transforms of the
        symmetric interval in the fit variable, so asymmetric for log-scale parameters;
        cut at the parameter's bounds (with a warning) where it reaches past them.
    uncertainty_basis: ``"data"``: covariance (J^T W J)^-1 with the given std_hz,
        normal quantile; ``"residual"``: that covariance scaled by the reduced
        chi-square, Student-t quantile with ``dof`` (used when any std_hz was
        defaulted). Both assume independent Gaussian errors and a model that is
        linear in the fit variable over the interval. Under ``noise_model="measured"``
        neither covers model-form error or the geometry's uncertainty; under ``"budget"``
        ``std_hz`` is the error budget's total, which estimates them (:mod:`rotor_id.budget`).
    mode_labels: measured mode labels, in order; ``measured_hz``, ``std_hz`` (as used),
        ``model_hz`` (paired model frequencies at the optimum), all shape (n_modes,).
    errors_pct: (model - measured)/measured x 100 per mode.
    mean_abs_error_pct: the paper's criterion: mean of |errors_pct|.
    chi2, dof, reduced_chi2: sum of squared weighted residuals, n_modes - n_fitted (plus the shape
        stations minus one scale per shape mode, with shapes), their ratio.
    pairing: the :class:`~rotor_id.modal.shapes.pairing.Pairing` used (with the MAC matrix when shapes were given).
    evaluations: eigen-solves spent by the fit (bracketing + refinement).
    converged: the local solver reported convergence; ``status`` says how or why not.
    solver: ``"scipy"`` (least_squares, trust-region reflective) or ``"ipopt"`` (CasADi NLP).
    at_bound: per parameter ``"lower"``, ``"upper"`` or ``None``: on a bound the data
        do not bound the parameter and its interval is not meaningful.
    local_minima: every distinct local minimum refined, best first.
    competing: True when a second local minimum is statistically as good
        (chi-square within :data:`~rotor_id.fit.engine.COMPETING_DELTA_CHI2` x scale of the best).
    per_mode_values: for each measured mode alone, the parameter values (1-parameter fits)
        that reproduce it exactly; empty where no value in bounds does.
    per_mode_evaluations: eigen-solves spent finding ``per_mode_values``.
    all_values: the model's full parameter vector at the optimum.
    warnings: sentences for a reader, one per problem found (including the pairing's).
    flags: machine-readable status, a tuple of names from :data:`FLAGS` (in that order;
        empty for a clean fit). A fit never returns a number without its status: read
        ``flags`` before ``values``.
    covariance: covariance of the fitted values, shape (n_fitted, n_fitted), SI units
        (delta method through the fit variables; same basis as ``stderr``).
    correlation: their correlation matrix, shape (n_fitted, n_fitted).
    specs: the fitted parameters' :class:`~rotor_id.parameter.ParameterSpec` (unit, log scale) with the bounds the
        fit used: a user's ``Parameters`` bounds where set, else the model's.
    uses_shapes: whether measured mode shapes entered the residual (``fit_rotor(..., shapes)``).
    shape_sigma_basis: where the amplitude sigma came from (``None`` without shapes):
        ``"amplitude_std"`` (the shapes CSV), ``"estimated_at_frequency_fit"``
        (:func:`~rotor_id.modal.shapes.sigma.amplitude_sigma` at a frequency-only base fit, held
        fixed in the joint fit; the shape chi-square is then about its dof by construction), or
        ``"mixed"``, or ``"given"`` (``fit_rotor(..., shape_sigma=)``), or ``"budget"`` (the shapes'
        error budget, ``shape_error_budget``, as a covariance per mode).
    chi2_frequencies: the frequency part of ``chi2``; ``chi2_shapes`` the shape part (``None``
        without shapes); ``chi2`` is their sum and ``dof`` counts both parts (measured
        frequencies plus shape stations, minus the fitted parameters and one shape scale per mode).
    mac: per measured mode (``mode_labels`` order), the MAC of its measured shape with the paired
        model mode's surface deflection at the optimum; ``None`` where it has no shape (all
        ``None`` without shapes).
    noise_model: ``"budget"`` (``std_hz`` is the error budget's total per mode,
        :mod:`rotor_id.budget`) or ``"measured"`` (the file's ``std_hz``, the 1 % default where empty).
    error_budget: the :class:`~rotor_id.budget.ErrorBudget` used as sigma (``None`` under ``"measured"``).
    shape_error_budget: with shapes under the budget, the :class:`~rotor_id.budget.ShapeErrorBudget`
        whose covariance per mode was the shapes' noise (``shape_sigma_basis`` ``"budget"``: its
        independent parts on the diagonal, each model term rank one; its JSON's ``noise_structure``
        says so); else ``None``.
    noise_test: the :class:`~rotor_id.fit.lack_of_fit.NoiseTest` under the budget (``None`` under
        ``"measured"``): the chi-square test at 1 % and the Birge-scaled interval.
    notes: what a reader should know that is not a problem: rows of the modes file skipped as not
        measured, and the pairing's notes (a model mode skipped at a gap in the labels; where the
        MAC pairs otherwise than by order).
    params: the fitted values by name, a :class:`~rotor_id.parameter.Parameters` made once with the result
        set with ``.value``, ``.stderr``, ``.ci95``.

    Status flags
    ------------
    Thresholds are module constants of :mod:`rotor_id.fit.engine` and :mod:`rotor_id.fit.status`.

    ``"not_converged"``
        the local solver did not report convergence (``converged`` False; ``status`` says why),
        e.g. it was stopped by ``max_iterations``.
    ``"at_bound"``
        a parameter sits on a bound (``at_bound``): the data do not bound it.
    ``"unreachable"``
        a parameter sits on a bound, every residual at the optimum has the same sign and the
        chi-square exceeds the number of modes: no value in range approaches the measured
        frequencies (e.g. they are 10x too high); the warning says whether they lie above or
        below the model's and to check the units or the model. Always comes with ``"at_bound"``.
    ``"multimodal"``
        a second local minimum competes with the best (``competing``).
    ``"flat"``
        the objective hardly changes over the range, so the data do not identify a parameter:
        the chi-square at every point the search evaluated (both bounds among them) varies by at
        most ``FLAT_RELATIVE_CHANGE`` of its minimum (one-parameter fits), or sweeping a parameter over its whole range at the
        optimum's sensitivity would move the weighted residuals by less than
        ``FLAT_SWEEP_SIGMA`` standard uncertainties (``|J_j| x range_j``).
    ``"ill_conditioned"``
        multi-parameter fits: cond(J^T J) in the fit variables exceeds ``ILL_CONDITIONED_COND``,
        the data do not identify the parameters separately; one parameter: J^T J x range^2
        below ``1 / ILL_CONDITIONED_COND`` (the frequencies do not depend on it).
    ``"ambiguous_pairing"``
        the MAC pairing has warnings (``pairing.warnings``).
    ``"close_modes"``
        paired by order (no shapes): at the optimum two model modes lie within
        ``CLOSE_MODES_SIGMA`` (3) standard uncertainties of one measured frequency
        (:mod:`rotor_id.fit.status`), so the order cannot tell which of them was measured (a
        crossing of two modes near the optimum); measured shapes would decide.
    ``"lack_of_fit"``
        under the error budget (``noise_model="budget"``): the base model fails the noise test
        (chi-square upper tail below 1 %), or its formal 95 % interval excludes every per-mode
        value; ``noise_test.ci95_birge`` is then the interval to quote (:mod:`rotor_id.fit.lack_of_fit`).

    Fewer measured modes than varied parameters ("underdetermined") is not a flag:
    :func:`~rotor_id.fit.single.fit_rotor` raises :class:`~rotor_id.errors.InputError`
    instead of returning a result.
    """

    rotor: str
    model: str
    parameters: tuple[str, ...]
    units: tuple[str, ...]
    values: np.ndarray
    stderr: np.ndarray
    ci95: np.ndarray
    uncertainty_basis: str
    mode_labels: tuple[int, ...]
    measured_hz: np.ndarray
    std_hz: np.ndarray
    model_hz: np.ndarray
    errors_pct: np.ndarray
    mean_abs_error_pct: float
    reduced_chi2: float
    pairing: Pairing
    solver: str
    at_bound: tuple[str | None, ...]
    local_minima: tuple[LocalMinimum, ...]
    competing: bool
    per_mode_values: tuple[tuple[float, ...], ...]
    per_mode_evaluations: int
    all_values: np.ndarray
    shape_sigma_basis: str | None = None
    mac: tuple[float | None, ...] = ()
    noise_model: str = "measured"
    error_budget: ErrorBudget | None = None
    shape_error_budget: ShapeErrorBudget | None = None
    noise_test: Any = None
    notes: tuple[str, ...] = ()

    def fitted_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(values, stderr, ci95)`` of the fitted parameters (:meth:`FitSummary.fitted_arrays`)."""
        return self.values, self.stderr, self.ci95

    # ------------------------------------------------- one-parameter shortcuts
    @property
    def parameter(self) -> str:
        """The fitted parameter's name (one-parameter fits)."""
        self._require_single()
        return self.parameters[0]

    @property
    def value(self) -> float:
        """The fitted value (one-parameter fits), SI units."""
        self._require_single()
        return float(self.values[0])

    def _require_single(self) -> None:
        if len(self.parameters) != 1:
            raise AttributeError(f"this fit has {len(self.parameters)} parameters; use .values")

    @property
    def per_mode_spread(self) -> tuple[float, float] | None:
        """(min, max) over the values that reproduce each mode alone (:func:`per_mode_spread`)."""
        return per_mode_spread(self.per_mode_values)

    def fit_report(self) -> str:
        """A readable multi-line report."""
        from ..report.fit import format_fit

        return format_fit(self)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict (SI units; NaN as None)."""

        num = finite_or_none

        single = len(self.parameters) == 1
        out: dict[str, Any] = {
            "rotor": self.rotor,
            "model": self.model,
            "parameter": {"name": self.parameters[0], "unit": self.units[0]} if single else None,
            "parameters": [{"name": n, "unit": u} for n, u in zip(self.parameters, self.units)],
            "value": num(self.values[0]) if single else None,
            "values": [num(v) for v in self.values],
            "stderr": [num(v) for v in self.stderr],
            "ci95": [num(v) for v in self.ci95[0]] if single else None,
            "ci95_all": [[num(a), num(b)] for a, b in self.ci95],
            "uncertainty_basis": self.uncertainty_basis,
            "mode_labels": list(self.mode_labels),
            "measured_hz": [num(v) for v in self.measured_hz],
            "std_hz": [num(v) for v in self.std_hz],
            "frequencies_hz": [num(v) for v in self.model_hz],
            "errors_pct": [num(v) for v in self.errors_pct],
            "mean_abs_error_pct": num(self.mean_abs_error_pct),
            "chi2": num(self.chi2),
            "dof": self.dof,
            "reduced_chi2": num(self.reduced_chi2),
            "pairing": {
                "method": self.pairing.method,
                "model_modes": [m + 1 for m in self.pairing.model_modes],
                "mac": None if self.pairing.mac is None else np.round(self.pairing.mac, 6).tolist(),
                "warnings": list(self.pairing.warnings),
                "notes": list(self.pairing.notes),
            },
            "evaluations": self.evaluations,
            "converged": self.converged,
            "status": self.status,
            "solver": self.solver,
            "at_bound": list(self.at_bound),
            "competing_minima": self.competing,
            "local_minima": [
                {"values": [num(v) for v in m.values], "chi2": num(m.chi2), "mean_abs_error_pct": num(m.mean_abs_error_pct)}
                for m in self.local_minima
            ],
            "per_mode_values": [[num(v) for v in vals] for vals in self.per_mode_values],
            "per_mode_evaluations": self.per_mode_evaluations,
            "warnings": list(self.warnings),
            "flags": sorted(self.flags),
            "covariance": matrix_or_none(self.covariance),
            "correlation": matrix_or_none(self.correlation),
            "uses_shapes": self.uses_shapes,
            "shape_sigma_basis": self.shape_sigma_basis,
            "chi2_frequencies": num(self.chi2_frequencies),
            "chi2_shapes": None if self.chi2_shapes is None else num(self.chi2_shapes),
            "mac": [None if m is None else num(m) for m in self.mac],
            "noise_model": self.noise_model,
            "error_budget": None if self.error_budget is None else self.error_budget.to_dict(),
            "shape_error_budget": None if self.shape_error_budget is None else self.shape_error_budget.to_dict(),
            "noise_test": None if self.noise_test is None else self.noise_test.to_dict(),
            "notes": list(self.notes),
        }
        return out

