"""Fitting a model's parameters to one rotor's measured frequencies.

Weighted least squares on the frequency residuals
``r_i = (f_model_i(u) - f_meas_i) / sigma_i`` (``sigma`` from
:mod:`rotor_id.fit.noise`), over the fit variables ``u`` (log10 for
log-scale parameters), within the parameters' bounds, with the Jacobian
from the exact eigenvalue sensitivities.

The residuals are a :class:`~rotor_id.fit.blocks.FrequencyBlock` and the fit
is the package's one engine (:mod:`rotor_id.fit.engine`): a one-parameter
fit searches the whole range (both bounds, the start value, and every local
minimum of a Hermite surrogate of the residuals, each refined exactly) and
reports every local minimum it finds, flagging one that competes with the
best; several parameters are refined by ``scipy.optimize.least_squares``
(trust-region reflective) from the start values.

Two solver paths give the same optimum: ``"scipy"`` (the engine's own
refinement) and ``"ipopt"`` (a CasADi NLP solved by IPOPT that calls the
frequencies through :func:`rotor_id.modal.frequency_function`, started from
each minimum the search brackets).

Which parameters vary, their bounds and start values come from a
:class:`~rotor_id.fit.parameters.Parameters` set (``params=``, from
:func:`~rotor_id.fit.parameters.parameters_for` or ``model.make_params()``).

Every result carries its status: ``FitResult.flags`` (a fixed vocabulary,
:data:`rotor_id.fit.result.FLAGS`) and ``warnings`` (sentences) say when the
solver stopped early, a parameter sits on a bound, the data cannot be reached,
minima compete, the cost is flat, the parameters are not separately identified
(thresholds :data:`FLAT_RELATIVE_CHANGE`, :data:`FLAT_SWEEP_SIGMA`,
:data:`ILL_CONDITIONED_COND`) or the pairing is ambiguous.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

from ..errors import InputError, ModelError
from ..measured import MeasuredModes, MeasuredShapes
from ..modal.eigen import single_blas_thread
from ..modal.shapes import (MacTracker, Pairing, StationCovariance, covariance_sigma, estimated_sigma, given_sigma,
                            mac_pairing, mac_per_mode, order_places, pair_by_order, shape_pairing_map)
from ..modal.solve_cache import SolveCache
from ..models.base import FEModel
from ..parameter import prepare_fit
from .blocks import FrequencyBlock, ShapeBlock
from .engine import BOUND_TOLERANCE, COMPETING_DELTA_CHI2, FitProblem, Outcome, minimise, summarise
from .evaluation import ModalEvaluator
from .ipopt import IPOPT_SECOND_DERIVATIVES, refine_ipopt
from .noise import standard_uncertainty_hz, uncertainty_basis
from .per_mode import values_per_mode
from .options import SOLVERS, FitOptions
from .parameters import Parameters
from .result import FitResult, LocalMinimum
from .status import FLAT_RELATIVE_CHANGE, FLAT_SWEEP_SIGMA, ILL_CONDITIONED_COND, status_flags

__all__ = [
    "fit_rotor",
    "fit_with",
    "fit_problem",
    "COMPETING_DELTA_CHI2",
    "BOUND_TOLERANCE",
    "SOLVERS",
    "EXTRA_PAIRING_MODES",
    "FLAT_RELATIVE_CHANGE",
    "FLAT_SWEEP_SIGMA",
    "ILL_CONDITIONED_COND",
    "IPOPT_SECOND_DERIVATIVES",
]

#: Model modes computed beyond the measured ones when pairing by MAC.
EXTRA_PAIRING_MODES = 2


# ------------------------------------------------------------------ checks
def _check_arguments(model, measured, shapes) -> None:
    if not isinstance(model, FEModel):
        raise InputError(f"model must be an FEModel (rotor_id.models.build_model), got {type(model).__name__}", field="model")
    if not isinstance(measured, MeasuredModes):
        raise InputError(f"measured must be MeasuredModes (rotor_id.io.load_modes), got {type(measured).__name__}",
                         field="measured")
    if shapes is not None and not isinstance(shapes, MeasuredShapes):
        raise InputError(f"shapes must be MeasuredShapes or None, got {type(shapes).__name__}", field="shapes")
    if len(measured) == 0:
        raise InputError("no measured frequencies to fit", file=measured.source)


def _resolve_params(model: FEModel, params: Parameters | None) -> Parameters:
    """The Parameters to fit: ``params`` (checked against the model), else the model's own (all varied)."""
    if params is None:
        return model.make_params()
    if not isinstance(params, Parameters):
        raise InputError(f"params must be a Parameters set (rotor_id.fit.parameters_for(model)), got {type(params).__name__}",
                         field="params")
    if params.names != model.parameter_names:
        raise InputError(f"params names {list(params.names)} are not model {model.name!r}'s; valid names: "
                         f"{', '.join(model.parameter_names) or 'none'}", field="params")
    return params


