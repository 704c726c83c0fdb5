"""Diagnosis: is the base model consistent with the data, and if not, which mechanism is missing?

The procedure, all of it stated so that its error rates can be measured:

1. **Base fit** of the one-parameter core model (:func:`~rotor_id.fit.fit_rotor`).
2. **Noise test**: with independent Gaussian errors of the stated standard
   deviations (``std_hz``, else the default 1 % of the frequency), the weighted
   residual sum ``chi2`` of a correct model follows a chi-square law with
   ``n_modes - 1`` degrees of freedom. The data are **consistent** when its
   upper-tail probability is at least :data:`ALPHA` (5 %), which by
   construction bounds the false-alarm rate on noise-only data at 5 % (plus
   whatever the model's own discretisation error adds).
3. **Screening** of all candidates at once, linearised at the base optimum:
   each extension's effect on the weighted residuals is the secant from its
   neutral value to a plausible probe magnitude; each ``spurious_mode``
   candidate frees one measured frequency. An L1-penalised least-squares fit
   of the residuals (cvxpy, the base parameter free, one coefficient per
   candidate) is solved along a path of penalties; candidates are ranked by
   the penalty at which they enter.
4. **Nonlinear refits** of the best :data:`N_SCREENED` extensions, of every
   spurious-mode candidate (a frequency that is no bending mode shifts the
   pairing of every mode above it, which the linearisation cannot see), and of
   the pairs among the best three, each a full least-squares fit with the
   exact sensitivities.
5. **Decision** by nested likelihood-ratio tests: a candidate counts if it
   lowers ``chi2`` by more than the 95 % chi-square quantile for its extra
   parameters; a pair only if it beats the best single the same way. The
   chosen model must itself pass the noise test, else the cause is
   ``"unexplained"``. Candidates whose ``chi2`` is within
   :data:`ALTERNATIVE_DELTA_CHI2` of the chosen one's are reported as
   alternatives the data cannot tell apart.
6. **Gain**: errors before and after, and held out: each mode predicted by a
   fit to the others (leave one mode out), for the base and the chosen model.

**With measured shapes** (``diagnose(..., shapes=)``) the base fit and every candidate refit
minimise the joint residual of frequencies and shapes
(:func:`~rotor_id.fit.fit_rotor` with shapes, MAC pairing at every evaluation), all with one
amplitude sigma: the file's ``amplitude_std``, else estimated once
(:func:`~rotor_id.fit.shape_sigma.amplitude_sigma`) at the frequency-only base fit and passed
to every refit. The noise test and the likelihood-ratio tests count both parts (``chi2`` and
``dof`` of the joint residual). With an estimated sigma the shape chi-square at the base equals
its dof by construction, so the shape part then tests only the relative fit between
candidates, not the base model's absolute fit to the shapes. The screening (step 3) and the
held-out errors (step 6) stay on the frequencies. MAC and COMAC
(:func:`~rotor_id.discrepancy.shapes.compare_shapes`) are computed on the model and mesh the
diagnosis used, at the base fit, and returned in ``Diagnosis.shape_comparison``.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field, replace
from typing import Sequence

import cvxpy as cp
import numpy as np
import scipy.stats

from ..io.json_out import finite_or_none
from ..errors import InputError, RotorIdError
from ..fe.mesh import DEFAULT_ELEMENTS_ALONG_SHAFT, DEFAULT_MIN_CORE_ELEMENTS
from ..fit.evaluation import ModalEvaluator, to_fit_variable
from ..fit.parameters import unknown_names_error
from ..fit.noise import standard_uncertainty_hz
from ..fit.shape_fit import estimated_sigma, given_sigma, mac_pairing, shape_pairing_map
from ..fit.single import EXTRA_PAIRING_MODES, fit_rotor
from .shapes import compare_shapes
from ..geometry import Rotor
from ..io.modes_csv import MeasuredModes
from ..io.shapes_csv import MeasuredShapes
from ..models import build_model
from ..models.base import FEModel, ModelOptions
from ..models.extensions import EXTENSIONS
from ..modal.eigen import solve_modes

__all__ = [
    "ALPHA",
    "N_SCREENED",
    "ALTERNATIVE_DELTA_CHI2",
    "SPURIOUS",
    "MESH_REFINEMENT",
    "CandidateFit",
    "Diagnosis",
    "diagnose",
    "noise_test",
]

#: Significance level of the noise test and of the likelihood-ratio tests.
ALPHA = 0.05
#: Candidates refitted nonlinearly after screening.
N_SCREENED = 4
#: A candidate within this chi-square of the chosen one explains the data nearly as well.
ALTERNATIVE_DELTA_CHI2 = 2.0
#: Name of the candidate that sets one measured frequency aside.
SPURIOUS = "spurious_mode"
#: Unless told otherwise, a diagnosis meshes this many times finer than the default, so that the
#: model's own discretisation error (h^2, about 0.1 % at the default) stays well below
#: the measurement noise the test compares the residuals with.
MESH_REFINEMENT = 2
_N_LAMBDA = 25


def noise_test(chi2: float, dof: int) -> float:
    """Upper-tail probability of ``chi2`` under a chi-square law with ``dof`` degrees of freedom (NaN if dof < 1)."""
    if dof < 1:
        return float("nan")
    return float(scipy.stats.chi2.sf(chi2, dof))


@dataclass(frozen=True)
class CandidateFit:
    """One candidate explanation refitted: names, fitted values (SI), chi-square, dof, errors."""

    causes: tuple[str, ...]
    estimates: dict[str, float]
    chi2: float
    dof: int
    n_parameters: int
    excluded_modes: tuple[int, ...]
    errors_pct: tuple[float, ...]
    mean_abs_error_pct: float

    @property
    def p_value(self) -> float:
        return noise_test(self.chi2, self.dof)


@dataclass(frozen=True, eq=False)
class Diagnosis:
    """The verdict on one rotor's data and the evidence behind it.

    Attributes
    ----------
    rotor, base_model: names.
    verdict: ``"consistent"`` or ``"discrepancy"``.
    causes: chosen mechanism names (empty when consistent; ``["unexplained"]`` when no candidate passes).
    alternatives: other candidates within :data:`ALTERNATIVE_DELTA_CHI2` of the chosen one.
    estimates: name -> SI value for the base parameter and the causes' parameters.
    excluded_modes: measured mode labels set aside as spurious.
    base: the base fit as a :class:`CandidateFit`; ``chosen``: the chosen one (the base when consistent).
    base_p_value: the noise test's upper-tail probability for the base fit.
    residuals_sigma: base weighted residuals per mode, (f_model - f_meas)/sigma.
    per_mode_values: per measured mode, the base parameter values reproducing it alone.
    screening_order: candidate names in the order the L1 path admits them.
    candidates: every refitted candidate, best chi-square first.
    error_before_pct, error_after_pct: mean |error| of the base and the chosen model
        (the chosen one over the modes it keeps).
    heldout_error_before_pct, heldout_error_after_pct: mean |error| of each mode predicted
        by a fit to the other modes (NaN where too few modes remain).
    noise_model: how the standard deviations were obtained.
    notes: sentences on what could not be done or concluded.
    base_flags: the base fit's status flags (:data:`rotor_id.fit.result.FLAGS`), so no
        number comes without its status.
    uses_shapes: whether measured shapes entered every fit (module docstring);
        ``shape_sigma_basis`` where their sigma came from (as ``FitResult.shape_sigma_basis``:
        ``"amplitude_std"`` or ``"estimated_at_frequency_fit"``), ``None`` without shapes.
    shape_comparison: MAC per mode and COMAC per station of the measured shapes against the
        base model at the base fit, on the mesh the diagnosis used
        (:class:`~rotor_id.discrepancy.shapes.ShapeComparison`); ``None`` without shapes.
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
    notes: tuple[str, ...] = field(default=())
    base_flags: tuple[str, ...] = field(default=())
    uses_shapes: bool = False
    shape_sigma_basis: str | None = None
    shape_comparison: object | None = None

    def to_dict(self) -> dict:
        num = finite_or_none

        def cand(c: CandidateFit) -> dict:
            return {"causes": list(c.causes), "estimates": {k: num(v) for k, v in c.estimates.items()},
                    "chi2": num(c.chi2), "dof": c.dof, "p_value": num(c.p_value),
                    "excluded_modes": list(c.excluded_modes), "errors_pct": [num(e) for e in c.errors_pct],
                    "mean_abs_error_pct": num(c.mean_abs_error_pct)}

        return {
            "rotor": self.rotor,
            "base_model": self.base_model,
            "verdict": self.verdict,
            "causes": list(self.causes),
            "alternatives": list(self.alternatives),
            "estimates": {k: num(v) for k, v in self.estimates.items()},
            "excluded_modes": list(self.excluded_modes),
            "base_p_value": num(self.base_p_value),
            "alpha": ALPHA,
            "residuals_sigma": [num(r) for r in self.residuals_sigma],
            "per_mode_values": [[num(v) for v in vals] for vals in self.per_mode_values],
            "screening_order": list(self.screening_order),
            "base": cand(self.base),
            "chosen": cand(self.chosen),
            "candidates": [cand(c) for c in self.candidates],
            "error_before_pct": num(self.error_before_pct),
            "error_after_pct": num(self.error_after_pct),
            "heldout_error_before_pct": num(self.heldout_error_before_pct),
            "heldout_error_after_pct": num(self.heldout_error_after_pct),
            "noise_model": self.noise_model,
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
        raise unknown_names_error("base model", [base_model], bases, argument="base_model")
    if candidates is None:
        return None
    if isinstance(candidates, str):
        raise InputError(f"candidates must be a sequence of names, got the string {candidates!r}", field="candidates")
    valid = tuple(n for n, ext in EXTENSIONS.items() if base_model in ext.applies_to) + (SPURIOUS,)
    unknown = [c for c in candidates if c not in valid]
    if unknown:
        raise unknown_names_error("candidate", unknown, valid, argument="candidates")
    return tuple(candidates)


def _subset(measured: MeasuredModes, keep: Sequence[int]) -> MeasuredModes:
    keep = list(keep)
    return MeasuredModes(
        rotor=measured.rotor,
        labels=tuple(measured.labels[i] for i in keep),
        frequencies_hz=np.asarray(measured.frequencies_hz)[keep],
        std_hz=np.asarray(measured.std_hz)[keep],
        source=measured.source,
    )


def _candidate(model: FEModel, measured: MeasuredModes, causes: tuple[str, ...], excluded: tuple[int, ...],
               starts: Sequence[dict[str, float]], shapes=None, shape_sigma=None) -> CandidateFit | None:
    keep = [i for i, lab in enumerate(measured.labels) if lab not in excluded]
    data = _subset(measured, keep) if excluded else measured
    if len(data) < model.n_parameters:
        return None
    best = None
    unique: list[dict[str, float]] = []
    for start in starts:  # identical starts give identical fits (e.g. a spurious-mode candidate's two)
        if start not in unique:
            unique.append(start)
    for start in unique:
        try:
            res = fit_rotor(model, data, shapes, initial=start or None, per_mode=False,
                            shape_sigma=shape_sigma if shapes is not None else None)
        except RotorIdError:
            continue
        if best is None or res.chi2 < best.chi2:
            best = res
    if best is None:
        return None
    return CandidateFit(
        causes=causes,
        estimates=dict(zip(best.parameters, (float(v) for v in best.values))),
        chi2=best.chi2,
        dof=best.dof,
        n_parameters=len(best.parameters),
        excluded_modes=excluded,
        errors_pct=tuple(float(e) for e in best.errors_pct),
        mean_abs_error_pct=best.mean_abs_error_pct,
    )


def _screen(base_model: FEModel, ext_models: dict[str, FEModel], measured: MeasuredModes, u_base: float,
            sigma: np.ndarray) -> list[str]:
    """Rank candidates by the L1 path entry of their linearised effect on the weighted residuals."""
    n = len(measured)
    ev = ModalEvaluator(base_model, n)
    f0 = ev.frequencies([u_base])
    r0 = (f0 - measured.frequencies_hz) / sigma
    j_base = ev.jacobian([u_base])[:, 0] / sigma
    names, columns = [], []
    for name, model in ext_models.items():
        ext = EXTENSIONS[name]
        neutral = model.default_values()
        neutral[0] = ev.values([u_base])[0]
        probe = neutral.copy()
        probe[1:] = ext.probe_values(base_model.rotor)
        try:
            f_probe = solve_modes(model, probe, n).frequencies_hz
            f_neutral = solve_modes(model, neutral, n).frequencies_hz
        except RotorIdError:
            continue
        names.append(name)
        columns.append((f_probe - f_neutral) / sigma)
    for i, lab in enumerate(measured.labels):
        col = np.zeros(n)
        col[i] = 1.0
        names.append(f"{SPURIOUS}:{lab}")
        columns.append(col)
    s_mat = np.column_stack(columns)
    # the base parameter is refitted with any candidate, so only a candidate's effect
    # orthogonal to the base parameter's can explain the residuals: project, then normalise
    b = j_base / max(float(np.linalg.norm(j_base)), 1e-300)
    s_mat = s_mat - np.outer(b, b @ s_mat)
    s_norm = s_mat / np.maximum(np.linalg.norm(s_mat, axis=0), 1e-300)
    d_base, coef = cp.Variable(), cp.Variable(len(names))
    lam = cp.Parameter(nonneg=True)
    objective = cp.Minimize(0.5 * cp.sum_squares(r0 + j_base * d_base + s_norm @ coef) + lam * cp.norm1(coef))
    problem = cp.Problem(objective)
    lam_max = float(np.max(np.abs(s_norm.T @ r0))) + 1e-12
    entered: dict[str, float] = {}
    for value in np.geomspace(lam_max, lam_max * 1e-3, _N_LAMBDA):
        lam.value = value
        problem.solve(solver=cp.CLARABEL)
        if coef.value is None:
            break
        for name, c in zip(names, coef.value):
            if abs(c) > 1e-6 * max(1.0, float(np.linalg.norm(r0))) and name not in entered:
                entered[name] = value
    order = sorted(names, key=lambda nm: -entered.get(nm, -1.0))
    return order


def _heldout(build, measured: MeasuredModes, starts_for, excluded: tuple[int, ...]) -> float:
    """Mean |error| (%) of each kept mode predicted by a fit to the other kept modes."""
    keep = [i for i, lab in enumerate(measured.labels) if lab not in excluded]
    model = build()
    errs = []
    for j in keep:
        others = [i for i in keep if i != j]
        if len(others) < max(1, model.n_parameters):
            return float("nan")
        best = None
        # the held-out mode keeps its place: the others pair with the model modes they paired with
        # in the full fit (the kept modes in order; a spurious mode was set aside before)
        places = [keep.index(i) for i in others]
        # a one-parameter fit brackets its whole range whatever the start: one start gives the same fit
        starts = starts_for(model)[:1] if model.n_parameters == 1 else starts_for(model)
        for start in starts:
            try:
                res = fit_rotor(model, _subset(measured, others), initial=start or None, per_mode=False,
                                model_modes=places)
            except RotorIdError:
                continue
            if best is None or res.chi2 < best.chi2:
                best = res
        if best is None:
            return float("nan")
        f = solve_modes(model, best.all_values, len(keep)).frequencies_hz[keep.index(j)]
        errs.append(abs(f - measured.frequencies_hz[j]) / measured.frequencies_hz[j] * 100.0)
    return float(np.mean(errs))


def _base_shape_sigma(base: FEModel, measured: MeasuredModes, shapes: MeasuredShapes) -> tuple[dict, str]:
    """The amplitude sigma every fit of the diagnosis uses, and its basis: the file's
    ``amplitude_std``, else estimated at the frequency-only base fit (paired by MAC there)."""
    labels = [lab for lab in measured.labels if lab in shapes.labels]
    sigma = given_sigma(shapes, labels)
    if sigma is not None:
        return sigma, "amplitude_std"
    freq = fit_rotor(base, measured, per_mode=False)
    modes = solve_modes(base, freq.all_values, len(measured) + EXTRA_PAIRING_MODES)
    pairing = shape_pairing_map(measured, shapes, mac_pairing(modes, measured, shapes))
    return estimated_sigma(modes, shapes, pairing)


def diagnose(
    rotor: Rotor,
    measured: MeasuredModes,
    base_model: str = "branched",
    *,
    options: ModelOptions | None = None,
    candidates: Sequence[str] | None = None,
    heldout: bool = True,
    shapes: MeasuredShapes | None = None,
) -> Diagnosis:
    """Test the base model against the data and, on a discrepancy, name the missing mechanism.

    ``candidates``: the mechanisms to consider, names of :data:`~rotor_id.models.extensions.EXTENSIONS`
    that apply to ``base_model`` and/or :data:`SPURIOUS` (``None``: all of them; ``()``: none, so
    a discrepancy stays ``"unexplained"``). ``shapes``: measured mode shapes, fitted with the
    frequencies in every fit (module docstring), compared (MAC, COMAC) on the diagnosis's mesh.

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
    >>> d.verdict, d.causes, bool(abs(d.estimates["Kc"] / 8e10 - 1) < 0.1)
    ('consistent', (), True)

    The paper's measured frequencies of the reconstructed 225IIP rotor are not (its first two
    lie above what any core stiffness can give, see ``rotor_id.models.ceiling``): the
    base fit sits on the upper bound and the one candidate tried does not explain the data.

    >>> measured = load_modes(modes_table3_path(), rotor=rotor.name)[rotor.name]
    >>> d = diagnose(rotor, measured, "branched", candidates=("core_shear",), heldout=False)
    >>> d.verdict, d.causes, "at_bound" in d.base_flags
    ('discrepancy', ('unexplained',), True)
    """
    candidates = _check_diagnose_arguments(rotor, measured, base_model, candidates)
    if len(measured) < 2:
        raise InputError("a diagnosis needs at least two measured modes", file=measured.source)
    opts = options or ModelOptions()
    if opts.element_length_m is None:
        h = rotor.shaft_length_m / (MESH_REFINEMENT * DEFAULT_ELEMENTS_ALONG_SHAFT)
        if rotor.core is not None:
            h = min(h, rotor.core.length_m / (MESH_REFINEMENT * DEFAULT_MIN_CORE_ELEMENTS))
        opts = replace(opts, element_length_m=h)
    base = build_model(rotor, base_model, opts)
    sigma = standard_uncertainty_hz(measured.frequencies_hz, measured.std_hz)
    noise_model = "std_hz as given" if not np.isnan(measured.std_hz).any() else "default 1 % of the frequency where std_hz is empty"
    if shapes is not None and not isinstance(shapes, MeasuredShapes):
        raise InputError(f"shapes must be MeasuredShapes or None, got {type(shapes).__name__}", field="shapes")
    shape_sigma = None if shapes is None else _base_shape_sigma(base, measured, shapes)
    base_fit = fit_rotor(base, measured, shapes, shape_sigma=None if shape_sigma is None else shape_sigma[0])
    base_c = CandidateFit((), {base_fit.parameter: base_fit.value}, base_fit.chi2, base_fit.dof, 1, (),
                          tuple(float(e) for e in base_fit.errors_pct), base_fit.mean_abs_error_pct)
    p0 = noise_test(base_fit.chi2, base_fit.dof)
    residuals = tuple(float(r) for r in (base_fit.model_hz - base_fit.measured_hz) / base_fit.std_hz)
    base_name = base.parameter_names[0]
    common = dict(rotor=rotor.name, base_model=base_model, base=base_c, base_p_value=p0, residuals_sigma=residuals,
                  per_mode_values=base_fit.per_mode_values, error_before_pct=base_fit.mean_abs_error_pct,
                  noise_model=noise_model, base_flags=tuple(base_fit.flags), uses_shapes=shapes is not None,
                  shape_sigma_basis=None if shape_sigma is None else shape_sigma[1],
                  shape_comparison=None if shapes is None else compare_shapes(
                      base, base_fit.all_values, shapes, [int(v) for v in measured.labels]))
    if not (p0 < ALPHA):  # consistent (or untestable with dof 0)
        notes = () if np.isfinite(p0) else ("one mode per parameter: no degrees of freedom to test",)
        return Diagnosis(verdict="consistent", causes=(), alternatives=(), estimates=dict(base_c.estimates),
                         excluded_modes=(), chosen=base_c, screening_order=(), candidates=(),
                         error_after_pct=base_fit.mean_abs_error_pct,
                         heldout_error_before_pct=float("nan"), heldout_error_after_pct=float("nan"),
                         notes=notes, **common)

    names = [n for n in (EXTENSIONS if candidates is None else candidates)
             if n != SPURIOUS and base_model in EXTENSIONS[n].applies_to]
    ext_models = {n: build_model(rotor, base_model, opts, extensions=(n,)) for n in names}
    built: dict[tuple[str, ...], FEModel] = {(): base, **{(n,): m for n, m in ext_models.items()}}

    def model_for(exts: tuple[str, ...]) -> FEModel:
        """Each extended model is built once (pairs and the held-out fits reuse them)."""
        if exts not in built:
            built[exts] = build_model(rotor, base_model, opts, extensions=exts)
        return built[exts]

    u_base = to_fit_variable(base.parameters[0], base_fit.value)
    order = _screen(base, ext_models, measured, u_base, sigma)
    allow_spurious = candidates is None or SPURIOUS in candidates
    order = [o for o in order if allow_spurious or not o.startswith(SPURIOUS)]
    # every spurious-mode candidate is refitted (one-parameter fits, cheap): a frequency that is
    # no bending mode shifts the pairing of all modes above it, which a linearisation at the
    # distorted base fit cannot see
    top = [o for o in order if not o.startswith(SPURIOUS)][:N_SCREENED] + [o for o in order if o.startswith(SPURIOUS)]

    def starts(model: FEModel, ext_names: Sequence[str]) -> list[dict[str, float]]:
        base_start = {base_name: base_fit.value}
        out = [dict(base_start)]
        probe = dict(base_start)
        for en in ext_names:
            for spec, v in zip(EXTENSIONS[en].parameters(rotor), EXTENSIONS[en].probe_values(rotor)):
                probe[spec.name] = v
        out.append(probe)
        return out

    def fit_candidate(cands: tuple[str, ...]) -> CandidateFit | None:
        exts = tuple(c for c in cands if not c.startswith(SPURIOUS))
        excluded = tuple(int(c.split(":")[1]) for c in cands if c.startswith(SPURIOUS))
        if len(excluded) > 1:
            return None
        model = model_for(exts)
        fit = _candidate(model, measured, tuple(c.split(":")[0] for c in cands), excluded, starts(model, exts),
                         shapes, None if shape_sigma is None else shape_sigma[0])
        return fit

    fitted: list[CandidateFit] = []
    for c in top:
        f = fit_candidate((c,))
        if f is not None:
            fitted.append(f)
    for pair in itertools.combinations(order[:3], 2):
        f = fit_candidate(pair)
        if f is not None:
            fitted.append(f)
    fitted.sort(key=lambda c: c.chi2)

    def beats(better: CandidateFit, worse: CandidateFit) -> bool:
        extra = better.n_parameters + len(better.excluded_modes) - worse.n_parameters - len(worse.excluded_modes)
        return extra > 0 and worse.chi2 - better.chi2 > scipy.stats.chi2.ppf(1 - ALPHA, extra)

    singles = [c for c in fitted if len(c.causes) == 1 and beats(c, base_c)]
    chosen = singles[0] if singles else None
    if chosen is not None:
        pairs = [c for c in fitted if len(c.causes) == 2 and beats(c, chosen)]
        if pairs and not (chosen.p_value >= ALPHA):
            chosen = pairs[0]
    notes: list[str] = []
    if chosen is None or not (chosen.p_value >= ALPHA):
        notes.append("no candidate brings the residuals within the noise" if chosen is None else
                     f"the best candidate {'+'.join(chosen.causes)} still fails the noise test (p = {chosen.p_value:.3g})")
        causes, alternatives, final = ("unexplained",), (), (chosen or base_c)
    else:
        final = chosen
        causes = chosen.causes
        alternatives = tuple("+".join(c.causes) for c in fitted
                             if c is not chosen and len(c.causes) == len(chosen.causes)
                             and c.chi2 - chosen.chi2 < ALTERNATIVE_DELTA_CHI2 and c.p_value >= ALPHA)
    estimates = dict(final.estimates) if causes != ("unexplained",) else dict(base_c.estimates)
    excluded = final.excluded_modes if causes != ("unexplained",) else ()

    h_before = h_after = float("nan")
    if heldout:
        h_before = _heldout(lambda: base, measured, lambda m: [{base_name: base_fit.value}], ())
        if causes != ("unexplained",):
            exts = tuple(c for c in causes if c != SPURIOUS)
            build = lambda: model_for(exts)  # noqa: E731
            # started at the full-data optimum only: leaving one mode out moves the optimum little
            h_after = _heldout(build, measured, lambda m: [dict(final.estimates)], excluded)
    error_after = final.mean_abs_error_pct if causes != ("unexplained",) else base_fit.mean_abs_error_pct
    return Diagnosis(verdict="discrepancy", causes=tuple(causes), alternatives=alternatives, estimates=estimates,
                     excluded_modes=tuple(excluded), chosen=final, screening_order=tuple(order),
                     candidates=tuple(fitted), error_after_pct=error_after, heldout_error_before_pct=h_before,
                     heldout_error_after_pct=h_after, notes=tuple(notes), **common)
