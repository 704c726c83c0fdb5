"""Fitting many rotors: one (Rotor, MeasuredModes) case per task, on any executor.

:func:`fit_many` runs its cases through :func:`rotor_id.parallel.map_cases`:
in the calling process (default), on a local process pool (``workers=N``) or
on any :class:`concurrent.futures.Executor` (``executor=``, e.g. a Dask
cluster's ``client.get_executor()``). A task ships the rotor and its measured
modes (plain dataclasses); it builds its own model where it runs (compiled
CasADi functions are never shipped), fits it with
:func:`~rotor_id.fit.single.fit_rotor`, and sends back the
:class:`~rotor_id.fit.result.FitResult`. Results come back in input order.

Determinism: a case's result depends only on that case. Every fit runs with
BLAS limited to one thread wherever it runs, so the floats are the same for
any executor. (Models above :data:`~rotor_id.modal.eigen.DENSE_MAX_DOF`
DOFs use ARPACK, whose random start vector depends on the process's call
history; there agreement is to the solver's tolerance, not bit for bit.
Default meshes of the paper's rotors are well below that size.)

Errors: if any case raises, the whole call raises :class:`FitCaseError`
naming the lowest failing case index (the same index whatever the executor),
with the original exception as ``error`` and ``__cause__``. Once a case has
failed, cases after it that have not started are cancelled.

Progress: ``progress=True`` shows a tqdm bar on stderr; the default writes nothing.
"""

from __future__ import annotations

import dataclasses
from concurrent.futures import Executor
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..errors import InputError, RotorIdError
from ..geometry import Rotor
from ..measured import MeasuredModes
from ..models.spec import PROCESS_MODELS, ModelSpec, as_model_spec
from ..parallel import executor_scope, map_cases, run_cases
from ..modal.solve_cache import SolveCache
from .budgeted import fit_with
from .evaluation import ModalEvaluator
from .joint import OBJECTIVES, calibrate
from .joint_result import JointResult
from .options import FitOptions
from .result import FitResult

__all__ = ["fit_many", "calibrate_many", "FitCaseError", "FitJob", "CalibrationJob", "STATED_SIGMA",
           "calibration_jobs", "calibration_results", "calibrate_subset"]

#: :func:`fit_many`'s default settings: the defaults of :class:`~rotor_id.fit.options.FitOptions` on the
#: file's stated sigma (``noise_model="measured"``), as :func:`calibrate_many`'s per-rotor fits use.
STATED_SIGMA = FitOptions(noise_model="measured")


class FitCaseError(RotorIdError):
    """One case of :func:`fit_many` failed: ``index`` (0-based), ``rotor`` (its name), ``error`` (the original)."""

    def __init__(self, index: int, rotor: str, error: BaseException):
        self.index = index
        self.rotor = rotor
        self.error = error
        super().__init__(f"case {index} (rotor {rotor!r}): {type(error).__name__}: {error}")

    def __reduce__(self):
        return (FitCaseError, (self.index, self.rotor, self.error))


@dataclass(frozen=True)
class FitJob:
    """One task of :func:`fit_many`: a rotor, its data, the model to build for it and how to fit."""

    rotor: Rotor
    measured: MeasuredModes
    model: ModelSpec
    options: FitOptions


def _fit_case(job: FitJob) -> FitResult:
    """Build and fit one case (runs where the task runs)."""
    return fit_with(job.model.build(job.rotor), job.measured, None, job.options)


def _check_cases(cases: Sequence[tuple[Rotor, MeasuredModes]]) -> list[tuple[Rotor, MeasuredModes]]:
    out = []
    for i, case in enumerate(cases):
        try:
            rotor, measured = case
        except (TypeError, ValueError):
            raise TypeError(f"case {i} must be a (Rotor, MeasuredModes) pair, got {type(case).__name__}") from None
        if not isinstance(rotor, Rotor) or not isinstance(measured, MeasuredModes):
            raise TypeError(
                f"case {i} must be a (Rotor, MeasuredModes) pair, got ({type(rotor).__name__}, {type(measured).__name__})"
            )
        out.append((rotor, measured))
    return out


