"""Fitting many rotors in parallel: one (Rotor, MeasuredModes) case per task.

:func:`fit_many` spreads the cases over worker processes
(:class:`concurrent.futures.ProcessPoolExecutor`); every worker builds its
own model of each case (compiled CasADi functions are not shipped between
processes), fits it with :func:`~rotor_id.fit.single.fit_rotor`, and sends
back the :class:`~rotor_id.fit.result.FitResult`. Results come back in input
order.

Determinism: a case's result depends only on that case. Every fit, in a
worker or in-process (``workers=1`` runs in the calling process, no pool),
runs with BLAS limited to one thread, so the floats are the same whatever
``workers`` is. (Models above :data:`~rotor_id.modal.eigen.DENSE_MAX_DOF`
DOFs use ARPACK, whose random start vector depends on the process's call
history; there agreement is to the solver's tolerance, not bit for bit.
Default meshes of the paper's rotors are well below that size.)

Errors: if any case raises, the whole call raises :class:`FitCaseError`
naming the lowest failing case index (the same index whatever ``workers``),
with the original exception as ``error`` and ``__cause__``. Once a case has
failed, cases after it that have not started are cancelled.

Progress: with ``progress=True`` a plain-text line ``"\\r fitted k/n"`` on
stderr, ended by a newline; ``progress=False`` writes nothing.
"""

from __future__ import annotations

import inspect
import os
import sys
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any, Mapping, Sequence

from threadpoolctl import threadpool_limits

from ..errors import InputError, RotorIdError
from ..geometry import Rotor
from ..io.modes_csv import MeasuredModes
from ..models import MODEL_NAMES, build_model
from ..models.base import ModelOptions
from .parameters import unknown_names_error
from .result import FitResult
from .single import fit_rotor

__all__ = ["fit_many", "FitCaseError"]


class FitCaseError(RotorIdError):
    """One case of :func:`fit_many` failed: ``index`` (0-based), ``rotor`` (its name), ``error`` (the original)."""

    def __init__(self, index: int, rotor: str, error: BaseException):
        self.index = index
        self.rotor = rotor
        self.error = error
        super().__init__(f"case {index} (rotor {rotor!r}): {type(error).__name__}: {error}")

    def __reduce__(self):
        return (FitCaseError, (self.index, self.rotor, self.error))


def _fit_case(rotor: Rotor, measured: MeasuredModes, model_name: str, options: ModelOptions | None, fit_kwargs: Mapping[str, Any]) -> tuple[bool, Any]:
    """Build and fit one case; ``(True, FitResult)`` or ``(False, exception)`` (never raises)."""
    try:
        with threadpool_limits(limits=1, user_api="blas"):
            model = build_model(rotor, model_name, options)
            return True, fit_rotor(model, measured, **fit_kwargs)
    except Exception as err:  # reported by the caller, with the case index
        return False, err


class _Progress:
    def __init__(self, n: int, enabled: bool):
        self.n, self.k, self.enabled = n, 0, enabled
        self._write()

    def _write(self) -> None:
        if self.enabled:
            sys.stderr.write(f"\r fitted {self.k}/{self.n}")
            sys.stderr.flush()

    def step(self) -> None:
        self.k += 1
        self._write()

    def close(self) -> None:
        if self.enabled:
            sys.stderr.write("\n")
            sys.stderr.flush()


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
    workers: int | None = None,
    progress: bool = True,
    options: ModelOptions | None = None,
    fit_kwargs: Mapping[str, Any] | None = None,
) -> list[FitResult]:
    """Fit ``model_name`` to every ``(rotor, measured)`` case, in parallel; results in input order.

    Parameters
    ----------
    cases: ``(Rotor, MeasuredModes)`` pairs.
    model_name: a :data:`~rotor_id.models.MODEL_NAMES` entry, built per case with ``options``.
    workers: processes to use (default ``os.cpu_count()``, at most one per case);
        ``1`` fits in the calling process.
    progress: write ``"\\r fitted k/n"`` to stderr as cases finish.
    options: :class:`~rotor_id.models.base.ModelOptions` for every case's model (default mesh when ``None``).
    fit_kwargs: keyword arguments of :func:`~rotor_id.fit.single.fit_rotor` (e.g. ``solver``, ``varied``).

    Raises
    ------
    FitCaseError: a case failed; names the lowest failing index, wraps the original error.
    """
    checked = _check_cases(cases)
    kwargs = _check_fit_kwargs(model_name, fit_kwargs)
    n = len(checked)
    if workers is None:
        workers = os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError(f"workers must be a positive integer, got {workers!r}", field="workers")
    if n == 0:
        return []
    workers = min(workers, n)
    results: list[Any] = [None] * n
    failures: dict[int, BaseException] = {}
    bar = _Progress(n, progress)
    try:
        if workers == 1:
            for i, (rotor, measured) in enumerate(checked):
                ok, value = _fit_case(rotor, measured, model_name, options, kwargs)
                bar.step()
                if not ok:
                    failures[i] = value
                    break  # later cases cannot change the lowest failing index
                results[i] = value
        else:
            with ProcessPoolExecutor(max_workers=workers) as pool:
                pending: dict[Future, int] = {
                    pool.submit(_fit_case, rotor, measured, model_name, options, kwargs): i
                    for i, (rotor, measured) in enumerate(checked)
                }
                while pending:
                    done, _ = wait(pending, return_when=FIRST_COMPLETED)
                    for fut in done:
                        i = pending.pop(fut)
                        if fut.cancelled():
                            continue
                        try:
                            ok, value = fut.result()
                        except Exception as err:  # e.g. a worker died, or an error that does not unpickle
                            ok, value = False, err
                        bar.step()
                        if ok:
                            results[i] = value
                            continue
                        failures[i] = value
                        for other, j in list(pending.items()):  # only a lower index can still matter
                            if j > i and other.cancel():
                                del pending[other]
    finally:
        bar.close()
    if failures:
        i = min(failures)
        raise FitCaseError(i, checked[i][0].name, failures[i]) from failures[i]
    return results
