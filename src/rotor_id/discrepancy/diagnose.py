"""Diagnosis: is the base model consistent with the data, and if not, which mechanism is missing?

:func:`diagnose` tests a base core model against one rotor's measured frequencies (and mode
shapes, when given) and, on a discrepancy, searches a library of candidate explanations: every
registered mechanism (:data:`~rotor_id.models.extensions.EXTENSIONS`: added end bodies at either
end, contact lost over part of the stack, interface rotation, core shear and mass, the shaft's
modulus, and errors of the drawing's geometry) in each of its forms, a measured frequency set
aside as no bending mode, pairs of mechanisms and a set-aside mode with a mechanism. The search
and the decision are :mod:`rotor_id.discrepancy.selection` (screening from the sensitivities:
:mod:`~rotor_id.discrepancy.screening`; the tests: :mod:`~rotor_id.discrepancy.statistics`);
the held-out gain is nested (:mod:`~rotor_id.discrepancy.heldout`).

The verdict is ``"consistent"`` when the base fit passes the noise test (its false-alarm rate
on noise-only data is bounded by :data:`ALPHA`, plus what the model's own discretisation adds),
else ``"discrepancy"`` with the ``causes`` chosen, the ``alternatives`` the data cannot tell from
them, and ``("unexplained",)`` with the ``closest`` candidate named when nothing in the library
brings the residuals within the noise.

**With measured shapes** every fit minimises the joint residual of frequencies and shapes, with
one amplitude noise for all: under the budget with the file's ``amplitude_std``, the shapes' budget's
covariance per mode (:meth:`~rotor_id.budget.ShapeErrorBudget.as_noise`: measurement and
repeatability per station, each model part a rank-one term; from the budgeted base fit, as the
frequencies'); under ``"measured"`` the file's ``amplitude_std``; without it, estimated once
(:func:`~rotor_id.modal.shapes.sigma.amplitude_sigma`) at the frequency-only base fit. The noise
test and the likelihood-ratio tests count both parts. With an estimated sigma the shape
chi-square at the base equals its dof by construction, so the shape part then tests only the
relative fit between candidates. A mode whose shape matches a model mode (MAC >= 0.9) is never
set aside; one without shape rows while the others have them is the prime suspect. MAC and
COMAC (:func:`~rotor_id.modal.shapes.compare_shapes`) are computed on the model and mesh
the diagnosis used, at the base fit.

**The frequencies' sigma** is, by default (``noise_model="budget"``), the error budget's total per
mode (:mod:`rotor_id.budget`: measurement, repeatability, discretisation, model form, geometry;
``docs/error_budget.md``), computed once by the budgeted base fit
(:func:`rotor_id.fit.budgeted.fit_rotor` on the base model at the default mesh, as ``rotor-id fit``
does) and then held fixed for every fit of the diagnosis; ``noise_model="measured"`` uses the
file's ``std_hz`` (1 % where empty), the behaviour before the budget. The diagnosis says which
(``sigma_basis``, ``noise_model``) and carries the budget (``error_budget``).

**Naming rules** (:mod:`~rotor_id.discrepancy.selection`): a geometry error inside the rotor
file's ``[uncertainty]`` tolerances is no cause (:mod:`~rotor_id.discrepancy.tolerance`; listed in
``within_tolerance``); a one-sided mechanism on a mirror-symmetric rotor has its side
``undetermined`` unless the shapes tell the ends apart (:mod:`~rotor_id.discrepancy.sides`;
``sides``); a measured mode is set aside only when its shape matches no model mode or, without
its shape, when no single mechanism explains the data (``spurious_rule`` says which).
"""

from __future__ import annotations

from concurrent.futures import Executor
from dataclasses import dataclass, field, replace
from typing import Sequence

import numpy as np

