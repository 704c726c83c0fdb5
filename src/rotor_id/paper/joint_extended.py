"""A joint study of shared extended models on the paper's nine rotors: one value of each parameter for all rotors.

:func:`joint_extended_leave_one_out` asks whether a base model plus one extension, with **one
shared value of each of the two parameters** for all rotors, predicts a held-out rotor better
than the one-parameter joint fit (:func:`joint_lsq_leave_one_out`, :func:`rotor_id.fit.calibrate`
``lsq``) and the paper's Table 6 (:func:`table6_errors`). Numerics only; the summary that prints
it is :func:`rotor_id.paper.discrepancy_study.summary_section`.
"""

from __future__ import annotations

import time
from concurrent.futures import Executor
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from ..core_models import core_model
from ..errors import RotorIdError
from ..fit.engine import minimise
from ..fit.evaluation import ModalEvaluator
from ..fit.joint import calibrate, joint_problem
from ..fit.parameters import Parameters, parameters_for
from ..geometry import Rotor
from ..io.modes_csv import MeasuredModes
from ..models.spec import PROCESS_MODELS, ModelSpec, as_model_spec
from ..models.extensions import EXTENSIONS
from ..parallel import map_cases
from .tables import table6

__all__ = ["JointLOO", "joint_extended_leave_one_out", "joint_lsq_leave_one_out", "table6_errors"]


@dataclass(frozen=True)
class JointLOO:
    """Leave one rotor out with shared values of (base parameter, extension parameter).

    ``per_rotor``: rotor -> mean |error| % of that rotor predicted with the values fitted on the others;
    ``values``: rotor -> the shared values (SI) fitted without it; ``fit_seconds``: wall time.
    """

    base_model: str
    extension: str | None
    parameters: tuple[str, ...]
    per_rotor: dict[str, float]
    values: dict[str, dict[str, float]]
    fit_seconds: float

    @property
    def mean_pct(self) -> float:
        return float(np.mean(list(self.per_rotor.values())))


def _fit_shared(models, data, params: Parameters, starts_ext: Sequence[float | None], n_grid: int) -> np.ndarray:
    """Shared fit variables of several rotors (the engine's stacked weighted least squares).

    Starts: the best point of a ``n_grid`` grid of the base variable at each extension start.
    """
    problem = joint_problem(models, data, params)
    lo, hi = problem.lower, problem.upper
    grid = np.linspace(lo[0], hi[0], n_grid)
    starts = []
    for e in starts_ext:
        tail = [] if e is None else [float(np.clip(e, lo[1], hi[1]))]
        costs = []
        for g in grid:
            try:
                costs.append(problem.chi2(np.array([g, *tail])))
            except RotorIdError:
                costs.append(np.inf)
        starts.append(np.array([grid[int(np.argmin(costs))], *tail]))
    if len(starts[0]) == 1:  # one shared variable: the engine searches the whole range itself
        starts = starts[:1]
    return minimise(problem, starts, basis="residual").best.u


@dataclass(frozen=True)
class _LooJob:
    """One task of :func:`_extended_loo_case`: rotor ``i`` of ``rotors`` held out, the ``varied`` parameters of
    ``model`` shared (``fixed``: held values), from ``starts`` (fit variables) and a grid of ``n_grid``."""

    rotors: tuple[Rotor, ...]
    data: tuple[MeasuredModes, ...]
    i: int
    model: ModelSpec
    varied: tuple[str, ...]
    fixed: dict[str, float] | None
    starts: tuple
    n_grid: int


def _extended_loo_case(job: _LooJob) -> tuple[dict[str, float], float]:
    """Rotor ``i`` held out: the shared values fitted on the others, and its mean |error| % with them
    (the models from the process's :data:`~rotor_id.models.spec.PROCESS_MODELS`)."""
    rotors, data, i, varied, fixed, starts, n_grid = job.rotors, job.data, job.i, job.varied, job.fixed, list(job.starts), job.n_grid
    models = [PROCESS_MODELS.get(job.model, r) for r in rotors]
    train = [j for j in range(len(rotors)) if j != i]
    params = parameters_for(models[0])
    for p in params.values():
        p.vary = p.name in varied
    for name, v in (fixed or {}).items():
        params[name].set(value=v)
    u = _fit_shared([models[j] for j in train], [data[j] for j in train], params, starts, n_grid)
    ev = ModalEvaluator(models[i], len(data[i]), varied, fixed)
    lo_i, hi_i = ev.bounds()
    f = ev.frequencies(np.clip(u, lo_i, hi_i))
    f_meas = np.asarray(data[i].frequencies_hz, float)
    values = {n: s.from_internal(x) for n, s, x in zip(varied, ev.specs, u)}
    return values, float(np.mean(np.abs(f - f_meas) / f_meas) * 100.0)


