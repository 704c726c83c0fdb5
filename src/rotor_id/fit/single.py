"""Fitting a model's parameters to one rotor's measured frequencies.

Weighted least squares on the frequency residuals
``r_i = (f_model_i(u) - f_meas_i) / sigma_i`` (``sigma`` from
:mod:`rotor_id.fit.noise`), over the fit variables ``u`` (log10 for
log-scale parameters), within the parameters' bounds, with the Jacobian
from the exact eigenvalue sensitivities.

The cost can have several local minima along one parameter, so a
one-parameter fit first brackets the whole range with a few cheap
evaluations (:data:`N_BRACKET` points), then refines every local minimum of
that grid, and reports the others when one competes with the best.

Two solver paths give the same optimum: ``scipy.optimize.least_squares``
(trust-region reflective) and a CasADi NLP solved by IPOPT that calls the
frequencies through :func:`rotor_id.modal.frequency_function`.

Every result carries its status: ``FitResult.flags`` (a fixed vocabulary,
:data:`rotor_id.fit.result.FLAGS`) and ``warnings`` (sentences) say when the
solver stopped early, a parameter sits on a bound, the data cannot be reached,
minima compete, the cost is flat, the parameters are not separately identified
(thresholds :data:`FLAT_RELATIVE_CHANGE`, :data:`FLAT_SWEEP_SIGMA`,
:data:`ILL_CONDITIONED_COND`) or the pairing is ambiguous.
"""

from __future__ import annotations

import math
from typing import Sequence

import casadi as ca
import numpy as np
import scipy.optimize
import scipy.stats

from ..errors import InputError, ModelError
from ..io.modes_csv import MeasuredModes
from ..io.shapes_csv import MeasuredShapes
from ..models.base import FEModel
from ..modal.function import FrequencyCallback
from .evaluation import ModalEvaluator, from_fit_variable, to_fit_variable
from .noise import standard_uncertainty_hz, uncertainty_basis
from .pairing import Pairing, mac_matrix, pair_by_mac, pair_by_order
from .result import FLAGS, FitResult, LocalMinimum

__all__ = [
    "fit_rotor",
    "N_BRACKET",
    "COMPETING_DELTA_CHI2",
    "BOUND_TOLERANCE",
    "SOLVERS",
    "EXTRA_PAIRING_MODES",
    "FLAT_RELATIVE_CHANGE",
    "FLAT_SWEEP_SIGMA",
    "ILL_CONDITIONED_COND",
]

#: Grid points that bracket a one-parameter range before local refinement.
N_BRACKET = 7
#: A second local minimum competes when its chi-square exceeds the best by less than
#: this (the 95 % quantile of chi-square with 1 degree of freedom), times the
#: reduced chi-square when the uncertainty basis is "residual".
COMPETING_DELTA_CHI2 = 3.841
#: An optimum within this fraction of the fit-variable range from a bound sits on it.
BOUND_TOLERANCE = 1e-6
#: Grid points bracketing the per-mode roots (the dispersion diagnostic).
PER_MODE_GRID = 12
#: Model modes computed beyond the measured ones when pairing by MAC.
EXTRA_PAIRING_MODES = 2
SOLVERS = ("scipy", "ipopt")
#: "flat": the bracketing grid's largest chi-square exceeds its smallest by less than this fraction.
FLAT_RELATIVE_CHANGE = 0.01
#: "flat": sweeping a parameter over its whole range at the optimum's sensitivity would move the
#: weighted residuals (in standard uncertainties, Euclidean norm) by less than this.
FLAT_SWEEP_SIGMA = 1.0
#: "ill_conditioned": cond(J^T J) in the fit variables above this (multi-parameter fits); for one
#: parameter, J^T J x (range of the fit variable)^2 below its inverse.
ILL_CONDITIONED_COND = 1e10
#: How the IPOPT path gets the Hessian of its cost (see FrequencyCallback).
IPOPT_SECOND_DERIVATIVES = "finite-differences"
_TOL = 1e-10


