"""Refitting one candidate explanation: the extended model, the data it keeps, its fitted values.

Every refit is :func:`~rotor_id.fit.fit_rotor` on the one joint residual of frequencies and
(when given) shapes, with the diagnosis's amplitude sigma held fixed: the base parameter and the
form's free parameters vary, the form's held parameters stay at their stated values, every other
parameter of the extension at its neutral default. A set-aside mode leaves the data (its frequency
and its shape rows); the others are then paired by MAC where they have shapes, by order where
none has (:func:`~rotor_id.modal.shapes.pairing.mac_pairing`).

**One model per rotor.** A candidate whose mechanisms are all in the search's library (its
families) is fitted on the *library model* (the base model with every family at once,
:meth:`DiagnosisData.candidate_model`), the other mechanisms held at their neutral defaults, not
varied: every extension's defaults leave the model unchanged, so there it is the candidate's own
model (frequencies equal to 1.2e-10 or better, measured on every family of 225IIP and 450IVP at
its probe values; the fit varies the same parameters in the same order from the same starts).
Building a model per candidate extension set (0.05-0.3 s each) was most of a diagnosis's time:
the paper's 450IVP, 44 builds, 10.0 of 16.3 s CPU. The result is mapped back to the candidate's own model: ``all_values`` in the
order of ``parameter_names``, the names its own model would have (:func:`values_on` puts them on
any model holding them).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

from ..errors import RotorIdError
from ..modal.shapes import order_places
from ..fit.single import fit_rotor
from ..geometry import Rotor
from ..io.modes_csv import MeasuredModes
from ..io.shapes_csv import MeasuredShapes
from ..models.base import FEModel, ModelOptions
from ..models.extension_registry import extended_parameter_names
from ..models.extensions import EXTENSIONS
from ..models.spec import PROCESS_MODELS, ModelCache, ModelSpec
from ..modal.eigen import ModalResult, solve_modes
from ..modal.solve_cache import SolveCache
from .candidates import CandidateSpec, bound_neutral

__all__ = ["DIAGNOSIS_SOLVES", "CandidateFit", "DiagnosisData", "without_mode", "degrees_left", "fewest_free", "refit",
           "candidate_fit", "values_on"]

#: xtol, ftol and gtol of every candidate refit: the decisions compare chi-squares at the 0.1 level,
#: and the fit's relative change of chi-square at its end is below this (halves a diagnosis's time
#: against the 1e-10 of a user's fit, measured on 225IIP: 3.6 -> 1.9 s).
REFIT_TOLERANCE = 1e-6
#: Entries of a diagnosis's store of eigen-solves (:attr:`DiagnosisData.solves`): the paper's 315IIP with
#: its held-out folds makes 688 distinct solves.
DIAGNOSIS_SOLVES = 2048
@dataclass(frozen=True)
class CandidateFit:
    """One candidate explanation refitted.

    ``causes``: cause names; ``key``: the candidate with its forms (``CandidateSpec.key``);
    ``forms``: mechanism -> form name; ``estimates``: parameter name -> fitted SI value (the base
    parameter and the free ones); ``chi2``, ``dof`` of the joint residual; ``n_parameters`` fitted;
    ``excluded_modes``: labels set aside; ``errors_pct``: per kept mode; ``n_bounded``,
    ``n_interior``: the mechanisms' free parameters whose neutral value is on a bound / inside;
    ``rho_bounded``: correlation of two bounded ones (0 otherwise); ``all_values``: every parameter
    (SI) of the candidate's own model (the base model with its mechanisms), for predictions, named
    by ``parameter_names`` in that order (the fit may have run on the library model:
    :func:`values_on`); ``flags``: the fit's status flags.
    """

    causes: tuple[str, ...]
    estimates: dict[str, float]
    chi2: float
    dof: int
    n_parameters: int
    excluded_modes: tuple[int, ...]
    errors_pct: tuple[float, ...]
    mean_abs_error_pct: float
    key: str = "base"
    forms: dict[str, str] = field(default_factory=dict)
    n_bounded: int = 0
    n_interior: int = 0
    rho_bounded: float = 0.0
    all_values: tuple[float, ...] = ()
    flags: tuple[str, ...] = ()
    parameter_names: tuple[str, ...] = ()

    @property
    def p_value(self) -> float:
        from .statistics import noise_test

        return noise_test(self.chi2, self.dof)

    @property
    def aic(self) -> float:
        """``chi2 + 2 (parameters + set-aside modes)``: the information criterion the alternatives use."""
        return self.chi2 + 2.0 * (self.n_parameters + len(self.excluded_modes))


@dataclass(frozen=True, eq=False)
class DiagnosisData:
    """What every refit of one diagnosis shares: the rotor, the base model (``spec``: its name and
    the diagnosis's mesh options), the data, the amplitude sigma (label -> sigma per station, or
    ``None`` without shapes) and the cache its models come from (``models``: building the library
    model of every mechanism costs about 0.3 s, and a Monte-Carlo study diagnoses one rotor many
    times; default the process's :data:`~rotor_id.models.spec.PROCESS_MODELS`).

    ``places``: the 0-based elastic model mode of each measured mode when pairing by order (no
    shapes); by default label k is model mode k, a gap in the labels skipping a model mode
    (:func:`~rotor_id.modal.shapes.pairing.order_places`). A mode **held out** keeps the places of the
    others (it is still a bending mode, only unseen); a mode **set aside** as no bending mode moves
    the modes above it down by one.

    ``solves``: the eigen-solves every fit, linearisation and prediction of the diagnosis shares
    (:class:`~rotor_id.modal.solve_cache.SolveCache`, one per diagnosis, :func:`diagnose`'s; ``None``:
    each fit its own). A solve is a function of the model and the parameter values alone, and a
    diagnosis solves the same point again and again (the bounds of every one-parameter fit, the
    set-aside modes' linearisations at the same base value, a fold's refit started at the whole
    data's optimum): on the paper's 315IIP, 846 solves without it, 717 with it.
    """

    rotor: Rotor
    spec: ModelSpec
    measured: MeasuredModes
    shapes: MeasuredShapes | None
    shape_sigma: Mapping[int, np.ndarray] | None
    places: tuple[int, ...] | None = None
    models: ModelCache = PROCESS_MODELS
    solves: SolveCache | None = None

    def __post_init__(self) -> None:
        if self.places is None:
            object.__setattr__(self, "places", order_places(self.measured.labels))

    @property
    def base_model(self) -> str:
        """The base model's name."""
        return self.spec.name

    @property
    def options(self) -> ModelOptions:
        """The diagnosis's model options (its mesh)."""
        return self.spec.options

    def model(self, extensions: tuple[str, ...] = ()) -> FEModel:
        """The base model extended by ``extensions`` (order-independent), from :attr:`models`."""
        return self.models.get(self.spec.with_extensions(extensions), self.rotor)

    def candidate_model(self, extensions: Sequence[str], library: Sequence[str] = ()) -> tuple[FEModel, tuple[str, ...]]:
        """The model a candidate with mechanisms ``extensions`` is fitted on, and the parameter names
        of its own model (the base model with ``extensions``, not built here): the library model
        (``library``'s mechanisms) when it holds them all, else its own model (module docstring)."""
        own = self.spec.with_extensions(extensions).options.extensions
        names = extended_parameter_names(self.rotor, self.model().parameter_names, own)
        use = tuple(library) if own and set(own) <= set(library) else own
        return self.model(use), names

    def modes(self, model: FEModel, values: np.ndarray, n_modes: int) -> ModalResult:
        """The ``n_modes`` lowest elastic modes of ``model`` at ``values`` (SI, every parameter), from
        :attr:`solves` when given (:func:`~rotor_id.modal.eigen.solve_modes`'s result either way)."""
        if self.solves is None:
            return solve_modes(model, values, n_modes)
        return self.solves.modes(model, values, n_modes)

    @property
    def model_modes(self) -> tuple[int, ...] | None:
        """The explicit order pairing to pass to a fit: ``None`` with shapes (MAC pairs) or the default order."""
        if self.shapes is not None or self.places == order_places(self.measured.labels):
            return None
        return self.places

    def place_of(self, label: int) -> int:
        return self.places[list(self.measured.labels).index(label)]

    def without(self, label: int | None, *, held_out: bool = False) -> "DiagnosisData":
        """The same diagnosis with measured mode ``label`` left out (frequency and shape): set aside
        (the modes above move down a place), or ``held_out`` (the places are kept)."""
        if label is None:
            return self
        gone = self.place_of(label)
        places = [p for lab, p in zip(self.measured.labels, self.places) if lab != label]
        if not held_out:
            places = [p - 1 if p > gone else p for p in places]
        modes, shapes = without_mode(self.measured, self.shapes, label)
        sigma = None if self.shape_sigma is None else {k: v for k, v in self.shape_sigma.items() if k != label}
        return DiagnosisData(self.rotor, self.spec, modes, shapes, sigma, tuple(places), self.models, self.solves)


def without_mode(measured: MeasuredModes, shapes: MeasuredShapes | None, label: int) -> tuple[MeasuredModes, MeasuredShapes | None]:
    """``measured`` and ``shapes`` without the mode ``label`` (shapes ``None`` if none remain)."""
    keep = [i for i, lab in enumerate(measured.labels) if lab != label]
    modes = dataclasses.replace(measured, labels=tuple(measured.labels[i] for i in keep),
                                frequencies_hz=np.asarray(measured.frequencies_hz)[keep],
                                std_hz=np.asarray(measured.std_hz)[keep],
                                damping_ratio=np.asarray(measured.damping_ratio)[keep])
    if shapes is None:
        return modes, None
    idx = [i for i, lab in enumerate(shapes.labels) if lab != label and lab in modes.labels]
    if not idx:
        return modes, None
    std = None if shapes.amplitude_std is None else tuple(shapes.amplitude_std[i] for i in idx)
    return modes, dataclasses.replace(shapes, labels=tuple(shapes.labels[i] for i in idx),
                                      positions_m=tuple(shapes.positions_m[i] for i in idx),
                                      amplitudes=tuple(shapes.amplitudes[i] for i in idx), amplitude_std=std)


def degrees_left(data: DiagnosisData, excluded: int | None, n_free: int) -> int:
    """Degrees of freedom the noise test of a refit on ``data`` (mode ``excluded`` set aside, ``None``:
    none) keeps with ``n_free`` free mechanism parameters beside the base parameter: residual rows
    (each frequency; each shape station but one per mode, its scale) minus the parameters. A refit
    below 1 is not made (:func:`refit`), nor a linearisation only such refits would start from."""
    sub = data.without(excluded)
    n_rows = len(sub.measured) + (0 if sub.shapes is None else sum(a.size - 1 for a in sub.shapes.amplitudes))
    return n_rows - 1 - n_free


def fewest_free(rotor: Rotor, families: Sequence[str]) -> int | None:
    """The fewest free parameters of any form of ``families`` (``None``: no family)."""
    counts = [len(form.free) for name in families for form in EXTENSIONS[name].family(rotor).values()]
    return min(counts) if counts else None


def refit(data: DiagnosisData, spec: CandidateSpec, starts: Sequence[Mapping[str, float]] = (), *,
          good_below: float | None = None, tolerance: float = REFIT_TOLERANCE,
          library: Sequence[str] = ()) -> CandidateFit | None:
    """Fit the candidate ``spec`` from each start (name -> SI value of free parameters; the base
    fit's values when none): the best fit, or ``None`` when no fit succeeds or no degree of freedom
    would remain for the noise test. With ``good_below``, the starts after the first fit whose
    chi-square is below it by more than ``tolerance`` (relative) are not tried: a start that falls
    back to the neutral point reproduces the base's chi-square to rounding, below or above it by
    chance, and has not beaten it (measured: on benchmarks/bench_diagnosis.py --quick two cases,
    225IIP end body + core shear and 250IVP one loose end, turned on which side of the base's
    chi-square such a fit fell, to 1e-10). ``tolerance``: the fit's xtol, ftol and gtol.
    ``library``: the search's mechanisms; a candidate among them is fitted on their library model
    (module docstring)."""
    forms = [term.form_of(data.rotor) for term in spec.terms]
    if degrees_left(data, spec.excluded, sum(len(f.free) for f in forms)) < 1:  # before any model is asked for
        return None
    sub = data.without(spec.excluded)
    model, own_names = sub.candidate_model(spec.extensions, library)
    params = model.make_params()
    free: list[str] = [model.parameter_names[0]]
    for form in forms:
        for name, value in form.fixed.items():
            params[name].set(value=value)
        free.extend(p.name for p in model.parameters if p.name in form.free)
    for name in model.parameter_names:
        if name not in free:
            params[name].set(vary=False)
    best = None
    for start in (list(starts) or [{}]):
        trial = params.copy()
        for name in free:
            if name in start:
                spec_p = next(p for p in model.parameters if p.name == name)
                u = np.clip(spec_p.to_internal(float(start[name])), spec_p.to_internal(spec_p.lower),
                            spec_p.to_internal(spec_p.upper))
                trial[name].set(value=spec_p.from_internal(float(u)))
        try:
            res = fit_rotor(model, sub.measured, sub.shapes, params=trial, per_mode=False, tolerance=tolerance,
                            shape_sigma=sub.shape_sigma if sub.shapes is not None else None,
                            model_modes=sub.model_modes, solve_cache=sub.solves)
        except RotorIdError:
            continue
        if best is None or res.chi2 < best.chi2:
            best = res
        if good_below is not None and best.chi2 < good_below * (1.0 - tolerance):
            break
    if best is None:
        return None
    return candidate_fit(model, spec, best, free, own_names)


def candidate_fit(model: FEModel, spec: CandidateSpec, res, free: Sequence[str],
                  own_names: Sequence[str] | None = None) -> CandidateFit:
    """``res`` (a fit of ``model``, the parameters ``free`` varied) as the :class:`CandidateFit` of
    ``spec``; ``own_names``: the parameters of the candidate's own model (default ``model``'s), which
    its ``all_values`` keep, in that order."""
    names = model.parameter_names if own_names is None else tuple(own_names)
    index = [model.parameter_names.index(n) for n in names]
    specs = {p.name: p for p in model.parameters}
    mech = list(free[1:])
    bounded = [n for n in mech if bound_neutral(specs[n])]
    rho = 0.0
    if len(bounded) == 2 and res.correlation is not None:
        i, j = (list(res.parameters).index(n) for n in bounded)
        value = float(np.asarray(res.correlation)[i, j])
        rho = value if np.isfinite(value) else 0.0
    return CandidateFit(
        causes=spec.causes,
        estimates=dict(zip(res.parameters, (float(v) for v in res.values))),
        chi2=float(res.chi2),
        dof=int(res.dof),
        n_parameters=len(res.parameters),
        excluded_modes=() if spec.excluded is None else (spec.excluded,),
        errors_pct=tuple(float(e) for e in res.errors_pct),
        mean_abs_error_pct=float(res.mean_abs_error_pct),
        key=spec.key,
        forms={t.extension: t.form for t in spec.terms},
        n_bounded=len(bounded),
        n_interior=len(mech) - len(bounded),
        rho_bounded=rho,
        all_values=tuple(float(res.all_values[i]) for i in index),
        flags=tuple(res.flags),
        parameter_names=tuple(names),
    )


def values_on(model: FEModel, fit: CandidateFit) -> np.ndarray:
    """The parameter vector of ``model`` (shape (n_parameters,), SI) at ``fit``: its ``all_values`` by
    name, every other parameter of ``model`` at its neutral default; ``model`` must hold them all (the
    candidate's own model or the library model)."""
    values = model.default_values()
    for name, value in zip(fit.parameter_names, fit.all_values):
        values[model.parameter_names.index(name)] = value
    return values
