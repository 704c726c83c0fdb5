"""One parameter value for a set of rotors: the paper's robustness question.

Three ways to choose the shared value of a one-parameter core model:

``lsq``
    weighted least squares over every mode of every rotor: one
    :class:`~rotor_id.fit.blocks.FrequencyBlock` per rotor, stacked, minimised by
    the package's one engine (:mod:`rotor_id.fit.engine`), with the same status
    flags as a single rotor's fit;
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

from typing import Sequence

import numpy as np

from ..errors import InputError, ModelError
from ..measured import MeasuredModes, MeasuredShapes
from ..modal.shapes import MacTracker, estimated_sigma, given_sigma, mac_per_mode, pair_by_order
from ..modal.solve_cache import SolveCache
from ..models.base import FEModel
from .blocks import FrequencyBlock, ShapeBlock
from .engine import Estimate, FitProblem, Minimum, Outcome, minimise, summarise
from .evaluation import ModalEvaluator
from .noise import standard_uncertainty_hz
from .parameters import Parameters, parameters_for
from .joint_result import JointResult
from .single import EXTRA_PAIRING_MODES, fit_rotor
from .status import status_flags

__all__ = ["JointResult", "calibrate", "joint_problem", "OBJECTIVES", "MINIMAX_MAX_ITERATIONS", "MINIMAX_GRID",
           "MINIMAX_DECREASE_RTOL"]

OBJECTIVES = ("lsq", "minimax", "paper_rule")
#: Sequential convex iterations of the minimax solve.
MINIMAX_MAX_ITERATIONS = 60
#: Points of the grid whose best point starts the minimax iterations.
MINIMAX_GRID = 7
_MINIMAX_RADIUS_TOL = 1e-10
#: The iterations stop when the convex subproblem cannot lower the linearised worst error by more
#: than this fraction of it: the subproblem's own accuracy (Clarabel's default relative gap, 1e-8).
#: Below it the steps followed the subproblem's rounding (the worst error moving in its 10th digit,
#: the value in its 9th, for 4-5 more iterations of every solve on the paper's rotors).
MINIMAX_DECREASE_RTOL = 1e-8


def joint_problem(models: Sequence[FEModel], measured: Sequence[MeasuredModes], params: Parameters, *,
                  shapes: Sequence[MeasuredShapes | None] | None = None,
                  shape_sigma: Sequence[dict | None] | None = None,
                  solve_cache: SolveCache | None = None) -> FitProblem:
    """One frequency block per rotor over the shared varied parameters of ``params`` (paired by
    order; by MAC at every evaluation for a rotor with ``shapes[i]``), then one shape block per
    rotor whose ``shape_sigma[i]`` (label -> amplitude sigma per station) is given.

    ``params`` holds the models' parameters (the first model's set); fixed ones stay at their
    values in every rotor. The bounds are the intersection of every rotor's model bounds and
    ``params``' (a bound may depend on the rotor, e.g. end_mass at 20 % of its mass).
    ``solve_cache``: the evaluators' shared solves (:class:`~rotor_id.modal.solve_cache.SolveCache`).
    """
    varied = params.varied
    fixed = {p.name: p.value for p in params.values() if not p.vary}
    shapes = list(shapes) if shapes is not None else [None] * len(models)
    shape_sigma = list(shape_sigma) if shape_sigma is not None else [None] * len(models)
    blocks, shape_blocks = [], []
    for m, d, s, sig in zip(models, measured, shapes, shape_sigma):
        # solves from scratch: a calibration is then the same whether its tasks share solves
        # (calibrate_many's subsets, a solve_cache) or not, to the last digit
        places = pair_by_order(d.labels).model_modes  # a gap in the labels skips that model mode
        ev = ModalEvaluator(m, max(places) + 1 + (EXTRA_PAIRING_MODES if s is not None else 0), varied, fixed, warm=False,
                            solve_cache=solve_cache)
        tracker = MacTracker(ev, d, s, stations=ev.stations) if s is not None else None
        f = np.asarray(d.frequencies_hz, float)
        blocks.append(FrequencyBlock(f"frequencies:{m.rotor.name}", ev, f, standard_uncertainty_hz(f, d.std_hz),
                                     places, tuple(d.labels), tracker))
        if s is not None and sig is not None:
            start = {lab: k for lab, k in zip(d.labels, places) if lab in s.labels}
            shape_blocks.append(ShapeBlock(f"shapes:{m.rotor.name}", ev, s, start, dict(sig), tracker))
    specs = blocks[0].evaluator.specs
    lows = [[s.to_internal(max(s.lower, params[s.name].min)) for s in b.evaluator.specs] for b in blocks]
    highs = [[s.to_internal(min(s.upper, params[s.name].max)) for s in b.evaluator.specs] for b in blocks]
    lower, upper = np.max(lows, axis=0), np.min(highs, axis=0)
    if np.any(lower >= upper):
        raise InputError(f"the rotors' bounds of {', '.join(varied)} do not overlap", field="params")
    return FitProblem(tuple(blocks + shape_blocks), specs, lower, upper)


def _frequency_blocks(problem: FitProblem) -> list[FrequencyBlock]:
    return [b for b in problem.blocks if isinstance(b, FrequencyBlock)]


def _rel_errors(problem: FitProblem, u: float) -> list[np.ndarray]:
    return [b.relative_errors(np.array([u])) for b in _frequency_blocks(problem)]


def _worst(problem: FitProblem, u: float) -> float:
    return float(max(np.max(np.abs(e)) for e in _rel_errors(problem, u)))


def _check(models: Sequence[FEModel], measured: Sequence[MeasuredModes], objective: str) -> None:
    if objective not in OBJECTIVES:
        raise InputError(f"objective must be one of {OBJECTIVES}, got {objective!r}; valid names: {', '.join(OBJECTIVES)}",
                         field="objective")
    bad = [i for i, m in enumerate(models) if not isinstance(m, FEModel)]
    if bad:
        raise InputError(f"models[{bad[0]}] is not an FEModel (rotor_id.models.build_model)", field="models")
    bad = [i for i, d in enumerate(measured) if not isinstance(d, MeasuredModes)]
    if bad:
        raise InputError(f"measured[{bad[0]}] is not MeasuredModes (rotor_id.io.load_modes)", field="measured")
    if len(models) != len(measured) or not models:
        raise InputError(f"need one measured set per model; got {len(models)} models and {len(measured)} sets")
    names = {tuple(m.parameter_names) for m in models}
    if len(names) != 1 or len(next(iter(names))) != 1:
        raise ModelError(f"joint calibration needs models sharing exactly one parameter; got {sorted(names)}")
    for m, d in zip(models, measured):
        if d.rotor is not None and d.rotor != m.rotor.name:
            raise InputError(f"measured set for rotor {d.rotor!r} paired with model of rotor {m.rotor.name!r}", file=d.source)
        if len(d) == 0:
            raise InputError(f"no measured frequencies for rotor {m.rotor.name!r}", file=d.source)


def _check_params(models: Sequence[FEModel], params: Parameters | None) -> Parameters:
    if params is None:
        return parameters_for(models[0])
    if not isinstance(params, Parameters):
        raise InputError(f"params must be a Parameters set, got {type(params).__name__}", field="params")
    if params.names != models[0].parameter_names:
        raise InputError(f"params names {list(params.names)} are not the models'; valid names: "
                         f"{', '.join(models[0].parameter_names)}", field="params")
    if not params.varied:
        raise InputError(f"the shared parameter {params.names[0]} must vary (vary=True)", field="params")
    return params


def _minimax(problem: FitProblem, u_start: float) -> tuple[float, bool, str]:
    """The fit variable minimising the worst |relative error| over every rotor's modes: (u, converged, status).

    Started at the best of :data:`MINIMAX_GRID` points across the bounds (the worst error is not
    convex in u); then sequential linear programs (cvxpy, Clarabel) on the modes' exact
    sensitivities within a trust radius, a step kept only where the worst error falls. Stops when
    the linear program finds no decrease beyond :data:`MINIMAX_DECREASE_RTOL` of the worst error
    or the radius falls below its tolerance; ``u_start`` is not used (the grid decides the start).
    """
    import cvxpy as cp  # noqa: PLC0415 - the minimax objective's only: about 0.35 s of every calibrate's start

    lo, hi = float(problem.lower[0]), float(problem.upper[0])
    grid = np.linspace(lo, hi, MINIMAX_GRID)
    worst = [_worst(problem, g) for g in grid]
    k = int(np.argmin(worst))
    u, current = float(grid[k]), worst[k]
    radius = (hi - lo) / (MINIMAX_GRID - 1)
    d = cp.Variable()
    t = cp.Variable()
    e_par = cp.Parameter(problem.size)
    g_par = cp.Parameter(problem.size)
    r_par = cp.Parameter(nonneg=True)
    lo_par, hi_par = cp.Parameter(), cp.Parameter()
    convex = cp.Problem(
        cp.Minimize(t),
        [cp.abs(e_par + g_par * d) <= t, cp.abs(d) <= r_par, d >= lo_par, d <= hi_par],
    )
    for it in range(MINIMAX_MAX_ITERATIONS):
        x = np.array([u])
        e_par.value = np.concatenate(_rel_errors(problem, u))
        g_par.value = np.concatenate([b.relative_error_jacobian(x)[:, 0] for b in _frequency_blocks(problem)])
        r_par.value = radius
        lo_par.value, hi_par.value = lo - u, hi - u
        convex.solve(solver=cp.CLARABEL)
        if d.value is None:
            return u, False, f"minimax: convex subproblem failed ({convex.status})"
        if current - float(t.value) <= MINIMAX_DECREASE_RTOL * current:
            return u, True, f"minimax: no decrease beyond {MINIMAX_DECREASE_RTOL:g} of the worst error left after {it + 1} iterations"
        step = float(d.value)
        trial = min(max(u + step, lo), hi)
        new = _worst(problem, trial)
        if new < current - 1e-15:
            u, current = trial, new
            if abs(step) < 0.5 * radius:
                radius = max(abs(step), _MINIMAX_RADIUS_TOL)
        else:
            radius *= 0.5
        if radius < _MINIMAX_RADIUS_TOL * max(1.0, abs(hi - lo)):
            return u, True, f"minimax: trust radius below tolerance after {it + 1} iterations"
    return u, False, f"minimax: {MINIMAX_MAX_ITERATIONS} iterations without convergence"


def _solve(problem: FitProblem, models, measured, *, objective: str, u_start: float,
           per_rotor_values, solve_cache: SolveCache | None) -> tuple[Outcome, Estimate]:
    """The optimum of ``objective`` on ``problem`` from ``u_start``, and its estimate."""
    if objective == "lsq":
        outcome = minimise(problem, [np.array([u_start])], basis="residual")
        return outcome, summarise(problem, outcome, "residual")
    if objective == "minimax":
        u, converged, status = _minimax(problem, u_start)
    else:
        if per_rotor_values is None:
            per_rotor_values = [fit_rotor(m, d, per_mode=False, solve_cache=solve_cache).value for m, d in zip(models, measured)]
        spec = problem.specs[0]
        mean = float(np.mean(per_rotor_values))
        lo_v, hi_v = problem.values(problem.lower)[0], problem.values(problem.upper)[0]
        u = spec.to_internal(min(max(mean, lo_v), hi_v))
        converged, status = True, f"paper rule: mean of {len(per_rotor_values)} per-rotor optima"
    x = np.array([u])
    best = Minimum(x, problem.chi2(x), converged, status)
    outcome = Outcome(best, (best,), None, problem.evaluations)
    return outcome, summarise(problem, outcome, "residual", intervals=False)


def calibrate(
    models: Sequence[FEModel],
    measured: Sequence[MeasuredModes],
    objective: str = "lsq",
    *,
    params: Parameters | None = None,
    leave_one_out: bool = True,
    per_rotor_values: Sequence[float] | None = None,
    shapes: Sequence[MeasuredShapes | None] | None = None,
    solve_cache: SolveCache | None = None,
) -> JointResult:
    """One shared value of the models' parameter for all rotors.

    ``shapes`` (``lsq`` only): per rotor its measured mode shapes or ``None``. A rotor with
    shapes adds its shape block (as :func:`~rotor_id.fit.single.fit_rotor`'s, the blocks
    stacked) and is paired by MAC at every evaluation; its amplitude sigma is the file's
    ``amplitude_std``, else estimated once (:func:`~rotor_id.modal.shapes.sigma.amplitude_sigma`)
    at the optimum of the frequency-only joint fit and held fixed.

    ``models[i]`` is rotor ``i``'s model (same core model, one parameter) and
    ``measured[i]`` its measured frequencies, paired by order. ``params``
    (:func:`~rotor_id.fit.parameters.parameters_for` of the first model) narrows the bounds
    or sets the start of the ``lsq`` search. For ``objective="paper_rule"``,
    ``per_rotor_values`` are the per-rotor optima to average (fitted here by
    :func:`~rotor_id.fit.single.fit_rotor` if not given).

    Returns
    -------
    JointResult
        The shared value (SI units; ``result.params[name]`` with ``.stderr`` and ``.ci95`` for
        ``lsq``), each rotor's errors (%) and mean |error| at it, the leave-one-rotor-out
        values and errors, and the status ``flags`` and ``warnings`` (read them first);
        ``fit_report()`` is the readable table.

    Raises
    ------
    InputError: bad arguments (an unknown objective or parameter name lists the valid ones).
    ModelError: the models do not share exactly one parameter.

    Examples
    --------
    Two bundled rotors, their frequencies from the exact reference solver
    (:func:`rotor_id.synthetic.synthesize`, no FE code) at one ``E_core = 2e10`` Pa with 0.5 %
    Gaussian noise:

    >>> from rotor_id.io import load_rotor
    >>> from rotor_id.models import build_model
    >>> from rotor_id.paper.tables import rotors_dir
    >>> from rotor_id.synthetic import synthesize
    >>> rotors = [load_rotor(rotors_dir() / f"{name}.toml") for name in ("225IIP", "560IIP")]
    >>> tests = [synthesize(r, "unbranched", {"E_core": 2e10}, relative_noise=0.005, seed=i)
    ...          for i, r in enumerate(rotors)]
    >>> result = calibrate([build_model(r, "unbranched") for r in rotors], [t.modes for t in tests])
    >>> result.converged, result.flags
    (True, ())
    >>> low, high = result.params["E_core"].ci95
    >>> bool(low < 2e10 < high), sorted(result.leave_one_out)
    (True, ['225IIP', '560IIP'])
    """
    _check(models, measured, objective)
    params = _check_params(models, params)
    if per_rotor_values is not None and len(per_rotor_values) != len(models):
        raise InputError(f"per_rotor_values has {len(per_rotor_values)} values for {len(models)} rotors",
                         field="per_rotor_values")
    shapes = _check_shapes(shapes, models, objective)
    problem, outcome, est, bases = _fit(models, measured, params=params, objective=objective, shapes=shapes,
                                        per_rotor_values=per_rotor_values, solve_cache=solve_cache)
    loo = (_leave_one_out(models, measured, objective=objective, params=params, per_rotor_values=per_rotor_values,
                          problem=problem, shapes=shapes, solve_cache=solve_cache)
           if leave_one_out and len(models) > 1 else None)
    return _joint_result(models, measured, problem=problem, outcome=outcome, est=est, objective=objective,
                         leave_one_out=loo, shape_sigma_basis=bases)


# ------------------------------------------------------------------ the steps of calibrate
def _fit(models: Sequence[FEModel], measured: Sequence[MeasuredModes], *, params: Parameters, objective: str,
         shapes, per_rotor_values, solve_cache: SolveCache | None
         ) -> tuple[FitProblem, Outcome, Estimate, dict[str, str]]:
    """The joint fit from the start value: ``(problem, outcome, estimate, shape_sigma_basis by rotor)``.

    With shapes, the frequency-only joint fit first; each rotor's amplitude sigma (the file's,
    else estimated at that optimum) is then held in the fit of frequencies and shapes, started there.
    """
    problem = joint_problem(models, measured, params, shapes=shapes, solve_cache=solve_cache)
    spec = problem.specs[0]
    u_start = float(np.clip(spec.to_internal(params[spec.name].value), problem.lower[0], problem.upper[0]))
    outcome, est = _solve(problem, models, measured, objective=objective, u_start=u_start,
                          per_rotor_values=per_rotor_values, solve_cache=solve_cache)
    bases: dict[str, str] = {}
    if shapes is not None:
        sigmas = [_rotor_sigma(block, d, sh, est.u, bases)
                  for block, d, sh in zip(_frequency_blocks(problem), measured, shapes)]
        problem = joint_problem(models, measured, params, shapes=shapes, shape_sigma=sigmas, solve_cache=solve_cache)
        outcome, est = _solve(problem, models, measured, objective=objective, u_start=float(est.u[0]),
                              per_rotor_values=per_rotor_values, solve_cache=solve_cache)
    return problem, outcome, est, bases


def _joint_result(models: Sequence[FEModel], measured: Sequence[MeasuredModes], *, problem: FitProblem,
                  outcome: Outcome, est: Estimate, objective: str, leave_one_out, shape_sigma_basis: dict[str, str]
                  ) -> JointResult:
    """The :class:`JointResult` at the estimate: values, status, each rotor's errors and shape figures."""
    flags, warnings = status_flags(problem, est, outcome, converged=outcome.best.converged, status=outcome.best.status)
    spec = problem.specs[0]
    u = float(est.u[0])
    errors = _rel_errors(problem, u)
    names = tuple(m.rotor.name for m in models)
    shape_blocks = [b for b in problem.blocks if isinstance(b, ShapeBlock)]
    macs = {b.name.split(":", 1)[1]: b.at(est.u) for b in shape_blocks}
    return JointResult(
        model=models[0].name,
        parameter=spec.name,
        unit=spec.unit,
        objective=objective,
        value=spec.from_internal(u),
        stderr=float(est.stderr[0]),
        ci95=(float(est.ci95[0, 0]), float(est.ci95[0, 1])),
        rotors=names,
        errors_pct={n: e * 100.0 for n, e in zip(names, errors)},
        mean_abs_error_pct={n: float(np.mean(np.abs(e)) * 100.0) for n, e in zip(names, errors)},
        worst_abs_error_pct=float(max(np.max(np.abs(e)) for e in errors) * 100.0),
        leave_one_out=leave_one_out,
        evaluations=problem.evaluations,
        converged=outcome.best.converged,
        status=outcome.best.status,
        at_bound=est.at_bound[0],
        warnings=warnings,
        flags=flags,
        covariance=est.covariance,
        correlation=est.correlation,
        chi2=est.chi2,
        dof=est.dof,
        specs=problem.bounded_specs,
        uses_shapes=bool(shape_blocks),
        chi2_frequencies=float(sum(np.sum(b.residual(est.u) ** 2) for b in _frequency_blocks(problem))),
        chi2_shapes=float(sum(m.chi2 for m in macs.values())) if shape_blocks else None,
        shape_sigma_basis=shape_sigma_basis,
        mac={n: mac_per_mode(d.labels, macs[n].labels, macs[n].mac) for n, d in zip(names, measured) if n in macs},
    )


