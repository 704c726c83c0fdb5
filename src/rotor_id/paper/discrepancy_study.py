"""The discrepancy diagnosis on the paper's nine rotors, and a joint study of shared extended models.

Numerics only (the notebook ``notebooks/discrepancy_study.ipynb`` tells the story).

* :func:`diagnose_paper_rotors` runs :func:`rotor_id.discrepancy.diagnose`, every candidate
  that can exist on the rotor in play (the geometry ones included), on the
  nine rotors of Table 3 (``measurements/modes_table3.csv``) for each base model,
  on the nominal reconstruction, on the shaft-layout variants of
  :func:`~rotor_id.paper.reconstruction.layout_variants` and on members of the
  reconstruction band (:mod:`rotor_id.paper.band`), one :class:`DiagnosisRow` each.
  Table 3 gives no ``std_hz``, so every noise test uses the **default noise model,
  1 % of each frequency** - a guess, not a measured uncertainty.
* :func:`cause_stability` says, per rotor and base model, which cause each
  reconstruction names, how many of the band's members name the nominal's cause
  (:func:`tally`), and whether it is ``STABLE`` (the same on every
  reconstruction) or ``FLIPS`` (:class:`CauseStability`). A cause that flips depends
  on geometry the paper does not publish and is not a finding.
* :func:`joint_extended_leave_one_out` asks whether a base model plus one
  extension, with **one shared value of each of the two parameters** for all
  rotors, predicts a held-out rotor better than the one-parameter joint fit
  (:func:`rotor_id.fit.calibrate`, ``lsq``) and the paper's Table 6.
"""

from __future__ import annotations

import time
from collections import Counter
from concurrent.futures import Executor
from dataclasses import dataclass
from typing import Iterable, Mapping, Sequence

import numpy as np

from ..core_models import core_model, paper_core_models
from ..discrepancy.diagnose import SPURIOUS, diagnose
from ..errors import InputError, RotorIdError
from ..fit.engine import minimise
from ..fit.evaluation import ModalEvaluator
from ..fit.joint import calibrate, joint_problem
from ..fit.parameters import Parameters, parameters_for
from ..geometry import Rotor
from ..io import load_modes
from ..io.json_out import finite_or_none
from ..io.modes_csv import MeasuredModes
from ..models.spec import PROCESS_MODELS, ModelSpec, as_model_spec
from ..models.extensions import EXTENSIONS, applicable_extensions
from ..parallel import map_cases
from ..fleet.geometry import PAPER_PRIORS
from ..report.discrepancy_band import format_band_stability
from .band import BAND_SD, BAND_SEED, paper_band
from .reconstruction import layout_variants, reconstruct
from .tables import modes_table3_path, paper_rotor_names, table6

__all__ = [
    "BASE_MODELS",
    "NOMINAL_VARIANT",
    "NOISE_MODEL_NOTE",
    "STABLE",
    "FLIPS",
    "UNEXPLAINED",
    "DiagnosisRow",
    "CauseStability",
    "diagnose_paper_rotors",
    "cause_stability",
    "tally",
    "named_causes",
    "JointLOO",
    "joint_extended_leave_one_out",
    "joint_lsq_leave_one_out",
    "table6_errors",
    "band_description",
    "summary_section",
]

#: The paper's three core models, in its order.
BASE_MODELS = paper_core_models()
NOMINAL_VARIANT = "two_step"
NOISE_MODEL_NOTE = ("Table 3 gives no standard deviations (std_hz empty): every noise test uses the default "
                    "noise model, 1 % of each frequency, which is a guess")
STABLE, FLIPS = "STABLE", "FLIPS"
UNEXPLAINED = "unexplained"


# ====================================================================== diagnoses
def _cause_label(causes: Sequence[str]) -> str:
    """Canonical label: a pair is named in sorted order, so core_mass+shaft_modulus and its reverse are one cause."""
    return "+".join(sorted(causes)) if causes else "none"


