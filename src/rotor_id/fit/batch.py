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
import functools
import inspect
from concurrent.futures import Executor
from typing import Any, Mapping, Sequence

import numpy as np

from ..errors import RotorIdError
from ..geometry import Rotor
from ..measured import MeasuredModes
from ..models import MODEL_NAMES, build_model
from ..models.base import ModelOptions
from ..parallel import executor_scope, map_cases, run_cases
from ..modal.solve_cache import SolveCache
from .evaluation import ModalEvaluator
from .joint import OBJECTIVES, calibrate
from .joint_result import JointResult
from .parameters import unknown_names_error
from .result import FitResult
from .single import fit_rotor

__all__ = ["fit_many", "calibrate_many", "model_for", "FitCaseError", "calibration_jobs", "calibration_results",
           "calibrate_subset"]


class FitCaseError(RotorIdError):
    """One case of :func:`fit_many` failed: ``index`` (0-based), ``rotor`` (its name), ``error`` (the original)."""

    def __init__(self, index: int, rotor: str, error: BaseException):
        self.index = index
        self.rotor = rotor
        self.error = error
        super().__init__(f"case {index} (rotor {rotor!r}): {type(error).__name__}: {error}")

    def __reduce__(self):
        return (FitCaseError, (self.index, self.rotor, self.error))


def _fit_case(job: tuple[Rotor, MeasuredModes, str, ModelOptions | None, Mapping[str, Any]]) -> FitResult:
    """Build and fit one case (runs where the task runs)."""
    rotor, measured, model_name, options, fit_kwargs = job
    return fit_rotor(build_model(rotor, model_name, options), measured, **fit_kwargs)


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


#: fit_rotor keywords fit_many cannot pass (it builds each case's model and data itself).
_NOT_PASSABLE = ("model", "measured", "shapes")


def _check_fit_kwargs(model_name: str, fit_kwargs: Mapping[str, Any] | None) -> dict[str, Any]:
    """Checked model name and fit_rotor keywords (InputError listing the valid names)."""
    if model_name not in MODEL_NAMES:
        raise unknown_names_error("model", [model_name], MODEL_NAMES, argument="model_name")
    kwargs = dict(fit_kwargs or {})
    valid = [n for n in inspect.signature(fit_rotor).parameters if n not in _NOT_PASSABLE]
    unknown = [k for k in kwargs if k not in valid]
    if unknown:
        raise unknown_names_error("fit_rotor keyword", unknown, valid, argument="fit_kwargs")
    return kwargs


def fit_many(
    cases: Sequence[tuple[Rotor, MeasuredModes]],
    model_name: str,
    *,
    executor: Executor | None = None,
    workers: int | None = None,
    progress: bool = False,
    options: ModelOptions | None = None,
    fit_kwargs: Mapping[str, Any] | None = None,
) -> list[FitResult]:
    """Fit ``model_name`` to every ``(rotor, measured)`` case; results in input order.

    Parameters
    ----------
    cases: ``(Rotor, MeasuredModes)`` pairs.
    model_name: a :data:`~rotor_id.models.MODEL_NAMES` entry, built per case with ``options``.
    executor: any :class:`concurrent.futures.Executor` to run the cases on (left open).
    workers: processes of a local pool made for this call (at most one per case);
        with neither ``executor`` nor ``workers`` the cases run in the calling process.
    progress: a tqdm bar on stderr as cases finish (default: nothing written).
    options: :class:`~rotor_id.models.base.ModelOptions` for every case's model (default mesh when ``None``).
    fit_kwargs: keyword arguments of :func:`~rotor_id.fit.single.fit_rotor` (e.g. ``solver``, ``varied``).

    Returns
    -------
    list[FitResult]: one per case, in input order; the same floats for any executor.

    Raises
    ------
    FitCaseError: a case failed; names the lowest failing index, wraps the original error.
    InputError: ``workers`` not a positive integer, ``executor`` not an executor, or both given.
    """
    checked = _check_cases(cases)
    kwargs = _check_fit_kwargs(model_name, fit_kwargs)
    jobs = [(rotor, measured, model_name, options, kwargs) for rotor, measured in checked]
    outcomes = run_cases(_fit_case, jobs, executor=executor, workers=workers, progress=progress, desc="fit")
    if outcomes.failures:
        i = min(outcomes.failures)
        raise FitCaseError(i, checked[i][0].name, outcomes.failures[i]) from outcomes.failures[i]
    return outcomes.results