def _check_inputs(model: FEModel, measured: MeasuredModes, varied: Sequence[str], solver: str) -> None:
    if solver not in SOLVERS:
        raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
    if len(measured) == 0:
        raise InputError("no measured frequencies to fit", file=measured.source)
    if not varied:
        raise ModelError(f"model {model.name!r} has no parameter to fit")
    if len(measured) < len(varied):
        raise InputError(
            f"{len(measured)} measured mode(s) cannot determine {len(varied)} parameters ({', '.join(varied)})",
            file=measured.source,
        )


class _Problem:
    """Residuals of one rotor's fit over fit variables, with a fixed pairing."""

    def __init__(self, evaluator: ModalEvaluator, measured_hz: np.ndarray, sigma_hz: np.ndarray, pairing: Pairing):
        self.evaluator = evaluator
        self.measured_hz = measured_hz
        self.sigma_hz = sigma_hz
        self.idx = np.asarray(pairing.model_modes)

    def residuals(self, u: np.ndarray) -> np.ndarray:
        return (self.evaluator.frequencies(u)[self.idx] - self.measured_hz) / self.sigma_hz

    def jacobian(self, u: np.ndarray) -> np.ndarray:
        return self.evaluator.jacobian(u)[self.idx] / self.sigma_hz[:, None]

    def chi2(self, u: np.ndarray) -> float:
        r = self.residuals(u)
        return float(r @ r)

    def mean_abs_error_pct(self, u: np.ndarray) -> float:
        f = self.evaluator.frequencies(u)[self.idx]
        return float(np.mean(np.abs(f - self.measured_hz) / self.measured_hz) * 100.0)


def _refine_scipy(problem: _Problem, u0: np.ndarray, lo: np.ndarray, hi: np.ndarray, max_iterations: int | None = None) -> tuple[np.ndarray, bool, str]:
    res = scipy.optimize.least_squares(
        problem.residuals, u0, jac=problem.jacobian, bounds=(lo, hi), method="trf",
        xtol=_TOL, ftol=_TOL, gtol=_TOL, x_scale="jac", max_nfev=max_iterations,
    )
    return res.x, bool(res.status > 0), f"least_squares: {res.message}"


def _refine_ipopt(problem: _Problem, u0: np.ndarray, lo: np.ndarray, hi: np.ndarray, max_iterations: int | None = None) -> tuple[np.ndarray, bool, str]:
    ev = problem.evaluator
    model = ev.model
    callback = FrequencyCallback(model, ev.n_modes, second_derivatives=IPOPT_SECOND_DERIVATIVES)
    u = ca.MX.sym("u", len(ev.varied))
    base = ev.values(u0)
    p_parts = []
    for i, spec in enumerate(model.parameters):
        if spec.name in ev.varied:
            k = ev.varied.index(spec.name)
            value = 10.0 ** u[k] if spec.log_scale else u[k]
            p_parts.append(ca.fmin(ca.fmax(value, spec.lower), spec.upper))  # 10**log10(upper) may round above it
        else:
            p_parts.append(ca.MX(base[i]))
    f = callback(ca.vertcat(*p_parts))
    r = (f[[int(i) for i in problem.idx]] - problem.measured_hz) / problem.sigma_hz
    # Scaled so that IPOPT's absolute tolerances mean the same for every rotor.
    scale = 1.0 / max(1.0, problem.chi2(u0))
    nlp = {"x": u, "f": 0.5 * scale * ca.sumsqr(r)}
    opts = {
        "ipopt.print_level": 0,
        "print_time": False,
        "ipopt.sb": "yes",
        "ipopt.tol": 1e-10,
        "ipopt.bound_relax_factor": 0.0,
        "ipopt.max_iter": 100 if max_iterations is None else int(max_iterations),
    }
    solver = ca.nlpsol("fit", "ipopt", nlp, opts)
    sol = solver(x0=u0, lbx=lo, ubx=hi)
    stats = solver.stats()
    ev.evaluations += callback.evaluations
    return np.array(sol["x"]).ravel(), bool(stats["success"]), f"ipopt: {stats['return_status']}"