@dataclass(frozen=True)
class DiagnosisRow:
    """One diagnosis of one reconstruction of one rotor with one base model (SI units, errors in %).

    ``variant``: the reconstruction (a layout variant's name, or ``sample_<i>`` of the band);
    ``kind``: ``"nominal"``, ``"layout"`` or ``"sample"``. ``causes``, ``alternatives``, ``forms``
    (mechanism -> the form of its family chosen; empty unless a cause is named) and ``notes``: as
    :class:`~rotor_id.discrepancy.Diagnosis`; ``closest``: ``Diagnosis.closest`` in canonical
    order (:func:`_cause_label`) when the cause is ``unexplained``, else ``None``.
    ``best_candidate``: the best refit, passing or not (``Diagnosis.chosen``: the chosen candidate;
    when ``unexplained`` the closest one; the base when consistent), as a label, with its ``key``
    (the candidate with its forms and set-aside mode, e.g. ``interface_rotation[full]+spurious_mode:3``),
    estimates, chi-square, noise-test p and mean |error|. ``seconds``: wall time of the diagnosis.
    """

    rotor: str
    base_model: str
    variant: str
    kind: str
    verdict: str
    causes: tuple[str, ...]
    alternatives: tuple[str, ...]
    forms: Mapping[str, str]
    closest: str | None
    best_candidate: str
    best_candidate_key: str
    estimates: Mapping[str, float | None]
    best_candidate_estimates: Mapping[str, float | None]
    base_p_value: float | None
    best_candidate_p_value: float | None
    base_chi2: float
    best_candidate_chi2: float
    error_before_pct: float
    error_after_pct: float
    best_candidate_error_pct: float
    heldout_error_before_pct: float | None
    heldout_error_after_pct: float | None
    candidates_searched: tuple[str, ...]
    noise_model: str
    notes: tuple[str, ...]
    seconds: float

    @property
    def cause(self) -> str:
        """The causes as one label (:func:`_cause_label`): ``"none"`` when consistent."""
        return _cause_label(self.causes)

    @property
    def named(self) -> bool:
        """Whether the diagnosis names a cause (neither consistent nor ``unexplained``)."""
        return bool(self.causes) and self.causes != (UNEXPLAINED,)

    @property
    def geometry_material_notes(self) -> tuple[str, ...]:
        """The notes saying that a geometry error and a material property explain the data alike
        (:mod:`rotor_id.discrepancy.selection`: the data do not choose between them)."""
        return tuple(n for n in self.notes if "geometry" in n and "material" in n)


def _diagnose_job(job: tuple) -> DiagnosisRow:
    rotor, variant, kind, model, measured, heldout = job
    candidates = applicable_extensions(rotor, model) + (SPURIOUS,)
    t0 = time.perf_counter()
    # the paper study's noise model as documented (NOISE_MODEL_NOTE): the file's std_hz, else 1 % of f
    d = diagnose(rotor, measured, model, candidates=candidates, heldout=heldout, noise_model="measured")
    seconds = time.perf_counter() - t0
    best, num = d.chosen, finite_or_none
    closest = _cause_label(tuple(d.closest.split("+"))) if d.closest is not None else None
    return DiagnosisRow(
        rotor=rotor.name, base_model=model, variant=variant, kind=kind, verdict=d.verdict, causes=tuple(d.causes),
        alternatives=tuple(d.alternatives), forms=dict(d.forms), closest=closest,
        best_candidate=_cause_label(best.causes), best_candidate_key=best.key,
        estimates={k: num(v) for k, v in d.estimates.items()},
        best_candidate_estimates={k: num(v) for k, v in best.estimates.items()},
        base_p_value=num(d.base_p_value), best_candidate_p_value=num(best.p_value),
        base_chi2=float(d.base.chi2), best_candidate_chi2=float(best.chi2),
        error_before_pct=float(d.error_before_pct), error_after_pct=float(d.error_after_pct),
        best_candidate_error_pct=float(best.mean_abs_error_pct),
        heldout_error_before_pct=num(d.heldout_error_before_pct), heldout_error_after_pct=num(d.heldout_error_after_pct),
        candidates_searched=candidates, noise_model=d.noise_model, notes=tuple(d.notes), seconds=seconds,
    )  # fmt: skip