from ..errors import InputError
from ..fit.parameters import unknown_names_error
from ..fit.budgeted import check_noise_model, fit_rotor as budgeted_fit, with_sigma
from ..fit.single import EXTRA_PAIRING_MODES, fit_rotor
from ..budget.budget import ErrorBudget
from ..budget.compute import budget_models
from ..budget.shape_budget import ShapeErrorBudget
from ..geometry import Rotor
from ..io.json_out import finite_or_none
from ..io.modes_csv import MeasuredModes
from ..io.shapes_csv import MeasuredShapes
from ..modal.eigen import solve_modes
from ..modal.solve_cache import SolveCache
from ..modal.shapes import (ShapeComparison, compare_shapes, estimated_sigma, given_sigma, mac_pairing, order_places,
                            shape_pairing_map)
from ..models.base import FEModel
from ..models.spec import PROCESS_MODELS, ModelCache, ModelSpec, as_model_spec
from ..models.extensions import EXTENSIONS
from .candidates import SPURIOUS, kind_of
from .heldout import HeldOut, nested_heldout
from .mesh import MESH_REFINEMENT, diagnosis_options
from .refit import DIAGNOSIS_SOLVES, CandidateFit, DiagnosisData
from .selection import ALTERNATIVE_DELTA_AIC, MAC_BENDING, Selection, select
from .tolerance import ToleranceTest
from .statistics import ALPHA, noise_test

__all__ = [
    "ALPHA",
    "ALTERNATIVE_DELTA_AIC",
    "MAC_BENDING",
    "SPURIOUS",
    "MESH_REFINEMENT",
    "CandidateFit",
    "Diagnosis",
    "diagnose",
    "diagnosis_options",
    "noise_test",
]