def _check_counts(model: FEModel, measured: MeasuredModes, varied: Sequence[str],
                  shapes: MeasuredShapes | None = None) -> None:
    """At least as many data as varied parameters: the frequencies, and with shapes each measured
    mode's shape points less its fitted scale."""
    if not model.parameter_names:
        raise ModelError(f"model {model.name!r} has no parameter to fit")
    if not varied:
        raise InputError(f"no parameter varies: set vary=True on one of {', '.join(model.parameter_names)}", field="params")
    n_shape = 0 if shapes is None else sum(max(shapes.for_mode(lab)[1].size - 1, 0)
                                           for lab in measured.labels if lab in shapes.labels)
    if len(measured) + n_shape < len(varied):
        what = f"{len(measured)} measured mode(s)" + (f" and {n_shape} shape residual(s)" if n_shape else "")
        raise InputError(f"{what} cannot determine {len(varied)} parameters ({', '.join(varied)})",
                         file=measured.source)


def _check_model_modes(model_modes, measured: MeasuredModes) -> tuple[int, ...] | None:
    if model_modes is None:
        return None
    try:
        modes = tuple(int(m) for m in model_modes)
    except (TypeError, ValueError):
        raise InputError(f"model_modes must be integers, got {model_modes!r}", field="model_modes") from None
    if len(modes) != len(measured) or len(set(modes)) != len(modes) or min(modes) < 0:
        raise InputError(f"model_modes {modes} must give one distinct model mode per measured mode",
                         file=measured.source, field="model_modes")
    return modes


# ------------------------------------------------------------------ pairing
def _pairing(evaluator: ModalEvaluator, u: np.ndarray, measured: MeasuredModes, shapes: MeasuredShapes | None) -> Pairing:
    if shapes is None:
        return pair_by_order(measured.labels)
    return mac_pairing(evaluator.modes(u), measured, shapes, evaluator.stations)


# ------------------------------------------------------------------ problem
def fit_problem(model: FEModel, measured: MeasuredModes, params: Parameters, pairing: Pairing,
                evaluator: ModalEvaluator, *, shapes: MeasuredShapes | None = None,
                shape_sigma: Mapping[int, np.ndarray] | None = None, pairer: MacTracker | None = None) -> FitProblem:
    """One rotor's frequency block over the varied parameters of ``params``, within their bounds;
    with ``shapes`` (and ``shape_sigma``, label -> amplitude sigma per station) its shape block beside it.
    ``pairer``: re-pair by MAC at every evaluation (both blocks) instead of the fixed ``pairing``."""
    sigma = standard_uncertainty_hz(measured.frequencies_hz, measured.std_hz)
    blocks: list = [FrequencyBlock(f"frequencies:{model.rotor.name}", evaluator, np.asarray(measured.frequencies_hz, float),
                                   sigma, pairing.model_modes, tuple(measured.labels), pairer)]
    if shapes is not None:
        blocks.append(ShapeBlock(f"shapes:{model.rotor.name}", evaluator, shapes,
                                 shape_pairing_map(measured, shapes, pairing), dict(shape_sigma), pairer))
    vector = prepare_fit(params, evaluator.varied)
    return FitProblem(tuple(blocks), evaluator.specs, vector.lower, vector.upper)