def _reconstructions(name: str, variants: Sequence[str], n_samples: int, seed: int) -> list[tuple[Rotor, str, str]]:
    """(rotor, variant label, kind) of rotor ``name``: the layout ``variants`` and ``n_samples`` band members."""
    layouts = layout_variants()
    out = [(reconstruct(name, layouts[v]), v, "nominal" if v == NOMINAL_VARIANT else "layout") for v in variants]
    return out + [(m.rotor, m.label, m.kind) for m in paper_band(name, n_samples, seed=seed)]


def diagnose_paper_rotors(
    models: Sequence[str] = BASE_MODELS,
    variants: Sequence[str] | None = None,
    heldout: bool = False,
    *,
    band_models: Sequence[str] | None = None,
    n_samples: int = 0,
    seed: int = BAND_SEED,
    rotors: Sequence[str] | None = None,
    measured: Mapping[str, MeasuredModes] | None = None,
    executor: Executor | None = None,
    workers: int | None = None,
    progress: bool = False,
) -> tuple[DiagnosisRow, ...]:
    """One :class:`DiagnosisRow` per base model, rotor and reconstruction (in that order), every candidate in play.

    Reconstructions: the layout ``variants`` of :func:`layout_variants` (default: all four;
    ``"two_step"`` is the nominal one, the committed ``measurements/rotors`` files) and
    ``n_samples`` members of each rotor's reconstruction band (:func:`rotor_id.paper.band.paper_band`,
    Latin hypercube with ``seed``). Non-nominal reconstructions are run only for ``band_models``
    (default: every model). Every diagnosis searches every extension that can exist on the rotor
    (:func:`~rotor_id.models.extensions.applicable_extensions`: the geometry ones included) and
    spurious modes. ``rotors`` restricts the rotors (default: the nine of Table 3); ``measured``
    defaults to Table 3 (no std_hz: the 1 % default noise model). One diagnosis per task
    (:func:`rotor_id.parallel.map_cases`): on ``executor``, on a local pool of ``workers``
    processes, or, with neither, in this process; ``progress`` shows a tqdm bar on stderr. Rows come
    in a fixed order, with the same numbers, whatever the executor (``seconds`` is wall time).
    """
    all_variants = layout_variants()
    variants = tuple(all_variants) if variants is None else tuple(variants)
    unknown = [v for v in variants if v not in all_variants]
    if unknown:
        raise InputError(f"unknown variant(s) {unknown}; known: {list(all_variants)}", field="variants")
    band = tuple(models) if band_models is None else tuple(band_models)
    data = dict(measured) if measured is not None else load_modes(modes_table3_path())
    names = [n for n in paper_rotor_names() if rotors is None or n in rotors]
    recs = {n: _reconstructions(n, variants, n_samples, seed) for n in names}
    jobs = []
    for model in models:
        for name in names:
            for rotor, label, kind in recs[name]:
                if kind == "nominal" or model in band:
                    jobs.append((rotor, label, kind, model, data[name], heldout))
    return tuple(map_cases(_diagnose_job, jobs, executor=executor, workers=workers, progress=progress, desc="diagnose"))


def tally(labels: Iterable[str]) -> tuple[tuple[str, int], ...]:
    """How often each label occurs, most frequent first, ties by name.

    >>> tally(["a", "b", "a", "c", "b", "a"])
    (('a', 3), ('b', 2), ('c', 1))
    """
    counts = Counter(labels)
    return tuple(sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])))