@dataclass(frozen=True, eq=False)
class Diagnosis:
    """The verdict on one rotor's data and the evidence behind it.

    Attributes
    ----------
    rotor, base_model: names.
    verdict: ``"consistent"`` or ``"discrepancy"``.
    causes: chosen mechanism names (empty when consistent; ``["unexplained"]`` when no candidate passes).
    alternatives: other cause sets ("+"-joined) that explain the data as well (AIC within
        :data:`ALTERNATIVE_DELTA_AIC`, :mod:`~rotor_id.discrepancy.selection`).
    closest: when ``causes`` is ``("unexplained",)``, the best failing candidate ("+"-joined), else ``None``.
    forms: mechanism -> the form of its family that was chosen (e.g. ``contact_profile: loose_ends``).
    estimates: name -> SI value for the base parameter and the causes' parameters.
    excluded_modes: measured mode labels set aside as spurious.
    base: the base fit as a :class:`CandidateFit`; ``chosen``: the chosen one (the base when consistent;
        the closest candidate when unexplained, whose estimates are then not reported as ``estimates``).
    base_p_value: the noise test's upper-tail probability for the base fit.
    residuals_sigma: base weighted residuals per mode, (f_model - f_meas)/sigma.
    per_mode_values: per measured mode, the base parameter values reproducing its frequency alone
        (the modes paired as at the base fit).
    screening_order: mechanism names by their predicted chi-square drop, best first
        (:mod:`~rotor_id.discrepancy.screening`); ``screening_drops`` the predictions.
    spurious_allowed: measured labels the shapes allowed to be set aside (all without shapes).
    candidates: every refitted candidate, best chi-square first.
    error_before_pct, error_after_pct: mean |error| of the base and the chosen model
        (the chosen one over the modes it keeps).
    heldout_error_before_pct, heldout_error_after_pct: mean |error| of each mode predicted
        by a diagnosis of the other modes, the whole selection repeated without it (nested,
        :mod:`~rotor_id.discrepancy.heldout`; NaN when not computed); ``heldout``: the per-mode detail.
    noise_model: how the standard deviations were obtained (a sentence); ``sigma_basis``:
        ``"budget"`` (the error budget's total per mode, ``error_budget`` the budget) or ``"measured"``
        (the file's ``std_hz``).
    within_tolerance: (geometry cause, fitted change in stated standard uncertainties) of each
        candidate not named because its change lies within the rotor file's ``[uncertainty]`` tolerance.
    sides: mechanism (without its side) -> ``"undetermined"`` where the data cannot tell the ends apart.
    spurious_rule: why the set-aside mode is no bending mode (``None`` when none is set aside).
    tolerance_test: the base's noise test with the drawing free within the rotor file's
        ``[uncertainty]`` table (:func:`~rotor_id.discrepancy.tolerance.tolerance_prior_test`;
        ``None`` without the table or when the base passed the plain test); ``consistent`` when it passes.
    notes: sentences on what could not be done or concluded.
    base_flags: the base fit's status flags (:data:`rotor_id.fit.result.FLAGS`), so no
        number comes without its status.
    uses_shapes: whether measured shapes entered every fit (module docstring);
        ``shape_sigma_basis`` where their sigma came from (as ``FitResult.shape_sigma_basis``:
        ``"budget"``, ``"amplitude_std"`` or ``"estimated_at_frequency_fit"``), ``None`` without shapes;
        ``shape_error_budget`` the shapes' budget whose total was their sigma (``"budget"``), else ``None``.
    shape_comparison: MAC per mode and COMAC per station of the measured shapes against the
        base model at the base fit, on the mesh the diagnosis used
        (:class:`~rotor_id.modal.shapes.ShapeComparison`); ``None`` without shapes.
    """

    rotor: str
    base_model: str
    verdict: str
    causes: tuple[str, ...]
    alternatives: tuple[str, ...]
    estimates: dict[str, float]
    excluded_modes: tuple[int, ...]
    base: CandidateFit
    chosen: CandidateFit
    base_p_value: float
    residuals_sigma: tuple[float, ...]
    per_mode_values: tuple[tuple[float, ...], ...]
    screening_order: tuple[str, ...]
    candidates: tuple[CandidateFit, ...]
    error_before_pct: float
    error_after_pct: float
    heldout_error_before_pct: float
    heldout_error_after_pct: float
    noise_model: str
    closest: str | None = None
    forms: dict[str, str] = field(default_factory=dict)
    screening_drops: tuple[float, ...] = ()
    spurious_allowed: tuple[int, ...] = ()
    heldout: HeldOut | None = None
    notes: tuple[str, ...] = field(default=())
    base_flags: tuple[str, ...] = field(default=())
    uses_shapes: bool = False
    shape_sigma_basis: str | None = None
    shape_comparison: ShapeComparison | None = None
    sigma_basis: str = "measured"
    error_budget: ErrorBudget | None = None
    shape_error_budget: ShapeErrorBudget | None = None
    within_tolerance: tuple[tuple[str, float], ...] = ()
    sides: dict[str, str] = field(default_factory=dict)
    spurious_rule: str | None = None
    tolerance_test: ToleranceTest | None = None

    def to_dict(self) -> dict:
        num = finite_or_none

        def cand(c: CandidateFit) -> dict:
            return {"causes": list(c.causes), "key": c.key, "forms": dict(c.forms),
                    "estimates": {k: num(v) for k, v in c.estimates.items()},
                    "chi2": num(c.chi2), "dof": c.dof, "p_value": num(c.p_value),
                    "excluded_modes": list(c.excluded_modes), "errors_pct": [num(e) for e in c.errors_pct],
                    "mean_abs_error_pct": num(c.mean_abs_error_pct)}

        return {
            "rotor": self.rotor,
            "base_model": self.base_model,
            "verdict": self.verdict,
            "causes": list(self.causes),
            "alternatives": list(self.alternatives),
            "closest": self.closest,
            "kinds": {c: kind_of(c) for c in self.causes if c != "unexplained"},
            "forms": dict(self.forms),
            "estimates": {k: num(v) for k, v in self.estimates.items()},
            "excluded_modes": list(self.excluded_modes),
            "base_p_value": num(self.base_p_value),
            "alpha": ALPHA,
            "residuals_sigma": [num(r) for r in self.residuals_sigma],
            "per_mode_values": [[num(v) for v in vals] for vals in self.per_mode_values],
            "screening_order": list(self.screening_order),
            "screening_drops": [num(d) for d in self.screening_drops],
            "spurious_allowed": list(self.spurious_allowed),
            "base": cand(self.base),
            "chosen": cand(self.chosen),
            "candidates": [cand(c) for c in self.candidates],
            "error_before_pct": num(self.error_before_pct),
            "error_after_pct": num(self.error_after_pct),
            "heldout_error_before_pct": num(self.heldout_error_before_pct),
            "heldout_error_after_pct": num(self.heldout_error_after_pct),
            "heldout": None if self.heldout is None else {
                "labels": list(self.heldout.labels), "fold_causes": [list(c) for c in self.heldout.fold_causes],
                "errors_before_pct": [num(e) for e in self.heldout.errors_before_pct],
                "errors_after_pct": [num(e) for e in self.heldout.errors_after_pct]},
            "noise_model": self.noise_model,
            "sigma_basis": self.sigma_basis,
            "error_budget": None if self.error_budget is None else self.error_budget.to_dict(),
            "shape_error_budget": None if self.shape_error_budget is None else self.shape_error_budget.to_dict(),
            "within_tolerance": [{"cause": c, "change_sd": num(sd)} for c, sd in self.within_tolerance],
            "sides": dict(self.sides),
            "spurious_rule": self.spurious_rule,
            "tolerance_test": None if self.tolerance_test is None else {
                "chi2": num(self.tolerance_test.chi2), "dof": self.tolerance_test.dof,
                "p_value": num(self.tolerance_test.p_value), "base_chi2": num(self.tolerance_test.base_chi2),
                "drawing_chi2": num(self.tolerance_test.drawing_chi2), "drawing_dof": self.tolerance_test.drawing_dof,
                "drawing_p_value": num(self.tolerance_test.drawing_p_value), "passes": self.tolerance_test.passes,
                "change_sd": {k: num(v) for k, v in self.tolerance_test.change_sd}},
            "notes": list(self.notes),
            "base_flags": sorted(self.base_flags),
            "uses_shapes": self.uses_shapes,
            "shape_sigma_basis": self.shape_sigma_basis,
        }


