"""One parameter value for a set of rotors: the paper's robustness question.

Three ways to choose the shared value of a one-parameter core model:

``lsq``
    weighted least squares over every mode of every rotor (the residuals of
    :mod:`rotor_id.fit.single`, stacked);
``minimax``
    the value that minimises the worst relative frequency error over all
    rotors and modes, solved as a sequence of convex subproblems in cvxpy:
    at the current value the errors are linearised with the exact
    sensitivities, ``min t s.t. |e + g d| <= t, |d| <= radius``, and the step
    is accepted only if the true worst error falls (else the trust radius is
    halved);
``paper_rule``
    the paper's rule (its Table 6): the arithmetic mean of the per-rotor optima.

:func:`calibrate` also predicts each rotor with the value calibrated on the
others (leave one rotor out), which is what a team calibrating a product line
needs to know.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import cvxpy as cp
import numpy as np
import scipy.optimize
import scipy.stats

from ..errors import InputError, ModelError
from ..io.modes_csv import MeasuredModes
from ..models.base import FEModel
from .evaluation import ModalEvaluator, from_fit_variable, to_fit_variable
from .noise import standard_uncertainty_hz
from .single import N_BRACKET, fit_rotor

__all__ = ["JointResult", "calibrate", "OBJECTIVES", "MINIMAX_MAX_ITERATIONS"]

OBJECTIVES = ("lsq", "minimax", "paper_rule")
#: Sequential convex iterations of the minimax solve.
MINIMAX_MAX_ITERATIONS = 60
_MINIMAX_RADIUS_TOL = 1e-10


@dataclass(frozen=True, eq=False)
class JointResult:
    """A shared parameter value for several rotors.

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
    evaluations: int
    converged: bool
    status: str
    at_bound: str | None

    def to_dict(self) -> dict:
        def num(x):
            return None if x is None or not np.isfinite(x) else float(x)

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
        }


class _Joint:
    """Stacked residuals of several rotors over one shared fit variable."""

    def __init__(self, models: Sequence[FEModel], measured: Sequence[MeasuredModes]):
        self.models, self.measured = list(models), list(measured)
        name = models[0].parameters[0].name
        self.spec = models[0].parameters[0]
        self.evaluators = [ModalEvaluator(m, len(d), (name,)) for m, d in zip(models, measured)]
        lows, highs = zip(*(ev.bounds() for ev in self.evaluators))
        self.lo, self.hi = float(max(lo[0] for lo in lows)), float(min(hi[0] for hi in highs))
        self.f_meas = [np.asarray(d.frequencies_hz, float) for d in measured]
        self.sigma = [standard_uncertainty_hz(f, d.std_hz) for f, d in zip(self.f_meas, measured)]

    @property
    def evaluations(self) -> int:
        return sum(ev.evaluations for ev in self.evaluators)

    def rel_errors(self, u: float) -> list[np.ndarray]:
        return [(ev.frequencies([u]) - f) / f for ev, f in zip(self.evaluators, self.f_meas)]

    def rel_error_jacobian(self, u: float) -> np.ndarray:
        return np.concatenate([ev.jacobian([u])[:, 0] / f for ev, f in zip(self.evaluators, self.f_meas)])

    def residuals(self, u: np.ndarray) -> np.ndarray:
        return np.concatenate([(ev.frequencies(u) - f) / s for ev, f, s in zip(self.evaluators, self.f_meas, self.sigma)])

    def jacobian(self, u: np.ndarray) -> np.ndarray:
        return np.concatenate([ev.jacobian(u) / s[:, None] for ev, s in zip(self.evaluators, self.sigma)])

    def worst(self, u: float) -> float:
        return float(max(np.max(np.abs(e)) for e in self.rel_errors(u)))


def _check(models: Sequence[FEModel], measured: Sequence[MeasuredModes]) -> None:
    if len(models) != len(measured) or not models:
        raise InputError(f"need one measured set per model; got {len(models)} models and {len(measured)} sets")
    names = {tuple(m.parameter_names) for m in models}
    if len(names) != 1 or len(next(iter(names))) != 1:
        raise ModelError(f"joint calibration needs models sharing exactly one parameter; got {sorted(names)}")
    for m, d in zip(models, measured):
        if d.rotor is not None and d.rotor != m.rotor.name:
            raise InputError(f"measured set for rotor {d.rotor!r} paired with model of rotor {m.rotor.name!r}", file=d.source)


def _lsq(joint: _Joint, n_bracket: int) -> tuple[float, bool, str]:
    grid = np.linspace(joint.lo, joint.hi, n_bracket)
    costs = [float(np.sum(joint.residuals(np.array([g])) ** 2)) for g in grid]
    best = None
    for k in range(n_bracket):
        if costs[k] <= (costs[k - 1] if k else np.inf) and costs[k] <= (costs[k + 1] if k < n_bracket - 1 else np.inf):
            res = scipy.optimize.least_squares(
                joint.residuals, [grid[k]], jac=joint.jacobian, bounds=([joint.lo], [joint.hi]),
                method="trf", xtol=1e-12, ftol=1e-12, gtol=1e-12, x_scale="jac",
            )
            if best is None or res.cost < best.cost:
                best = res
    return float(best.x[0]), bool(best.status > 0), f"least_squares: {best.message}"