@functools.lru_cache(maxsize=128)
def model_for(rotor: Rotor, model_name: str, options: ModelOptions | None = None):
    """``build_model(rotor, model_name, options)``, kept per process for the next task of the same rotor.

    Tasks that calibrate on overlapping subsets of the same rotors (leave one out) build each
    model once per process, as a serial loop over prebuilt models would (a model is immutable).
    """
    return build_model(rotor, model_name, options)


def calibrate_subset(job: tuple) -> tuple[JointResult, float | None]:
    """One joint calibration on a subset of rotors (runs where the task runs), and the held-out rotor's error."""
    rotors, measured, model_name, options, objective, per_rotor_values, held_out = job
    models = [model_for(r, model_name, options) for r in rotors]
    # the other subsets' tasks in this process solve the same points
    sub = calibrate(models, measured, objective, leave_one_out=False, per_rotor_values=per_rotor_values,
                    solve_cache=_PROCESS_SOLVES)
    if held_out is None:
        return sub, None
    rotor, data = held_out
    return sub, _held_out_error_pct(model_for(rotor, model_name, options), data, sub.value)


#: The one per-process solve store: the solves of :func:`calibrate_subset`'s tasks in this process
#: (their models from :func:`model_for`, so the same model object for the same rotor). Per process
#: because the tasks run on a process pool and a cache cannot travel with them; results are the same
#: with or without it (every solve from scratch); the least recently used dropped beyond its size.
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


def _without(seq: Sequence | None, i: int) -> list | None:
    return None if seq is None else [v for j, v in enumerate(seq) if j != i]


def calibrate_many(
    rotors: Sequence[Rotor],
    measured: Sequence[MeasuredModes],
    model_name: str,
    objectives: Sequence[str] = ("lsq",),
    *,
    leave_one_out: bool = True,
    per_rotor_values: Sequence[float] | None = None,
    options: ModelOptions | None = None,
    executor: Executor | None = None,
    workers: int | None = None,
    progress: bool = False,
) -> dict[str, JointResult]:
    """:func:`~rotor_id.fit.joint.calibrate` of ``model_name`` for each objective, its loops spread over an executor.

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
    unknown = [o for o in objectives if o not in OBJECTIVES]
    if unknown:
        raise ValueError(f"objectives must be among {OBJECTIVES}, got {unknown}")
    rotors, measured = list(rotors), list(measured)
    if len(rotors) != len(measured):
        raise ValueError(f"{len(rotors)} rotors but {len(measured)} measured sets")
    with executor_scope(executor, workers) as pool:
        return _calibrate_on(pool, rotors, measured, model_name, objectives, leave_one_out=leave_one_out,
                             per_rotor_values=per_rotor_values, options=options, progress=progress)


def _calibrate_on(pool, rotors, measured, model_name, objectives, *, leave_one_out, per_rotor_values, options, progress):
    run = dict(executor=pool, progress=progress)
    if "paper_rule" in objectives and per_rotor_values is None:
        fits = fit_many(list(zip(rotors, measured)), model_name, options=options, fit_kwargs={"per_mode": False}, **run)
        per_rotor_values = [r.value for r in fits]
    jobs, keys = calibration_jobs(rotors, measured, model_name, objectives, leave_one_out=leave_one_out,
                                  per_rotor_values=per_rotor_values, options=options)
    done = dict(zip(keys, map_cases(calibrate_subset, jobs, desc="calibrate", **run)))
    return calibration_results(rotors, objectives, done, leave_one_out=leave_one_out)


def calibration_jobs(rotors: Sequence[Rotor], measured: Sequence[MeasuredModes], model_name: str,
                     objectives: Sequence[str], *, leave_one_out: bool, per_rotor_values: Sequence[float] | None,
                     options: ModelOptions | None) -> tuple[list[tuple], list[tuple[str, int | None]]]:
    """The tasks of :func:`calibrate_many` (each for :func:`calibrate_subset`) and their keys
    ``(objective, left-out index or None)``, for a caller that runs them with other tasks."""
    n = len(rotors)
    loo = leave_one_out and n > 1
    jobs, keys = [], []
    for objective in objectives:
        values = per_rotor_values if objective == "paper_rule" else None
        jobs.append((rotors, measured, model_name, options, objective, values, None))
        keys.append((objective, None))
        for i in range(n if loo else 0):
            jobs.append((_without(rotors, i), _without(measured, i), model_name, options, objective,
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