def fit_rotor(
    model: FEModel,
    measured: MeasuredModes,
    shapes: MeasuredShapes | None = None,
    *,
    params: Parameters | None = None,
    solver: str = "scipy",
    per_mode: bool = True,
    model_modes: Sequence[int] | None = None,
    max_iterations: int | None = None,
    shape_sigma: Mapping[int, np.ndarray] | None = None,
    tolerance: float | None = None,
    solve_cache: SolveCache | None = None,
) -> FitResult:
    """Fit ``model``'s parameters to ``measured`` (weighted least squares of the frequencies, and of
    the mode shapes when ``shapes`` are given).

    With ``shapes`` one weighted residual of frequencies and shapes is minimised
    (:class:`~rotor_id.fit.blocks.ShapeBlock`: per mode, the measured shape minus the model's
    surface deflection scaled optimally onto it, over the amplitude sigma). The amplitude sigma is
    the shapes CSV's ``amplitude_std`` when every used mode gives it (``shape_sigma_basis``
    ``"amplitude_std"``); else it is estimated once by
    :func:`~rotor_id.modal.shapes.sigma.amplitude_sigma` at the optimum of a frequency-only base fit
    and held fixed in the joint fit (``"estimated_at_frequency_fit"``, or ``"mixed"`` when some
    modes give ``amplitude_std``): the shape chi-square at that base then equals its degrees of
    freedom by construction, so it weights the shapes, it does not test the model against them.
    ``dof`` counts both parts (one fitted scale per shape mode off).

    Parameters
    ----------
    model: the built model of the rotor.
    measured: its measured frequencies (``std_hz`` NaN -> the default noise model).
    shapes: measured mode shapes; when given, they enter the residual and modes are paired by MAC
        (re-paired at the optimum, refitted once if the pairing moved), else by order.
    params: which parameters vary, their bounds and start values
        (:func:`~rotor_id.fit.parameters.parameters_for` / ``model.make_params()``; default: all
        parameters vary from their defaults within the model's bounds). Some parameters only:
        ``parameters_for(model, vary=names)``; one held at a value: ``params[name].set(value=v,
        vary=False)``; a start value: ``params[name].set(value=v)``. A one-parameter fit searches
        from both bounds, and from the start value too when one is given (a value other than the
        model default).
    solver: ``"scipy"`` or ``"ipopt"``.
    per_mode: also find, for each mode alone, the parameter values reproducing it (one-parameter fits;
        the modes paired as at the optimum).
    model_modes: an explicit pairing, the 0-based elastic model mode of each measured mode
        (e.g. to fit a subset of modes while keeping their places); overrides order and MAC.
    shape_sigma: with ``shapes``, the amplitude sigma to use (measured label -> sigma per
        station, in that mode's scale, or a :class:`~rotor_id.modal.shapes.StationCovariance` over
        its stations, e.g. the shapes' error budget's), e.g. estimated once at a base fit and passed
        to every refit (the diagnosis's candidates): ``shape_sigma_basis`` ``"given"``; it overrides
        ``amplitude_std`` and the estimate.
    tolerance: the several-parameter refinement's xtol, ftol and gtol (default
        :data:`~rotor_id.fit.engine.TRF_TOLERANCE`; e.g. looser for the diagnosis's many refits).
    solve_cache: eigen-solves shared with other fits of the same model object
        (:class:`~rotor_id.modal.solve_cache.SolveCache`); every solve is then from scratch (no warm
        start) and the same floats result with or without it.
    max_iterations: a cap on each local refinement (least_squares' ``max_nfev``, IPOPT's
        ``max_iter``, the one-parameter search's refinement evaluations); a refinement stopped
        by it is flagged ``"not_converged"``.

    Returns
    -------
    FitResult
        Values by name in ``result.params`` (``.value``, ``.stderr``, ``.ci95``, SI units), the
        model frequencies (Hz) and errors (%) per measured mode, ``chi2``/``dof``, and
        ``flags``/``warnings`` that say when its numbers should not be trusted (see
        :class:`~rotor_id.fit.result.FitResult`); ``fit_report()`` is the readable report.

    Raises
    ------
    InputError: a bad argument (unknown parameter names are listed with the valid ones), or
        fewer measured modes than varied parameters.
    ModelError: the model has no parameter.

    Examples
    --------
    Four frequencies of the bundled 225IIP rotor from the exact reference solver
    (:mod:`rotor_id.reference`, no FE code) at ``Kc = 8e10`` N/m, perturbed by +0.4, -0.5,
    +0.3 and -0.2 % and given a 0.5 % standard deviation:

    >>> import numpy as np
    >>> from rotor_id.io import MeasuredModes, load_rotor
    >>> from rotor_id.models import build_model
    >>> from rotor_id.paper.tables import rotors_dir
    >>> rotor = load_rotor(rotors_dir() / "225IIP.toml")
    >>> f_hz = np.array([510.8, 934.3, 2614.8, 2794.1])
    >>> measured = MeasuredModes(rotor=rotor.name, labels=(1, 2, 3, 4), frequencies_hz=f_hz, std_hz=0.005 * f_hz)
    >>> model = build_model(rotor, "branched")
    >>> params = model.make_params()
    >>> params["Kc"].set(min=1e8, max=1e13)
    >>> result = fit_rotor(model, measured, params=params)
    >>> result.converged, result.flags
    (True, ())
    >>> low, high = result.params["Kc"].ci95
    >>> bool(low < 8e10 < high), bool(result.params["Kc"].stderr > 0)
    (True, True)
    >>> print(result.fit_report().splitlines()[0])
    [[Fit]] rotor 225IIP, model branched, solver scipy
    """
    options = FitOptions(solver=solver, per_mode=per_mode, max_iterations=max_iterations, tolerance=tolerance,
                         noise_model="measured")
    return fit_with(model, measured, shapes, options, params=params, model_modes=model_modes, shape_sigma=shape_sigma,
                    solve_cache=solve_cache)