def _pairing(evaluator: ModalEvaluator, u: np.ndarray, measured: MeasuredModes, shapes: MeasuredShapes | None) -> Pairing:
    if shapes is None:
        return pair_by_order(len(measured))
    modes = evaluator.modes(u)
    mac = np.zeros((len(measured), modes.n_modes))
    for i, label in enumerate(measured.labels):
        if label not in shapes.labels:
            mac[i] = np.nan
            continue
        pos, amp = shapes.for_mode(label)
        mac[i] = mac_matrix(amp[:, None], modes.deflection_at(pos))[0]
    if np.isnan(mac).any():
        missing = [measured.labels[i] for i in range(len(measured)) if np.isnan(mac[i]).any()]
        raise InputError(f"no measured shape for mode(s) {missing}: give shapes for every measured mode or none", file=shapes.source)
    return pair_by_mac(mac, measured.labels)


def _bracket_starts(problem: _Problem, lo: np.ndarray, hi: np.ndarray, n: int, u_init: np.ndarray | None) -> tuple[list[np.ndarray], np.ndarray | None]:
    """Starting points for local refinement: local minima of a grid (1-D) or the initial point; and the grid's chi-square (1-D)."""
    if lo.size != 1:
        return [u_init if u_init is not None else 0.5 * (lo + hi)], None
    grid = np.linspace(lo[0], hi[0], n)
    cost = np.array([problem.chi2(np.array([g])) for g in grid])
    starts = []
    for k in range(n):
        left = cost[k - 1] if k > 0 else np.inf
        right = cost[k + 1] if k < n - 1 else np.inf
        if cost[k] <= left and cost[k] <= right:
            starts.append(np.array([grid[k]]))
    return starts, cost


def _per_mode_values(evaluator: ModalEvaluator, measured_hz: np.ndarray, idx: np.ndarray, lo: float, hi: float, n: int) -> tuple[tuple[tuple[float, ...], ...], int]:
    """Values of a single parameter reproducing each mode alone (roots of f_i(u) - f_meas_i)."""
    before = evaluator.evaluations
    grid = np.linspace(lo, hi, n)
    f = np.array([evaluator.frequencies(np.array([g]))[idx] for g in grid])
    spec = evaluator.specs[0]
    out = []
    for i, target in enumerate(measured_hz):
        g = f[:, i] - target
        roots = []
        for k in range(n - 1):
            if g[k] == 0.0:
                roots.append(grid[k])
            elif g[k] * g[k + 1] < 0:
                fun = lambda u, i=i, t=target: evaluator.frequencies(np.array([u]))[idx[i]] - t  # noqa: E731
                roots.append(scipy.optimize.brentq(fun, grid[k], grid[k + 1], xtol=1e-10 * (hi - lo)))
        if g[-1] == 0.0:
            roots.append(grid[-1])
        out.append(tuple(from_fit_variable(spec, r) for r in roots))
    return tuple(out), evaluator.evaluations - before