# ---------------------------------------------------------------- helpers
def _check_diagnose_arguments(rotor, measured, base_model, candidates) -> tuple[str, ...] | None:
    """Checked arguments of :func:`diagnose`; the candidates as a tuple (``None``: all)."""
    if not isinstance(rotor, Rotor):
        raise InputError(f"rotor must be a Rotor (rotor_id.io.load_rotor), got {type(rotor).__name__}", field="rotor")
    if not isinstance(measured, MeasuredModes):
        raise InputError(f"measured must be MeasuredModes (rotor_id.io.load_modes), got {type(measured).__name__}",
                         field="measured")
    bases = tuple(sorted({m for ext in EXTENSIONS.values() for m in ext.applies_to}))
    if base_model not in bases:
        raise unknown_names_error("base model", [base_model], bases, argument="model")
    if candidates is None:
        return None
    if isinstance(candidates, str):
        raise InputError(f"candidates must be a sequence of names, got the string {candidates!r}", field="candidates")
    valid = tuple(n for n, ext in EXTENSIONS.items() if base_model in ext.applies_to) + (SPURIOUS,)
    unknown = [c for c in candidates if c not in valid]
    if unknown:
        raise unknown_names_error("candidate", unknown, valid, argument="candidates")
    return tuple(candidates)