def fit_with(model: FEModel, measured: MeasuredModes, shapes: MeasuredShapes | None, options: FitOptions, *,
             params: Parameters | None = None, model_modes: Sequence[int] | None = None,
             shape_sigma: Mapping[int, np.ndarray] | None = None, solve_cache: SolveCache | None = None) -> FitResult:
    """:func:`fit_rotor` with its settings as one :class:`~rotor_id.fit.options.FitOptions` (the data and
    ``params``, ``model_modes``, ``shape_sigma``, ``solve_cache`` as there). The sigma is the stated one
    (``measured.std_hz``):
    ``options.noise_model`` must be ``"measured"`` (:func:`rotor_id.fit.budgeted.fit_with` applies the budget)."""
    if not isinstance(options, FitOptions):
        raise InputError(f"options must be FitOptions (rotor_id.fit.FitOptions), got {type(options).__name__}",
                         field="options")
    if options.noise_model != "measured":
        raise InputError(f"this fit uses the stated sigma: noise_model must be 'measured', got {options.noise_model!r} "
                         "(rotor_id.fit.fit_rotor applies the error budget)", field="noise_model")
    _check_arguments(model, measured, shapes)
    params = _resolve_params(model, params)
    _check_counts(model, measured, params.varied, shapes)
    modes_given = _check_model_modes(model_modes, measured)
    basis = uncertainty_basis(measured.std_hz)
    evaluator = _evaluator(model, measured, params, with_shapes=shapes is not None, modes_given=modes_given,
                           solve_cache=solve_cache)
    u_start = prepare_fit(params).u0
    # with shapes (and no explicit pairing) the modes are re-paired by MAC at every evaluation
    tracker = MacTracker(evaluator, measured, shapes, stations=evaluator.stations) if shapes is not None and modes_given is None else None
    with single_blas_thread(model.n_dof):  # the fit's solves, small: one BLAS thread for all
        pairing = (Pairing("given", modes_given) if modes_given is not None
                   else _pairing(evaluator, u_start, measured, shapes))
        problem, outcome, sigma_basis = _solve(
            model, measured, shapes, params=params, evaluator=evaluator, pairing=pairing, tracker=tracker,
            shape_sigma=shape_sigma, starts=[u_start] if _start_given(params, options.solver) else [],
            options=options, basis=basis)
        if tracker is not None:
            pairing = tracker.pairing(outcome.best.u)
        return _result(model, measured, problem=problem, outcome=outcome, pairing=pairing, solver=options.solver,
                       basis=basis, per_mode=options.per_mode, sigma_basis=sigma_basis)