def fit_rotor(
    model: FEModel,
    measured: MeasuredModes,
    shapes: MeasuredShapes | None = None,
    *,
    solver: str = "scipy",
    varied: Sequence[str] | None = None,
    fixed_values: dict[str, float] | None = None,
    initial: dict[str, float] | None = None,
    n_bracket: int = N_BRACKET,
    per_mode: bool = True,
    model_modes: Sequence[int] | None = None,
    max_iterations: int | None = None,
) -> FitResult:
    """Fit ``model``'s parameters (all, or those in ``varied``) to ``measured``.

    Parameters
    ----------
    model: the built model of the rotor.
    measured: its measured frequencies (``std_hz`` NaN -> the default noise model).
    shapes: measured mode shapes; when given, modes are paired by MAC, else by order.
    solver: ``"scipy"`` or ``"ipopt"``.
    varied, fixed_values: which parameters to fit, and values for the others (default: their defaults).
    initial: starting values for multi-parameter fits (one-parameter fits bracket the range instead).
    n_bracket: grid points of the one-parameter bracketing.
    per_mode: also find, for each mode alone, the parameter values reproducing it (one-parameter fits).
    model_modes: an explicit pairing, the 0-based elastic model mode of each measured mode
        (e.g. to fit a subset of modes while keeping their places); overrides order and MAC.
    max_iterations: a cap on each local refinement (least_squares' ``max_nfev``, IPOPT's
        ``max_iter``; default: the solvers' own); a refinement stopped by it is flagged
        ``"not_converged"``.

    The result's ``flags`` and ``warnings`` say when its numbers should not be trusted
    (see :class:`~rotor_id.fit.result.FitResult`). Fewer measured modes than varied
    parameters is an input error (:class:`~rotor_id.errors.InputError`), not a flag.
    """
    varied = tuple(model.parameter_names if varied is None else varied)
    _check_inputs(model, measured, varied, solver)
    measured_hz = np.asarray(measured.frequencies_hz, dtype=float)
    sigma_hz = standard_uncertainty_hz(measured_hz, measured.std_hz)
    basis = uncertainty_basis(measured.std_hz)
    if model_modes is not None:
        model_modes = tuple(int(m) for m in model_modes)
        if len(model_modes) != len(measured) or len(set(model_modes)) != len(model_modes) or min(model_modes) < 0:
            raise InputError(f"model_modes {model_modes} must give one distinct model mode per measured mode", file=measured.source)
        shapes = None
    n_candidates = len(measured) + (EXTRA_PAIRING_MODES if shapes is not None else 0)
    if model_modes is not None:
        n_candidates = max(n_candidates, max(model_modes) + 1)
    evaluator = ModalEvaluator(model, n_candidates, varied, fixed_values)
    lo, hi = evaluator.bounds()
    u_init = None
    if initial:
        u_init = np.array([to_fit_variable(s, initial.get(s.name, s.default)) for s in evaluator.specs])
    elif lo.size > 1:
        u_init = np.array([to_fit_variable(s, s.default) for s in evaluator.specs])

    # pair at the centre of the range (or the initial point), then bracket and refine
    u_pair = u_init if u_init is not None else 0.5 * (lo + hi)
    pairing = Pairing("given", model_modes) if model_modes is not None else _pairing(evaluator, u_pair, measured, shapes)
    problem = _Problem(evaluator, measured_hz, sigma_hz, pairing)
    starts, grid_chi2 = _bracket_starts(problem, lo, hi, n_bracket, u_init)
    local_solver = _refine_scipy if solver == "scipy" else _refine_ipopt

    def refine(problem: _Problem, u0: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, bool, str]:
        return local_solver(problem, u0, lo, hi, max_iterations)

    minima: list[tuple[np.ndarray, bool, str]] = []
    for u0 in starts:
        minima.append(refine(problem, u0, lo, hi))
    best = min(minima, key=lambda m: problem.chi2(m[0]))
    if shapes is not None:  # re-pair at the optimum; refit once if the pairing moved
        new_pairing = _pairing(evaluator, best[0], measured, shapes)
        if new_pairing.model_modes != pairing.model_modes:
            pairing = new_pairing
            problem = _Problem(evaluator, measured_hz, sigma_hz, pairing)
            best = refine(problem, best[0], lo, hi)
            minima.append(best)
        else:
            pairing = new_pairing
    u_best, converged, status = best
    return _result(model, measured, evaluator, problem, pairing, minima, u_best, converged, status, solver, basis, per_mode, n_bracket, grid_chi2)


def _distinct_minima(problem: _Problem, minima, lo, hi) -> list[LocalMinimum]:
    span = np.maximum(hi - lo, 1e-300)
    seen: list[np.ndarray] = []
    out = []
    for u, _, _ in sorted(minima, key=lambda m: problem.chi2(m[0])):
        if any(np.all(np.abs(u - s) / span < 1e-5) for s in seen):
            continue
        seen.append(u)
        vals = tuple(from_fit_variable(s, x) for s, x in zip(problem.evaluator.specs, u))
        out.append(LocalMinimum(vals, problem.chi2(u), problem.mean_abs_error_pct(u)))
    return out