def _base_shape_sigma(base: FEModel, measured: MeasuredModes, shapes: MeasuredShapes) -> tuple[dict, str]:
    """The amplitude sigma every fit of the diagnosis uses, and its basis: the file's
    ``amplitude_std``, else estimated at the frequency-only base fit (paired by MAC there)."""
    labels = [lab for lab in measured.labels if lab in shapes.labels]
    sigma = given_sigma(shapes, labels)
    if sigma is not None:
        return sigma, "amplitude_std"
    freq = fit_rotor(base, measured, per_mode=False)
    modes = solve_modes(base, freq.all_values, max(order_places(measured.labels)) + 1 + EXTRA_PAIRING_MODES)
    pairing = shape_pairing_map(measured, shapes, mac_pairing(modes, measured, shapes))
    return estimated_sigma(modes, shapes, pairing)


def _families(rotor: Rotor, base_model: str, candidates: tuple[str, ...] | None) -> tuple[str, ...]:
    """The mechanisms searched: those asked for (all by default) that apply to the model and can exist on the rotor."""
    names = tuple(EXTENSIONS) if candidates is None else tuple(c for c in candidates if c != SPURIOUS)
    return tuple(n for n in names if base_model in EXTENSIONS[n].applies_to and EXTENSIONS[n].available_on(rotor))