# ------------------------------------------------------------------ the steps of fit_rotor
def _evaluator(model: FEModel, measured: MeasuredModes, params: Parameters, *, with_shapes: bool,
               modes_given: tuple[int, ...] | None, solve_cache: SolveCache | None = None) -> ModalEvaluator:
    """The modal evaluator over ``params``' varied parameters (the others held at their values), with
    the model modes the pairing needs: by order one mode beyond the measured ones (the close_modes
    check sees the next mode), by MAC :data:`EXTRA_PAIRING_MODES`, and every explicitly paired one."""
    n_candidates = max(order_places(measured.labels)) + 1 + (EXTRA_PAIRING_MODES if with_shapes else 1)
    if modes_given is not None:
        n_candidates = max(n_candidates, max(modes_given) + 1)
    fixed = {p.name: p.value for p in params.values() if not p.vary}
    return ModalEvaluator(model, n_candidates, params.varied, fixed, solve_cache=solve_cache)


def _start_given(params: Parameters, solver: str) -> bool:
    """Whether the search starts from the start values too (always with several parameters).

    A one-parameter search starts from both bounds, and from the start value only when one was
    given (measured: evaluating the model default as well costs more than it saves); the IPOPT
    path keeps it (IPOPT was seen to hit its iteration limit from the bracket found without it).
    """
    names = params.varied
    return len(names) > 1 or solver == "ipopt" or any(params[n].value != params[n].spec.default for n in names)


def _fixed_shape_sigma(measured: MeasuredModes, shapes: MeasuredShapes | None, pairing: Pairing,
                       shape_sigma) -> tuple[dict | None, str | None]:
    """The amplitude sigma known before any fit and its basis: the caller's, the file's, or none (to estimate)."""
    if shapes is None:
        return None, None
    if shape_sigma is not None:
        return _checked_sigma(shape_sigma, shapes, shape_pairing_map(measured, shapes, pairing)), "given"
    sigma = given_sigma(shapes, list(shape_pairing_map(measured, shapes, pairing)))
    return sigma, ("amplitude_std" if sigma is not None else None)


def _solve(model: FEModel, measured: MeasuredModes, shapes: MeasuredShapes | None, *, params: Parameters,
           evaluator: ModalEvaluator, pairing: Pairing, tracker: MacTracker | None, shape_sigma, starts: list,
           options: FitOptions, basis: str) -> tuple[FitProblem, Outcome, str | None]:
    """The engine's minimisation: ``(problem, outcome, shape_sigma_basis)``.

    Without shapes, or with a sigma to estimate, the frequency-only (base) fit first; an estimated
    amplitude sigma is computed once at the base optimum, then held in every evaluation of the
    joint fit of frequencies and shapes, started from the base optimum. ``options``: the solver, the
    refinement's cap and tolerance; ``basis``: the uncertainty basis of the data's sigma.
    """
    refiner = refine_ipopt if options.solver == "ipopt" else None

    def solve(sigma, starts) -> tuple[FitProblem, Outcome]:
        problem = fit_problem(model, measured, params, pairing, evaluator, shapes=shapes if sigma is not None else None,
                              shape_sigma=sigma, pairer=tracker)
        return problem, minimise(problem, starts, refiner=refiner, max_iterations=options.max_iterations, basis=basis,
                                 tolerance=options.tolerance)

    sigma, sigma_basis = _fixed_shape_sigma(measured, shapes, pairing, shape_sigma)
    problem, outcome = solve(sigma, starts)
    if shapes is not None and sigma is None:
        u_base = outcome.best.u
        base_map = tracker.shape_map(u_base) if tracker is not None else shape_pairing_map(measured, shapes, pairing)
        sigma, sigma_basis = estimated_sigma(evaluator.modes(u_base), shapes, base_map)
        problem, outcome = solve(sigma, [u_base])
    return problem, outcome, sigma_basis