def fit_many(
    cases: Sequence[tuple[Rotor, MeasuredModes]],
    model: ModelSpec | str,
    *,
    fit_options: FitOptions = STATED_SIGMA,
    executor: Executor | None = None,
    workers: int | None = None,
    progress: bool = False,
) -> list[FitResult]:
    """Fit ``model`` to every ``(rotor, measured)`` case; results in input order.

    Parameters
    ----------
    cases: ``(Rotor, MeasuredModes)`` pairs.
    model: the :class:`~rotor_id.models.spec.ModelSpec` built for each case where it runs (a core
        model's name is shorthand for ``ModelSpec(name)``: the default mesh).
    fit_options: how every case is fitted (:class:`~rotor_id.fit.options.FitOptions`; default
        :data:`STATED_SIGMA`: the defaults on the file's stated sigma). Every parameter of the model
        varies from its default.
    executor: any :class:`concurrent.futures.Executor` to run the cases on (left open).
    workers: processes of a local pool made for this call (at most one per case);
        with neither ``executor`` nor ``workers`` the cases run in the calling process.
    progress: a tqdm bar on stderr as cases finish (default: nothing written).

    Returns
    -------
    list[FitResult]: one per case, in input order; the same floats for any executor.

    Raises
    ------
    FitCaseError: a case failed; names the lowest failing index, wraps the original error.
    InputError: an unknown model name (the valid ones listed), ``fit_options`` not FitOptions,
        ``workers`` not a positive integer, ``executor`` not an executor, or both given.
    """
    spec = as_model_spec(model)
    if not isinstance(fit_options, FitOptions):
        raise InputError(f"fit_options must be FitOptions (rotor_id.fit.FitOptions), got {type(fit_options).__name__}",
                         field="fit_options")
    checked = _check_cases(cases)
    jobs = [FitJob(rotor, measured, spec, fit_options) for rotor, measured in checked]
    outcomes = run_cases(_fit_case, jobs, executor=executor, workers=workers, progress=progress, desc="fit")
    if outcomes.failures:
        i = min(outcomes.failures)
        raise FitCaseError(i, checked[i][0].name, outcomes.failures[i]) from outcomes.failures[i]
    return outcomes.results


@dataclass(frozen=True)
class CalibrationJob:
    """One task of :func:`calibrate_many`: a joint calibration of ``model`` on ``rotors`` (with their
    ``measured`` modes) by ``objective``, and the held-out rotor with its data (or ``None``)."""

    rotors: tuple[Rotor, ...]
    measured: tuple[MeasuredModes, ...]
    model: ModelSpec
    objective: str
    per_rotor_values: tuple[float, ...] | None
    held_out: tuple[Rotor, MeasuredModes] | None


def calibrate_subset(job: CalibrationJob) -> tuple[JointResult, float | None]:
    """One joint calibration on a subset of rotors (runs where the task runs), and the held-out rotor's error.

    The models come from :data:`~rotor_id.models.spec.PROCESS_MODELS`, the process's one model cache:
    the tasks a process runs calibrate overlapping subsets of the same rotors (leave one out), and
    build each model once, as a serial loop over prebuilt models would; their solves are kept in
    :data:`_PROCESS_SOLVES` (the other subsets' tasks in this process solve the same points)."""
    models = [PROCESS_MODELS.get(job.model, r) for r in job.rotors]
    values = None if job.per_rotor_values is None else list(job.per_rotor_values)
    sub = calibrate(models, list(job.measured), job.objective, leave_one_out=False, per_rotor_values=values,
                    solve_cache=_PROCESS_SOLVES)
    if job.held_out is None:
        return sub, None
    rotor, data = job.held_out
    return sub, _held_out_error_pct(PROCESS_MODELS.get(job.model, rotor), data, sub.value)


#: The one per-process solve store: the solves of :func:`calibrate_subset`'s tasks in this process
#: (their models from :data:`~rotor_id.models.spec.PROCESS_MODELS`, so the same model object for the
#: same rotor). Per process because the tasks run on a process pool and a cache cannot travel with
#: them; results are the same with or without it (every solve from scratch); the least recently used
#: dropped beyond its size.
_PROCESS_SOLVES = SolveCache()


def _held_out_error_pct(model, measured: MeasuredModes, value: float) -> float:
    """Mean |error| % of a held-out rotor at ``value`` (clamped to its bounds), as :func:`calibrate` computes it."""
    spec = model.parameters[0]
    ev = ModalEvaluator(model, len(measured), (spec.name,))
    u = spec.to_internal(min(max(value, spec.lower), spec.upper))
    (lo,), (hi,) = ev.bounds()
    f = ev.frequencies([min(max(u, lo), hi)])
    f_meas = np.asarray(measured.frequencies_hz, float)
    return float(np.mean(np.abs(f - f_meas) / f_meas) * 100.0)


def _without(seq: Sequence | None, i: int) -> tuple | None:
    return None if seq is None else tuple(v for j, v in enumerate(seq) if j != i)