def diagnose(
    rotor: Rotor,
    measured: MeasuredModes,
    model: ModelSpec | str = "branched",
    *,
    candidates: Sequence[str] | None = None,
    heldout: bool = True,
    shapes: MeasuredShapes | None = None,
    executor: Executor | None = None,
    workers: int | None = None,
    noise_model: str = "budget",
    repeatability_pct: float | None = None,
    models: ModelCache | None = None,
    shape_repeatability_pct: float | None = None,
) -> Diagnosis:
    """Test the base model against the data and, on a discrepancy, name the missing mechanism.

    ``model``: the base model, a :class:`~rotor_id.models.spec.ModelSpec` (its options' element
    length, if given, is the diagnosis's mesh; else :data:`MESH_REFINEMENT` finer than the default),
    or a core model's name for ``ModelSpec(name)``. ``models``: the
    :class:`~rotor_id.models.spec.ModelCache` the refits' models come from (default the process's
    :data:`~rotor_id.models.spec.PROCESS_MODELS`; a study diagnosing one rotor many times may pass
    its own).

    ``candidates``: the mechanisms to consider, names of :data:`~rotor_id.models.extensions.EXTENSIONS`
    that apply to the base model and/or :data:`SPURIOUS` (``None``: all of them; ``()``: none, so
    a discrepancy stays ``"unexplained"``). ``shapes``: measured mode shapes, fitted with the
    frequencies in every fit (module docstring), compared (MAC, COMAC) on the diagnosis's mesh.
    ``executor``, ``workers``: where the held-out folds run (:func:`rotor_id.parallel.map_cases`;
    default: in this process); the result is the same for any. ``noise_model``: ``"budget"``
    (default: every fit's sigma the error budget's total, ``repeatability_pct`` its floor, default
    :data:`rotor_id.budget.DEFAULT_REPEATABILITY_PCT`; with shapes whose every mode has
    ``amplitude_std``, their sigma the shapes' budget's total, ``shape_repeatability_pct`` its floor,
    default :data:`rotor_id.budget.DEFAULT_SHAPE_REPEATABILITY_PCT`) or ``"measured"`` (the file's
    ``std_hz`` and ``amplitude_std``; module docstring).

    Returns
    -------
    Diagnosis
        ``verdict`` (``"consistent"`` or ``"discrepancy"``), the ``causes`` (mechanism names,
        ``("unexplained",)`` when no candidate passes the noise test) with their ``estimates``
        (SI units), the noise test (``base_p_value``), residuals per mode, the mean |error|
        before and after (also held out), and the base fit's ``base_flags``;
        :func:`rotor_id.report.diagnosis.format_diagnosis_text` is the readable report.

    Raises
    ------
    InputError: a bad argument (an unknown model or candidate name lists the valid ones), or
        fewer than two measured modes.

    Examples
    --------
    Frequencies of the bundled 225IIP rotor from the exact reference solver
    (:mod:`rotor_id.reference`, no FE code) at ``Kc = 8e10`` N/m, perturbed by +0.4, -0.5,
    +0.3 and -0.2 % with a 0.5 % standard deviation: the branched model is consistent.

    >>> import numpy as np
    >>> from rotor_id.io import MeasuredModes, load_modes, load_rotor
    >>> from rotor_id.paper.tables import modes_table3_path, rotors_dir
    >>> rotor = load_rotor(rotors_dir() / "225IIP.toml")
    >>> f_hz = np.array([510.8, 934.3, 2614.8, 2794.1])
    >>> synthetic = MeasuredModes(rotor=rotor.name, labels=(1, 2, 3, 4), frequencies_hz=f_hz, std_hz=0.005 * f_hz)
    >>> d = diagnose(rotor, synthetic, "branched", heldout=False)
    >>> d.verdict, d.causes, bool(abs(d.estimates["Kc"] / 8e10 - 1) < 0.1), d.sigma_basis
    ('consistent', (), True, 'budget')

    The paper's measured frequencies of the reconstructed 225IIP rotor are not (its first two
    lie above what any core stiffness can give, see ``rotor_id.modal.ceiling``): the
    base fit sits on the upper bound and the one candidate tried does not explain the data.

    >>> measured = load_modes(modes_table3_path(), rotor=rotor.name)[rotor.name]
    >>> d = diagnose(rotor, measured, "branched", candidates=("core_shear",), heldout=False, noise_model="measured")
    >>> d.verdict, d.causes, "at_bound" in d.base_flags
    ('discrepancy', ('unexplained',), True)
    """
    spec = as_model_spec(model)
    candidates = _check_diagnose_arguments(rotor, measured, spec.name, candidates)
    if len(measured) < 2:
        raise InputError("a diagnosis needs at least two measured modes", file=measured.source)
    if shapes is not None and not isinstance(shapes, MeasuredShapes):
        raise InputError(f"shapes must be MeasuredShapes or None, got {type(shapes).__name__}", field="shapes")
    check_noise_model(noise_model)
    cache = PROCESS_MODELS if models is None else models
    if not isinstance(cache, ModelCache):
        raise InputError(f"models must be a ModelCache or None, got {type(cache).__name__}", field="models")
    budget = shape_budget = refined_m = None
    if noise_model == "budget":  # the budgets at the base model's fit become every fit's sigma
        base = cache.get(spec, rotor)  # the budget's own models (refined mesh, swaps, moved drawings) from the cache too
        own = budget_models(base, cache=cache)  # its refined mesh may be the diagnosis's (diagnosis_options)
        budgeted = budgeted_fit(base, measured, shapes, per_mode=False, budget_models=own,
                                repeatability_pct=repeatability_pct, shape_repeatability_pct=shape_repeatability_pct)
        budget, shape_budget = budgeted.error_budget, budgeted.shape_error_budget
        measured = with_sigma(measured, budget.total_hz)
        refined_m = None if own.fine is None else own.fine.options.element_length_m
    elif repeatability_pct is not None or shape_repeatability_pct is not None:
        raise InputError("repeatability_pct and shape_repeatability_pct apply to noise_model='budget' only",
                         field="repeatability_pct" if repeatability_pct is not None else "shape_repeatability_pct")
    spec = replace(spec, options=diagnosis_options(rotor, spec.options, refined_m=refined_m))
    solves = SolveCache(DIAGNOSIS_SOLVES)  # the diagnosis's eigen-solves, shared by all its fits
    data = DiagnosisData(rotor, spec, measured, shapes, None, models=cache, solves=solves)
    sigma_basis = None
    if shapes is not None:  # the shapes' budget (with amplitude_std under the budget), else as measured
        sigma, sigma_basis = ((shape_budget.as_noise(), "budget") if shape_budget is not None
                              else _base_shape_sigma(data.model(), measured, shapes))
        data = DiagnosisData(rotor, spec, measured, shapes, sigma, models=cache, solves=solves)
    families = _families(rotor, spec.name, candidates)
    allow_spurious = candidates is None or SPURIOUS in candidates
    sel = select(data, families, allow_spurious, geometry_sigma_hz=None if budget is None else budget.geometry_hz)
    held = None
    if heldout and sel.verdict == "discrepancy":
        skip = sel.chosen.excluded_modes if sel.chosen is not None else ()
        held = nested_heldout(data, families, allow_spurious, skip, whole=sel, executor=executor, workers=workers)
    return _diagnosis(data, sel, held, sigma_basis, budget, shape_budget)