def _result(model, measured, evaluator, problem, pairing, minima, u, converged, status, solver, basis, per_mode, n_bracket, grid_chi2=None) -> FitResult:
    specs = evaluator.specs
    lo, hi = evaluator.bounds()
    fit_evaluations = evaluator.evaluations
    r = problem.residuals(u)
    jac = problem.jacobian(u)
    chi2 = float(r @ r)
    n, k = r.size, u.size
    dof = n - k
    reduced = chi2 / dof if dof > 0 else float("nan")
    warnings: list[str] = list(pairing.warnings)

    at_bound = []
    for x, a, b in zip(u, lo, hi):
        tol = BOUND_TOLERANCE * (b - a)
        at_bound.append("lower" if x - a <= tol else "upper" if b - x <= tol else None)

    jtj = jac.T @ jac
    with np.errstate(all="ignore"):
        try:
            cov_u = np.linalg.inv(jtj)
        except np.linalg.LinAlgError:
            cov_u = np.full((k, k), np.nan)
    if basis == "residual":
        if dof > 0:
            cov_u = cov_u * reduced
            quantile = float(scipy.stats.t.ppf(0.975, dof))
        else:
            cov_u = np.full((k, k), np.nan)
            quantile = float("nan")
            warnings.append("no residual degrees of freedom: with default uncertainties the interval cannot be estimated")
    else:
        quantile = float(scipy.stats.norm.ppf(0.975))
    se_u = np.sqrt(np.diag(cov_u))
    values = np.array([from_fit_variable(s, x) for s, x in zip(specs, u)])
    dpdu = np.array([math.log(10.0) * v if s.log_scale else 1.0 for s, v in zip(specs, values)])
    stderr = np.abs(dpdu) * se_u
    ci = np.array([[from_fit_variable(s, x - quantile * e), from_fit_variable(s, x + quantile * e)] for s, x, e in zip(specs, u, se_u)])
    for i, s in enumerate(specs):  # an interval reaching past a bound is cut at it, and said so
        if np.isfinite(ci[i]).all() and (ci[i, 0] < s.lower or ci[i, 1] > s.upper):
            warnings.append(
                f"the 95 % interval of {s.name} reaches past its bounds and is cut at them: the data barely constrain it"
            )
        ci[i] = np.clip(ci[i], s.lower, s.upper)
    for name, side in zip(evaluator.varied, at_bound):
        if side is not None:
            warnings.append(f"{name} sits on its {side} bound: the data do not bound it; its interval is not meaningful")

    local = _distinct_minima(problem, minima, lo, hi)
    scale = reduced if basis == "residual" and dof > 0 else 1.0
    competing = len(local) > 1 and (local[1].chi2 - local[0].chi2) < COMPETING_DELTA_CHI2 * scale
    if competing:
        warnings.append(
            f"{len(local)} local minima; the second ({local[1].values}) is statistically as good as the best ({local[0].values})"
        )

    flags = _status_flags(
        evaluator, pairing, r, jac, lo, hi, u, at_bound, converged, status, competing, grid_chi2, warnings
    )

    per_mode_values: tuple[tuple[float, ...], ...] = ()
    per_mode_evals = 0
    if per_mode and k == 1:
        per_mode_values, per_mode_evals = _per_mode_values(evaluator, problem.measured_hz, problem.idx, lo[0], hi[0], PER_MODE_GRID)

    f_model = evaluator.frequencies(u)[problem.idx]
    errors = (f_model - problem.measured_hz) / problem.measured_hz * 100.0
    return FitResult(
        rotor=model.rotor.name,
        model=model.name,
        parameters=tuple(evaluator.varied),
        units=tuple(s.unit for s in specs),
        values=values,
        stderr=stderr,
        ci95=ci,
        uncertainty_basis=basis,
        mode_labels=tuple(measured.labels),
        measured_hz=problem.measured_hz.copy(),
        std_hz=problem.sigma_hz.copy(),
        model_hz=f_model,
        errors_pct=errors,
        mean_abs_error_pct=float(np.mean(np.abs(errors))),
        chi2=chi2,
        dof=dof,
        reduced_chi2=reduced,
        pairing=pairing,
        evaluations=fit_evaluations,
        converged=converged,
        status=status,
        solver=solver,
        at_bound=tuple(at_bound),
        local_minima=tuple(local),
        competing=bool(competing),
        per_mode_values=per_mode_values,
        per_mode_evaluations=per_mode_evals,
        all_values=evaluator.values(u),
        warnings=tuple(warnings),
        flags=flags,
    )