@dataclass(frozen=True)
class CauseStability:
    """Per (rotor, base model): the nominal diagnosis and how the band's reconstructions agree with it.

    ``per_variant``: (variant, cause label) of every reconstruction run, nominal first;
    ``band``: the non-nominal ones; ``tally``: :func:`tally` of their causes; ``closest_tally``: of
    their closest candidates (members whose cause is not ``unexplained`` left out); ``same_cause`` /
    ``same_closest``: how many band members name the nominal's cause / closest candidate;
    ``same_form``: when the nominal names a cause, how many members name it in the same form with the
    same set-aside mode (the same ``best_candidate_key``), else 0;
    ``by_kind``: (kind, members naming the nominal's cause, members) per kind of member.
    """

    rotor: str
    base_model: str
    nominal: DiagnosisRow | None
    per_variant: tuple[tuple[str, str], ...]
    band: tuple[DiagnosisRow, ...]
    tally: tuple[tuple[str, int], ...]
    closest_tally: tuple[tuple[str, int], ...]
    same_cause: int
    same_closest: int
    same_form: int
    by_kind: tuple[tuple[str, int, int], ...]

    @property
    def n_band(self) -> int:
        return len(self.band)

    @property
    def status(self) -> str:
        """``STABLE``: every reconstruction names the same cause; ``FLIPS``; ``"nominal only"``: no band run."""
        if self.n_band == 0:
            return "nominal only"
        return STABLE if len({c for _, c in self.per_variant}) == 1 else FLIPS

    @property
    def share_same_cause(self) -> float | None:
        """Share of the band naming the nominal's cause (``None`` without a band or a nominal row)."""
        return None if self.n_band == 0 or self.nominal is None else self.same_cause / self.n_band


def cause_stability(rows: Sequence[DiagnosisRow]) -> tuple[CauseStability, ...]:
    """Per (rotor, base model), in the rows' order: the nominal's cause against the band's (:class:`CauseStability`)."""
    groups: dict[tuple[str, str], list[DiagnosisRow]] = {}
    for row in rows:
        groups.setdefault((row.rotor, row.base_model), []).append(row)
    out = []
    for (rotor, model), group in groups.items():
        nominal = next((r for r in group if r.kind == "nominal"), None)
        band = tuple(r for r in group if r.kind != "nominal")
        ordered = ([nominal] if nominal is not None else []) + list(band)
        agree = [nominal is not None and r.cause == nominal.cause for r in band]
        kinds = tuple(dict.fromkeys(r.kind for r in band))
        by_kind = tuple((k, sum(a for a, r in zip(agree, band) if r.kind == k), sum(r.kind == k for r in band)) for k in kinds)
        out.append(CauseStability(
            rotor=rotor, base_model=model, nominal=nominal, per_variant=tuple((r.variant, r.cause) for r in ordered),
            band=band, tally=tally(r.cause for r in band), closest_tally=tally(r.closest for r in band if r.closest),
            same_cause=sum(agree),
            same_closest=sum(nominal is not None and r.closest == nominal.closest for r in band),
            same_form=sum(nominal is not None and nominal.named and r.best_candidate_key == nominal.best_candidate_key
                          for r in band), by_kind=by_kind,
        ))  # fmt: skip
    return tuple(out)


def named_causes(rows: Sequence[DiagnosisRow], base_model: str | None = None, *, key: str = "best_candidate") -> list[tuple[str, int]]:
    """Extensions named most often (one count per mechanism per row), spurious modes and 'none'/'unexplained' left out.

    ``key``: the row attribute counted, ``"best_candidate"`` (default), ``"cause"`` or ``"closest"``.
    """
    counts: Counter[str] = Counter()
    for row in rows:
        if base_model is not None and row.base_model != base_model:
            continue
        for c in (getattr(row, key) or "").split("+"):
            if c in EXTENSIONS:
                counts[c] += 1
    return counts.most_common()


# ====================================================================== joint extended study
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


# ====================================================================== summary
def band_description(layouts: Sequence[str], n_samples: int, seed: int = BAND_SEED) -> str:
    """One paragraph saying what the band of :func:`diagnose_paper_rotors` is (for the summary and the notebook).

    ``layouts``: the non-nominal shaft layouts run; ``n_samples``, ``seed``: the band members drawn.
    """
    fields = ", ".join(name for name, _, _ in PAPER_PRIORS)
    shown = ", ".join(layouts) if layouts else "none"
    return (f"The band of each rotor: the other shaft layouts of the reconstruction ({shown}) and "
            f"{n_samples} member{'' if n_samples == 1 else 's'} of a Latin hypercube (seed {seed}) over the reconstruction's free choices within "
            f"+-{BAND_SD:g} prior sd of the nominal (rotor_id.paper.band: {fields}; plus the axial-channel share where "
            "Table 1 lists axial channels and 315IIP's L_CH/phi_CH; the journal share one-sided from the nominal two_step "
            "shaft). The committed rotor files carry no [uncertainty] table, the paper giving no tolerances.")