def _checked_sigma(shape_sigma, shapes: MeasuredShapes,
                   used: Mapping[int, int]) -> dict[int, np.ndarray | StationCovariance]:
    """``shape_sigma`` for every used label (a sigma per station or a covariance over the stations),
    each of its mode's station count; else an InputError."""
    out = {}
    for label in used:
        if label not in shape_sigma:
            raise InputError(f"shape_sigma has no sigma for measured mode {label}; given: {sorted(shape_sigma)}",
                             field="shape_sigma")
        value = shape_sigma[label]
        value = value if isinstance(value, StationCovariance) else np.asarray(value, float)
        if covariance_sigma(value).shape != shapes.for_mode(label)[1].shape:
            raise InputError(f"shape_sigma of mode {label} has shape {covariance_sigma(value).shape}, its stations "
                             f"{shapes.for_mode(label)[1].shape}", field="shape_sigma")
        out[label] = value
    return out


def _shape_figures(problem: FitProblem, u: np.ndarray, labels) -> tuple[bool, float | None, tuple]:
    """``(uses_shapes, chi2_shapes, MAC per measured mode)`` at ``u``; ``(False, None, (None, ...))`` without shapes."""
    shape_block = next((b for b in problem.blocks if isinstance(b, ShapeBlock)), None)
    if shape_block is None:
        return False, None, tuple(None for _ in labels)
    at = shape_block.at(u)
    return True, at.chi2, mac_per_mode(labels, at.labels, at.mac)


def _result(model: FEModel, measured: MeasuredModes, *, problem: FitProblem, outcome: Outcome, pairing: Pairing,
            solver: str, basis: str, per_mode: bool, sigma_basis: str | None = None) -> FitResult:
    """The :class:`FitResult` of the engine's ``outcome`` (the per-mode values computed after the fit's evaluations are counted)."""
    fit_evaluations = problem.evaluations
    est = summarise(problem, outcome, basis)
    flags, warnings = status_flags(problem, est, outcome, converged=outcome.best.converged, status=outcome.best.status,
                                   pairing_warnings=pairing.warnings)
    per_mode_values: tuple[tuple[float, ...], ...] = ()
    per_mode_evals = 0
    if per_mode and est.u.size == 1 and outcome.scanned_u is not None:
        per_mode_values, per_mode_evals = values_per_mode(problem, outcome.scanned_u, est.u)
    block = problem.blocks[0]
    f_model = block.model_hz(est.u)
    errors = (f_model - block.measured_hz) / block.measured_hz * 100.0
    uses_shapes, chi2_shapes, macs = _shape_figures(problem, est.u, measured.labels)
    local = tuple(LocalMinimum(tuple(float(v) for v in problem.values(m.u)), m.chi2, problem.mean_abs_error_pct(m.u))
                  for m in est.minima)
    return FitResult(
        rotor=model.rotor.name,
        model=model.name,
        parameters=problem.names,
        units=tuple(s.unit for s in problem.specs),
        values=est.values,
        stderr=est.stderr,
        ci95=est.ci95,
        uncertainty_basis=basis,
        mode_labels=tuple(measured.labels),
        measured_hz=block.measured_hz.copy(),
        std_hz=block.sigma_hz.copy(),
        model_hz=f_model,
        errors_pct=errors,
        mean_abs_error_pct=float(np.mean(np.abs(errors))),
        chi2=est.chi2,
        dof=est.dof,
        reduced_chi2=est.reduced_chi2,
        pairing=pairing,
        evaluations=fit_evaluations,
        converged=outcome.best.converged,
        status=outcome.best.status,
        solver=solver,
        at_bound=est.at_bound,
        local_minima=local,
        competing=est.competing,
        per_mode_values=per_mode_values,
        per_mode_evaluations=per_mode_evals,
        all_values=block.evaluator.values(est.u),
        warnings=warnings,
        flags=flags,
        covariance=est.covariance,
        correlation=est.correlation,
        specs=problem.bounded_specs,
        uses_shapes=uses_shapes,
        shape_sigma_basis=sigma_basis,
        chi2_frequencies=float(np.sum(block.residual(est.u) ** 2)),
        chi2_shapes=chi2_shapes,
        mac=macs,
        notes=tuple(measured.notes) + pairing.notes,
    )