def _status_flags(evaluator, pairing, r, jac, lo, hi, u, at_bound, converged, status, competing, grid_chi2, warnings) -> tuple[str, ...]:
    """The fit's status flags (vocabulary: :data:`~rotor_id.fit.result.FLAGS`); appends their sentences to ``warnings``."""
    names = evaluator.varied
    span = hi - lo
    found: set[str] = set()
    if not converged:
        found.add("not_converged")
        warnings.append(f"the local solver did not report convergence ({status}): the values are where it stopped, not an optimum")
    if any(side is not None for side in at_bound):
        found.add("at_bound")
    if any(side is not None for side in at_bound) and r.size and float(r @ r) > r.size and (np.all(r < 0) or np.all(r > 0)):
        found.add("unreachable")
        where = "above" if np.all(r < 0) else "below"
        warnings.append(
            f"all measured frequencies lie {where} every model frequency the parameter range can give: "
            "check the units or the model"
        )
    if competing:
        found.add("multimodal")
    col_norm = np.linalg.norm(jac, axis=0)
    with np.errstate(all="ignore"):
        sweep = col_norm * span
    for name, sw in zip(names, sweep):
        if not np.isfinite(sw) or sw < FLAT_SWEEP_SIGMA:
            found.add("flat")
            warnings.append(
                f"the frequencies hardly depend on {name} at the optimum: sweeping it over its whole range would move "
                f"them by {sw:.2g} standard uncertainties (< {FLAT_SWEEP_SIGMA:g}); the data do not identify it"
            )
    if grid_chi2 is not None and np.all(np.isfinite(grid_chi2)):
        cmin, cmax = float(grid_chi2.min()), float(grid_chi2.max())
        if cmax - cmin <= FLAT_RELATIVE_CHANGE * cmin:
            found.add("flat")
            warnings.append(
                f"the chi-square changes by {cmax - cmin:.3g} ({(cmax - cmin) / cmin:.2%}, <= {FLAT_RELATIVE_CHANGE:.0%}) "
                f"over the whole range of {names[0]}: the data do not identify it"
            )
    jtj = jac.T @ jac
    if len(names) > 1:
        with np.errstate(all="ignore"):
            cond = float(np.linalg.cond(jtj)) if np.all(np.isfinite(jtj)) else float("inf")
        if not np.isfinite(cond) or cond > ILL_CONDITIONED_COND:
            found.add("ill_conditioned")
            warnings.append(
                f"cond(J^T J) = {cond:.3g} in the fit variables exceeds {ILL_CONDITIONED_COND:.0e}: "
                f"the data do not identify {', '.join(names)} separately; their intervals are not meaningful"
            )
    else:
        scaled = float(jtj[0, 0] * span[0] ** 2)
        if not np.isfinite(scaled) or scaled < 1.0 / ILL_CONDITIONED_COND:
            found.add("ill_conditioned")
            warnings.append(
                f"the frequencies do not depend on {names[0]} at the optimum (J^T J x range^2 = {scaled:.3g} "
                f"< {1.0 / ILL_CONDITIONED_COND:.0e}): its standard error is not meaningful"
            )
    if pairing.warnings:
        found.add("ambiguous_pairing")
    return tuple(f for f in FLAGS if f in found)