def _check_shapes(shapes, models, objective: str):
    """``None`` when no rotor has shapes, else a list (one entry per rotor); lsq only."""
    if shapes is None or all(s is None for s in shapes):
        return None
    if len(shapes) != len(models):
        raise InputError(f"shapes has {len(shapes)} entries for {len(models)} rotors (None where a rotor has none)",
                         field="shapes")
    bad = [i for i, s in enumerate(shapes) if s is not None and not isinstance(s, MeasuredShapes)]
    if bad:
        raise InputError(f"shapes[{bad[0]}] is not MeasuredShapes or None", field="shapes")
    if objective != "lsq":
        raise InputError(f"shapes enter the lsq objective only, not {objective!r}", field="shapes")
    return list(shapes)


def _rotor_sigma(block: FrequencyBlock, measured: MeasuredModes, shapes, u: np.ndarray, bases: dict) -> dict | None:
    """One rotor's amplitude sigma: the file's, else estimated at ``u`` (the frequency-only optimum)."""
    if shapes is None:
        return None
    tracker = block.pairer
    sigma = given_sigma(shapes, list(tracker.shape_map(u)))
    if sigma is not None:
        bases[block.name.split(":", 1)[1]] = "amplitude_std"
        return sigma
    sigma, basis = estimated_sigma(block.evaluator.modes(u), shapes, tracker.shape_map(u))
    bases[block.name.split(":", 1)[1]] = basis
    return sigma


def _leave_one_out(models, measured, *, objective, params, per_rotor_values, problem: FitProblem,
                   shapes=None, solve_cache: SolveCache | None = None) -> dict[str, tuple[float, float]]:
    """Per rotor: the value calibrated on the others and the rotor's mean |error| (%) at it."""
    out = {}
    for i, block in enumerate(_frequency_blocks(problem)):
        rest_m = [m for j, m in enumerate(models) if j != i]
        rest_d = [d for j, d in enumerate(measured) if j != i]
        rest_v = None if per_rotor_values is None else [v for j, v in enumerate(per_rotor_values) if j != i]
        rest_s = None if shapes is None else [s for j, s in enumerate(shapes) if j != i]
        sub = calibrate(rest_m, rest_d, objective, params=params, leave_one_out=False, per_rotor_values=rest_v,
                        shapes=rest_s, solve_cache=solve_cache)
        spec = block.evaluator.specs[0]
        lo, hi = (b[0] for b in block.evaluator.bounds())
        u_i = min(max(spec.to_internal(min(max(sub.value, spec.lower), spec.upper)), lo), hi)
        out[models[i].rotor.name] = (sub.value, float(np.mean(np.abs(block.relative_errors(np.array([u_i])))) * 100.0))
    return out