def calibrate_many(
    rotors: Sequence[Rotor],
    measured: Sequence[MeasuredModes],
    model: ModelSpec | str,
    objectives: Sequence[str] = ("lsq",),
    *,
    leave_one_out: bool = True,
    per_rotor_values: Sequence[float] | None = None,
    executor: Executor | None = None,
    workers: int | None = None,
    progress: bool = False,
) -> dict[str, JointResult]:
    """:func:`~rotor_id.fit.joint.calibrate` of ``model`` (a :class:`~rotor_id.models.spec.ModelSpec`, or a core
    model's name for ``ModelSpec(name)``) for each objective, its loops spread over an executor.

    The independent calibrations - per objective the one on all rotors and, with
    ``leave_one_out``, one without each rotor - are one task each (a task ships its
    rotors and measured modes and builds its models where it runs); for ``paper_rule``
    without ``per_rotor_values`` the per-rotor fits run first, through :func:`fit_many`.
    ``executor``, ``workers`` and ``progress`` as for :func:`fit_many`.

    Returns
    -------
    dict[str, JointResult]: objective -> the result, with ``leave_one_out`` as
    :func:`calibrate` gives it (rotor -> (value without it, its mean |error| % there)).
    The values and errors are :func:`calibrate`'s own; ``evaluations`` counts the
    calibration on all rotors only.
    """
    spec = as_model_spec(model)
    unknown = [o for o in objectives if o not in OBJECTIVES]
    if unknown:
        raise ValueError(f"objectives must be among {OBJECTIVES}, got {unknown}")
    rotors, measured = list(rotors), list(measured)
    if len(rotors) != len(measured):
        raise ValueError(f"{len(rotors)} rotors but {len(measured)} measured sets")
    with executor_scope(executor, workers) as pool:
        return _calibrate_on(pool, rotors, measured, spec, objectives, leave_one_out=leave_one_out,
                             per_rotor_values=per_rotor_values, progress=progress)


def _calibrate_on(pool: Executor | None, rotors: list[Rotor], measured: list[MeasuredModes], spec: ModelSpec,
                  objectives: Sequence[str], *, leave_one_out: bool, per_rotor_values: Sequence[float] | None,
                  progress: bool) -> dict[str, JointResult]:
    if "paper_rule" in objectives and per_rotor_values is None:
        fits = fit_many(list(zip(rotors, measured)), spec, fit_options=dataclasses.replace(STATED_SIGMA, per_mode=False),
                        executor=pool, progress=progress)
        per_rotor_values = [r.value for r in fits]
    jobs, keys = calibration_jobs(rotors, measured, spec, objectives, leave_one_out=leave_one_out,
                                  per_rotor_values=per_rotor_values)
    done = dict(zip(keys, map_cases(calibrate_subset, jobs, desc="calibrate", executor=pool, progress=progress)))
    return calibration_results(rotors, objectives, done, leave_one_out=leave_one_out)


def calibration_jobs(rotors: Sequence[Rotor], measured: Sequence[MeasuredModes], model: ModelSpec,
                     objectives: Sequence[str], *, leave_one_out: bool, per_rotor_values: Sequence[float] | None,
                     ) -> tuple[list[CalibrationJob], list[tuple[str, int | None]]]:
    """The tasks of :func:`calibrate_many` (each for :func:`calibrate_subset`) and their keys
    ``(objective, left-out index or None)``, for a caller that runs them with other tasks."""
    n = len(rotors)
    loo = leave_one_out and n > 1
    jobs, keys = [], []
    for objective in objectives:
        values = tuple(per_rotor_values) if objective == "paper_rule" and per_rotor_values is not None else None
        jobs.append(CalibrationJob(tuple(rotors), tuple(measured), model, objective, values, None))
        keys.append((objective, None))
        for i in range(n if loo else 0):
            jobs.append(CalibrationJob(_without(rotors, i), _without(measured, i), model, objective,
                                       _without(values, i), (rotors[i], measured[i])))
            keys.append((objective, i))
    return jobs, keys


def calibration_results(rotors: Sequence[Rotor], objectives: Sequence[str], done: dict, *,
                        leave_one_out: bool) -> dict[str, JointResult]:
    """:func:`calibrate_many`'s results from ``done``: key of :func:`calibration_jobs` -> the task's result."""
    n = len(rotors)
    loo = leave_one_out and n > 1
    out = {}
    for objective in objectives:
        full = done[(objective, None)][0]
        if loo:
            held = {rotors[i].name: (done[(objective, i)][0].value, done[(objective, i)][1]) for i in range(n)}
            full = dataclasses.replace(full, leave_one_out=held)
        out[objective] = full
    return out