def _nominal_table(rows: Sequence[DiagnosisRow], stab: Mapping[tuple[str, str], CauseStability]) -> list[str]:
    models = [m for m in BASE_MODELS if any(r.base_model == m for r in rows)]
    rotors = list(dict.fromkeys(r.rotor for r in rows))
    nominal = {(r.rotor, r.base_model): r for r in rows if r.kind == "nominal"}
    L = ["| rotor | " + " | ".join(models) + " |", "|---|" + "---|" * len(models)]
    for rot in rotors:
        cells = []
        for m in models:
            row = nominal.get((rot, m))
            if row is None:
                cells.append("")
                continue
            c = row.cause + (f" ({row.best_candidate_key})" if row.named else "") + (f" [{row.closest}]" if row.closest else "")
            cells.append(f"{c}; {stab[(rot, m)].status}; {row.error_before_pct:.1f} -> {row.best_candidate_error_pct:.1f} %")
        L.append(f"| {rot} | " + " | ".join(cells) + " |")
    return L


def summary_section(rows: Sequence[DiagnosisRow], joint: Sequence[JointLOO] = (),
                    lsq_loo: Mapping[str, Mapping[str, float]] | None = None) -> str:
    """Markdown section for the reproduce summary: verdicts and causes, their stability over the band, joint leave-one-out."""
    stabilities = cause_stability(rows)
    stab = {(s.rotor, s.base_model): s for s in stabilities}
    n_samples = max((sum(r.kind == "sample" for r in s.band) for s in stabilities), default=0)
    layouts = list(dict.fromkeys(r.variant for r in rows if r.kind == "layout"))
    L = ["## Discrepancy diagnosis (rotor_id.discrepancy)", "",
         f"{NOISE_MODEL_NOTE}. Every diagnosis searches every mechanism that can exist on the rotor, the geometry "
         "candidates included, and spurious modes. Cause per rotor and base model on the nominal reconstruction "
         f"({NOMINAL_VARIANT}), with its form in parentheses; in brackets the closest candidate when the cause is "
         "'unexplained'; **STABLE**: the same "
         "cause on every reconstruction of the band run; **FLIPS**: it changes, so it depends on geometry the paper does "
         "not publish and is not a finding; then the mean |error| of the base fit -> the best refitted candidate.", ""]
    L += _nominal_table(rows, stab)
    undecided = [r for r in rows if r.geometry_material_notes]
    if undecided:
        L += ["", "Geometry or material, the data do not choose (the diagnosis's notes):", ""]
        L += [f"- {r.rotor}, {r.base_model}, {r.variant}: {'; '.join(r.geometry_material_notes)}" for r in undecided]
    banded = [s for s in stabilities if s.n_band > 0]
    if banded:
        L += ["", "### Over the reconstruction band", "", band_description(layouts, n_samples), "",
              format_band_stability(banded).rstrip("\n")]
    if joint:
        L += ["", "Leave one rotor out with shared values (mean over rotors of the held-out rotor's mean |error|, %):", ""]
        for j in joint:
            ref = (lsq_loo or {}).get(j.base_model)
            paper = float(np.mean(list(table6_errors(j.base_model).values())))
            L.append(f"- {j.base_model} + {j.extension or 'nothing'}: {j.mean_pct:.1f} %"
                     + (f" (one-parameter joint lsq {np.mean(list(ref.values())):.1f} %" if ref else " (")
                     + f"; paper's Table 6 {paper:.1f} %)")
    return "\n".join(L) + "\n"