def joint_extended_leave_one_out(
    model: ModelSpec | str,
    extension: str | None,
    rotors: Sequence[Rotor],
    measured: Mapping[str, MeasuredModes],
    *,
    hold_extension_at: float | None = None,
    n_grid: int = 9,
    executor: Executor | None = None,
    workers: int | None = None,
    progress: bool = False,
) -> JointLOO:
    """For each rotor, fit the shared (base, extension) values on the others and predict it (``model``: the
    base model, a :class:`~rotor_id.models.spec.ModelSpec` or a core model's name; ``extension`` added to it).

    The fit is the package's engine (:func:`rotor_id.fit.joint.joint_problem`, one frequency
    block per rotor, :func:`rotor_id.fit.engine.minimise`) over the fit variables of both
    parameters (log10 for log-scale ones); starts: the best point of a base-variable grid at
    the extension's neutral value and at its probe value. The shared
    extension value is kept within every rotor's bounds. ``extension=None`` or
    ``hold_extension_at`` (extension parameter fixed there) fits the base parameter only.
    One held-out rotor per task (:func:`rotor_id.parallel.map_cases`: ``executor``,
    ``workers``, ``progress`` as there); the same numbers for any executor.
    """
    t0 = time.perf_counter()
    spec = as_model_spec(model).with_extensions(() if extension is None else (extension,))
    base_model = spec.name
    models = [PROCESS_MODELS.get(spec, r) for r in rotors]
    data = [measured[r.name] for r in rotors]
    names = models[0].parameter_names
    fixed = None
    if extension is not None and hold_extension_at is not None:
        varied, fixed = names[:1], {names[1]: float(hold_extension_at)}
        starts: list = [None]
    else:
        varied = names
        if extension is None:
            starts = [None]
        else:
            p_spec = models[0].parameters[1]
            probe = EXTENSIONS[extension].probe_values(rotors[0])[0] if not extension.startswith("end_mass") else None
            starts = [p_spec.to_internal(p_spec.default)]
            if probe is not None:
                starts.append(p_spec.to_internal(probe))
            else:  # end mass: a probe as a fraction of each rotor's mass means nothing shared; use a small share of the bound
                starts.append(0.25 * min(m.parameters[1].upper for m in models))
    rotors = list(rotors)
    jobs = [_LooJob(tuple(rotors), tuple(data), i, spec, tuple(varied), fixed, tuple(starts), n_grid)
            for i in range(len(rotors))]
    held = map_cases(_extended_loo_case, jobs, executor=executor, workers=workers, progress=progress,
                     desc=f"{base_model} + {extension or 'nothing'}")
    per_rotor = {r.name: err for r, (_, err) in zip(rotors, held)}
    values = {r.name: vals for r, (vals, _) in zip(rotors, held)}
    return JointLOO(base_model, extension, tuple(varied), per_rotor, values, time.perf_counter() - t0)


def joint_lsq_leave_one_out(model: ModelSpec | str, rotors: Sequence[Rotor],
                            measured: Mapping[str, MeasuredModes]) -> dict[str, float]:
    """The one-parameter joint least-squares leave-one-out of :func:`rotor_id.fit.calibrate` (rotor -> mean |error| %)."""
    spec = as_model_spec(model)
    res = calibrate([spec.build(r) for r in rotors], [measured[r.name] for r in rotors], "lsq")
    return {k: float(v[1]) for k, v in res.leave_one_out.items()}


def table6_errors(base_model: str) -> dict[str, float]:
    """The paper's Table 6 (parameter fixed at its Table 5 average), rotor -> mean |error| %."""
    return {k: float(getattr(v, core_model(base_model).paper_error_column)) for k, v in table6().items()}