def _minimax(joint: _Joint, n_bracket: int) -> tuple[float, bool, str]:
    grid = np.linspace(joint.lo, joint.hi, n_bracket)
    worst = [joint.worst(g) for g in grid]
    k = int(np.argmin(worst))
    u, current = float(grid[k]), worst[k]
    radius = (joint.hi - joint.lo) / (n_bracket - 1)
    d = cp.Variable()
    t = cp.Variable()
    e_par = cp.Parameter(sum(len(f) for f in joint.f_meas))
    g_par = cp.Parameter(e_par.shape[0])
    r_par = cp.Parameter(nonneg=True)
    lo_par, hi_par = cp.Parameter(), cp.Parameter()
    problem = cp.Problem(
        cp.Minimize(t),
        [cp.abs(e_par + g_par * d) <= t, cp.abs(d) <= r_par, d >= lo_par, d <= hi_par],
    )
    for it in range(MINIMAX_MAX_ITERATIONS):
        e_par.value = np.concatenate(joint.rel_errors(u))
        g_par.value = joint.rel_error_jacobian(u)
        r_par.value = radius
        lo_par.value, hi_par.value = joint.lo - u, joint.hi - u
        problem.solve(solver=cp.CLARABEL)
        if d.value is None:
            return u, False, f"minimax: convex subproblem failed ({problem.status})"
        step = float(d.value)
        trial = min(max(u + step, joint.lo), joint.hi)
        new = joint.worst(trial)
        if new < current - 1e-15:
            u, current = trial, new
            if abs(step) < 0.5 * radius:
                radius = max(abs(step), _MINIMAX_RADIUS_TOL)
        else:
            radius *= 0.5
        if radius < _MINIMAX_RADIUS_TOL * max(1.0, abs(joint.hi - joint.lo)):
            return u, True, f"minimax: trust radius below tolerance after {it + 1} iterations"
    return u, False, f"minimax: {MINIMAX_MAX_ITERATIONS} iterations without convergence"


def calibrate(
    models: Sequence[FEModel],
    measured: Sequence[MeasuredModes],
    objective: str = "lsq",
    *,
    leave_one_out: bool = True,
    per_rotor_values: Sequence[float] | None = None,
    n_bracket: int = N_BRACKET,
) -> JointResult:
    """One shared value of the models' parameter for all rotors.

    ``models[i]`` is rotor ``i``'s model (same core model, one parameter) and
    ``measured[i]`` its measured frequencies, paired by order. For
    ``objective="paper_rule"``, ``per_rotor_values`` are the per-rotor optima
    to average (fitted here by :func:`~rotor_id.fit.single.fit_rotor` if not given).
    """
    if objective not in OBJECTIVES:
        raise ValueError(f"objective must be one of {OBJECTIVES}, got {objective!r}")
    _check(models, measured)
    joint = _Joint(models, measured)
    spec = joint.spec
    stderr, ci = float("nan"), (float("nan"), float("nan"))
    if objective == "lsq":
        u, converged, status = _lsq(joint, n_bracket)
        r, jac = joint.residuals(np.array([u])), joint.jacobian(np.array([u]))
        dof = r.size - 1
        if dof > 0:
            se_u = float(np.sqrt((r @ r) / dof / float(jac[:, 0] @ jac[:, 0])))
            q = float(scipy.stats.t.ppf(0.975, dof))
            value = from_fit_variable(spec, u)
            stderr = abs(value * np.log(10.0) if spec.log_scale else 1.0) * se_u
            # cut at the bounds, as for single-rotor fits
            ci = (max(from_fit_variable(spec, u - q * se_u), from_fit_variable(spec, joint.lo)),
                  min(from_fit_variable(spec, u + q * se_u), from_fit_variable(spec, joint.hi)))
    elif objective == "minimax":
        u, converged, status = _minimax(joint, n_bracket)
    else:
        if per_rotor_values is None:
            per_rotor_values = [fit_rotor(m, d, per_mode=False).value for m, d in zip(models, measured)]
        mean = float(np.mean(per_rotor_values))
        u = to_fit_variable(spec, min(max(mean, from_fit_variable(spec, joint.lo)), from_fit_variable(spec, joint.hi)))
        converged, status = True, f"paper rule: mean of {len(per_rotor_values)} per-rotor optima"
    errors = joint.rel_errors(u)
    names = tuple(m.rotor.name for m in models)
    span = joint.hi - joint.lo
    at_bound = "lower" if u - joint.lo <= 1e-6 * span else "upper" if joint.hi - u <= 1e-6 * span else None
    loo = None
    if leave_one_out and len(models) > 1:
        loo = {}
        for i, name in enumerate(names):
            rest_m = [m for j, m in enumerate(models) if j != i]
            rest_d = [d for j, d in enumerate(measured) if j != i]
            rest_v = None if per_rotor_values is None else [v for j, v in enumerate(per_rotor_values) if j != i]
            sub = calibrate(rest_m, rest_d, objective, leave_one_out=False, per_rotor_values=rest_v, n_bracket=n_bracket)
            err = joint.evaluators[i]
            u_i = to_fit_variable(spec, min(max(sub.value, spec.lower), spec.upper))
            u_i = min(max(u_i, err.bounds()[0][0]), err.bounds()[1][0])
            f = err.frequencies([u_i])
            loo[name] = (sub.value, float(np.mean(np.abs(f - joint.f_meas[i]) / joint.f_meas[i]) * 100.0))
    return JointResult(
        model=models[0].name,
        parameter=spec.name,
        unit=spec.unit,
        objective=objective,
        value=from_fit_variable(spec, u),
        stderr=stderr,
        ci95=ci,
        rotors=names,
        errors_pct={n: e * 100.0 for n, e in zip(names, errors)},
        mean_abs_error_pct={n: float(np.mean(np.abs(e)) * 100.0) for n, e in zip(names, errors)},
        worst_abs_error_pct=float(max(np.max(np.abs(e)) for e in errors) * 100.0),
        leave_one_out=loo,
        evaluations=joint.evaluations,
        converged=converged,
        status=status,
        at_bound=at_bound,
    )