def _diagnosis(data: DiagnosisData, sel: Selection, held: HeldOut | None, sigma_basis: str | None,
               budget: ErrorBudget | None, shape_budget: ShapeErrorBudget | None = None) -> Diagnosis:
    """The :class:`Diagnosis` of a selection (and its held-out gain)."""
    measured, base_fit = data.measured, sel.base_fit
    unexplained = sel.causes == ("unexplained",)
    # unexplained: the closest candidate's fit is shown (its errors "after"), the estimates stay the base's
    final = sel.chosen if sel.chosen is not None else (sel.closest_fit if unexplained and sel.closest_fit else sel.base)
    kept = sel.base if unexplained else final
    if budget is not None:
        noise_model = ("error budget: each mode's sigma the total of measurement, repeatability, discretisation, "
                       "model form and geometry (docs/error_budget.md)"
                       + ("; the shapes' noise the same parts per station, the model's as rank-one terms of a "
                          "covariance per mode" if shape_budget is not None else ""))
    else:
        noise_model = ("measured: std_hz as given" if not np.isnan(measured.std_hz).any()
                       else "measured: std_hz, the default 1 % of the frequency where it is empty")
    comparison = None if data.shapes is None else compare_shapes(
        data.model(), base_fit.all_values, data.shapes, [int(v) for v in measured.labels],
        base_fit.pairing.model_modes, base_fit.pairing.method)
    return Diagnosis(
        rotor=data.rotor.name, base_model=data.base_model, verdict=sel.verdict, causes=sel.causes,
        alternatives=sel.alternatives, closest=sel.closest, forms=dict(kept.forms),
        estimates=dict(kept.estimates), excluded_modes=tuple(kept.excluded_modes), base=sel.base, chosen=final,
        base_p_value=sel.base.p_value,
        residuals_sigma=tuple(float(r) for r in (base_fit.model_hz - base_fit.measured_hz) / base_fit.std_hz),
        per_mode_values=base_fit.per_mode_values, screening_order=tuple(n for n, _ in sel.screening),
        screening_drops=tuple(float(d) for _, d in sel.screening), spurious_allowed=sel.spurious_allowed,
        candidates=sel.candidates, error_before_pct=base_fit.mean_abs_error_pct,
        error_after_pct=kept.mean_abs_error_pct,
        heldout_error_before_pct=held.mean_before_pct if held is not None else float("nan"),
        heldout_error_after_pct=held.mean_after_pct if held is not None else float("nan"),
        heldout=held, noise_model=noise_model, notes=tuple(dict.fromkeys(base_fit.notes + tuple(sel.notes))),
        base_flags=tuple(base_fit.flags),
        uses_shapes=data.shapes is not None, shape_sigma_basis=sigma_basis, shape_comparison=comparison,
        sigma_basis="budget" if budget is not None else "measured", error_budget=budget,
        shape_error_budget=shape_budget,
        within_tolerance=sel.within_tolerance, sides=dict(sel.sides), spurious_rule=sel.spurious_rule,
        tolerance_test=sel.tolerance_test,
    )
