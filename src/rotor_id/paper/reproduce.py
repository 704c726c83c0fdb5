"""``rotor-id reproduce``: the paper's study on the bundled data, side by side with its numbers.

Runs :func:`~rotor_id.paper.study.run_studies` on the nine reconstructed rotors
(``measurements/rotors``, the nominal reconstruction) and, for the uncertainty
band, on the other shaft-layout reconstructions of
:func:`~rotor_id.paper.reconstruction.layout_variants`; then writes CSV
tables, error-curve figures, a JSON record and a Markdown summary. Every file
is rendered in memory first and the set is written atomically (a temporary
folder renamed into place), so a failed run leaves no partial results.
"""

from __future__ import annotations

import csv
import hashlib
import io
from concurrent.futures import Executor
from pathlib import Path
from typing import Protocol, Sequence

import numpy as np

from .. import __version__
from ..core_models import core_model
from ..errors import InputError
from ..io import loads_modes, loads_rotor
from ..io._csv import decode
from ..io.atomic import refuse_inputs, write_folder
from ..modal.ceiling import CoreLimits, beyond_ceiling, core_limits
from ..io.json_out import dumps_json
from ..parallel import executor_scope, map_cases
from ..plots import error_curves_png, min_error_comparison_png
from .reconstruction import layout_variants, reconstruct
from .study import OBJECTIVES, PAPER_MODELS, StudyResult, StudySpec, run_studies
from .tables import modes_table3_path, paper_rotor_names, rotor_file_stem, rotors_dir, table4, table5, table6

__all__ = ["reproduce", "render_outputs", "SummarySection", "NOMINAL_VARIANT", "BAND_CURVE_POINTS", "DISCREPANCY_BAND_SAMPLES"]

NOMINAL_VARIANT = "two_step"
#: Members of each rotor's reconstruction band (:mod:`rotor_id.paper.band`) diagnosed by ``discrepancy=True``
#: (branched model), besides the shaft layouts: 9 x 4 diagnoses more, at about 3 s each.
DISCREPANCY_BAND_SAMPLES = 4
#: Grid points of the (unsaved) curves that seed the minimum-error search for the band's variants.
BAND_CURVE_POINTS = 31


class SummarySection(Protocol):
    """A further study for ``summary.md``, run on the study's executor: its Markdown section
    (``## Title`` first), e.g. :func:`rotor_id.fleet.paper_study.reproduce_section` (``--fleet``)."""

    def __call__(self, *, executor: Executor | None) -> str: ...


def _csv_bytes(header: Sequence[str], rows: Sequence[Sequence]) -> bytes:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for row in rows:
        w.writerow([_cell(v) for v in row])
    return buf.getvalue().encode()


def _cell(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return "" if not np.isfinite(v) else f"{v:.6g}"
    return str(v)


def _band(values: Sequence[float]) -> tuple[float, float]:
    return (float(min(values)), float(max(values)))


def _read_hashed(path: Path) -> tuple[bytes, str]:
    """``path``'s bytes, read once, and their SHA-256: the bytes parsed are the bytes hashed."""
    try:
        data = path.read_bytes()
    except OSError as err:
        raise InputError(f"cannot read the file: {err.strerror or err}", file=str(path)) from None
    return data, hashlib.sha256(data).hexdigest()


def _bands(studies: dict[str, StudyResult], rotors: Sequence[str], models: Sequence[str]) -> tuple[dict, dict]:
    """Per model and rotor, (low, high) over the studies of the minimum mean |error| (%) and of its value."""
    band_mae = {m: {r: _band([s.fit(r, m).min_mae_pct for s in studies.values()]) for r in rotors} for m in models}
    band_val = {m: {r: _band([s.fit(r, m).value_at_min_mae for s in studies.values()]) for r in rotors} for m in models}
    return band_mae, band_val


def _paper_tables_csv(nominal: StudyResult, studies: dict[str, StudyResult], band_mae, band_val) -> dict[str, bytes]:
    """``table4_min_error.csv``, ``table5_parameters.csv``, ``table6_fixed_parameter.csv``: ours beside the paper's."""
    t4, t5, t6 = table4(), table5(), table6()
    rows4, rows5, rows6 = [], [], []
    for r in nominal.rotors:
        for m in PAPER_MODELS:
            f = nominal.fit(r, m)
            rows4.append([r, m, PAPER_MODELS[m], getattr(t4[r], core_model(m).paper_error_column), f.min_mae_pct, f.lsq_mae_pct, *band_mae[m][r], f.n_modes])
            rows5.append([
                r, m, f.parameter, f.unit, getattr(t5[r], core_model(m).paper_value_field), f.value_at_min_mae, f.value,
                f.ci95[0], f.ci95[1], f.at_bound or "", *band_val[m][r],
            ])
            j = {o: nominal.joint[(m, o)] for o in OBJECTIVES}
            band6 = {o: _band([s.joint[(m, o)].mean_abs_error_pct[r] for s in studies.values()]) for o in OBJECTIVES}
            rows6.append([
                r, m, getattr(t6[r], core_model(m).paper_error_column), nominal.paper_values[m][r],
                j["paper_rule"].mean_abs_error_pct[r], j["lsq"].mean_abs_error_pct[r], j["minimax"].mean_abs_error_pct[r],
                j["lsq"].leave_one_out[r][1] if j["lsq"].leave_one_out else None,
                *band6["paper_rule"], *band6["lsq"],
            ])
    return {
        "table4_min_error.csv": _csv_bytes(
            ["rotor", "model", "paper_model", "paper_pct", "ours_min_pct", "ours_lsq_fit_pct", "band_low_pct", "band_high_pct", "n_modes"], rows4),
        "table5_parameters.csv": _csv_bytes(
            ["rotor", "model", "parameter", "unit", "paper_value", "ours_at_min_error", "ours_lsq", "lsq_ci95_low", "lsq_ci95_high",
             "lsq_at_bound", "band_low", "band_high"], rows5),
        "table6_fixed_parameter.csv": _csv_bytes(
            ["rotor", "model", "paper_pct", "paper_average_on_ours_pct", "ours_paper_rule_pct", "ours_joint_lsq_pct",
             "ours_minimax_pct", "ours_lsq_leave_one_out_pct", "paper_rule_band_low_pct", "paper_rule_band_high_pct",
             "lsq_band_low_pct", "lsq_band_high_pct"], rows6),
    }


def _study_csv(nominal: StudyResult, studies: dict[str, StudyResult]) -> dict[str, bytes]:
    """``shared_values.csv``, ``error_curves.csv`` and ``reconstruction_band.csv``."""
    t5 = table5()
    shared = []
    for m in PAPER_MODELS:
        for o in OBJECTIVES:
            jr = nominal.joint[(m, o)]
            b = _band([s.joint[(m, o)].value for s in studies.values()])
            shared.append([m, o, jr.parameter, jr.unit, jr.value, jr.ci95[0], jr.ci95[1], jr.worst_abs_error_pct,
                           float(np.mean(list(jr.mean_abs_error_pct.values()))), *b])
        avg = getattr(t5["Average"], core_model(m).paper_value_field)
        shared.append([m, "paper_table5_average", nominal.joint[(m, "lsq")].parameter, nominal.joint[(m, "lsq")].unit, avg,
                       None, None, None, float(np.mean(list(nominal.paper_values[m].values()))), None, None])
    curve_rows = []
    for c in nominal.curves:
        for i, v in enumerate(c.values):
            for k in range(c.abs_errors_pct.shape[1]):
                curve_rows.append([c.rotor, c.model, c.parameter, float(v), k + 1, float(c.abs_errors_pct[i, k]), float(c.mean_abs_error_pct[i])])
    band_rows = [[vname, f.rotor, f.model, f.min_mae_pct, f.value_at_min_mae, f.lsq_mae_pct, f.value]
                 for vname, s in studies.items() for f in s.fits]
    return {
        "shared_values.csv": _csv_bytes(
            ["model", "objective", "parameter", "unit", "value", "ci95_low", "ci95_high", "worst_abs_error_pct",
             "mean_of_rotor_errors_pct", "band_low", "band_high"], shared),
        "error_curves.csv": _csv_bytes(["rotor", "model", "parameter", "value", "mode", "abs_error_pct", "mean_abs_error_pct"], curve_rows),
        "reconstruction_band.csv": _csv_bytes(
            ["variant", "rotor", "model", "min_mae_pct", "value_at_min", "lsq_mae_pct", "lsq_value"], band_rows),
    }


def _figures(nominal: StudyResult, band_mae, executor: Executor | None = None) -> dict[str, bytes]:
    """The error curves of Figs. 7 to 9 and the Table 4 comparison, PNG bytes by relative path
    (rendered on ``executor`` when given, one figure per task; the same bytes either way)."""
    t4 = table4()
    rotors, models = nominal.rotors, list(PAPER_MODELS)
    paths, jobs = [], []
    for m, fig in zip(models, ("fig7", "fig8", "fig9")):
        curves = [c for c in nominal.curves if c.model == m]
        optima = {r: nominal.fit(r, m).value for r in rotors}
        paths.append(f"figures/{fig}_error_curves_{m}.png")
        jobs.append(("error_curves", (curves, f"{PAPER_MODELS[m]} ({m}): |error| per mode and mean (red); dotted: "
                                              "least-squares fit", optima, m != "equivalent")))
    paths.append("figures/table4_comparison.png")
    jobs.append(("comparison", (rotors, models, {m: {r: getattr(t4[r], core_model(m).paper_error_column) for r in rotors} for m in models},
                                {m: {r: nominal.fit(r, m).min_mae_pct for r in rotors} for m in models}, band_mae)))
    return dict(zip(paths, map_cases(_figure_png, jobs, executor=executor)))


def _figure_png(job: tuple) -> bytes:
    """One figure of :func:`_figures`: ``("error_curves", args)`` or ``("comparison", args)`` -> PNG bytes."""
    kind, args = job
    if kind == "error_curves":
        curves, title, optima, log_x = args
        return error_curves_png(curves, title, optima, log_x=log_x)
    return min_error_comparison_png(*args)


def _results_json(studies: dict[str, StudyResult], inputs: dict[str, str]) -> bytes:
    """``results.json``: every fit and joint calibration of every study, with the inputs' hashes."""
    record = {
        "rotor_id_version": __version__,
        "inputs": inputs,
        "variants": sorted(studies),
        "fits": [
            {"variant": v, "rotor": f.rotor, "model": f.model, "parameter": f.parameter, "value_lsq": f.value,
             "ci95": list(f.ci95), "value_at_min_error": f.value_at_min_mae, "min_error_pct": f.min_mae_pct,
             "lsq_error_pct": f.lsq_mae_pct, "errors_pct": list(f.errors_pct), "at_bound": f.at_bound,
             "evaluations": f.evaluations, "converged": f.converged, "optimum_check_ok": f.optimum_check_ok,
             "per_mode_values": [list(v_) for v_ in f.per_mode_values]}
            for v, s in sorted(studies.items()) for f in s.fits
        ],
        "joint": [dict(variant=v, **jr.to_dict()) for v, s in sorted(studies.items()) for (_, _), jr in sorted(s.joint.items())],
    }
    return (dumps_json(record, indent=1) + "\n").encode()


def render_outputs(nominal: StudyResult, variants: dict[str, StudyResult], inputs: dict[str, str],
                   ceilings: Sequence[tuple[CoreLimits, np.ndarray]] = (), *,
                   executor: Executor | None = None) -> dict[str, bytes]:
    """All output files as ``{relative path: bytes}`` (``inputs``: relative path -> SHA-256 of each input).

    ``ceilings``: per rotor, its :class:`~rotor_id.modal.ceiling.CoreLimits` and measured
    frequencies (Hz), for the summary's section on the physical ceiling. ``executor``: where the
    figures are rendered (default: in this process).
    """
    studies = {NOMINAL_VARIANT: nominal, **variants}
    band_mae, band_val = _bands(studies, nominal.rotors, list(PAPER_MODELS))
    files: dict[str, bytes] = {
        **_paper_tables_csv(nominal, studies, band_mae, band_val),
        **_study_csv(nominal, studies),
        **_figures(nominal, band_mae, executor),
    }
    files["results.json"] = _results_json(studies, inputs)
    files["summary.md"] = _summary(nominal, studies, band_mae, inputs, ceilings).encode()
    return files


def _fmt_value(v: float, unit: str) -> str:
    return f"{v:.3g}" if unit == "1" else f"{v:.3g} {unit}"


def _summary_head(studies: dict[str, StudyResult]) -> list[str]:
    return ["# The paper's study, reproduced by optimisation", "",
            "Generated by `rotor-id reproduce` (rotor_id " + __version__ + "). Measured frequencies: the paper's Table 3. "
            "Geometries: **reconstructions** from Tables 1 and 2 (`measurements/README.md`); the paper publishes no drawings, "
            "so every number below carries the reconstruction's uncertainty. Bands are min-max over the shaft-layout "
            f"reconstructions {', '.join(sorted(studies))} (nominal: {NOMINAL_VARIANT})."]


def _summary_table4(nominal: StudyResult, band_mae) -> list[str]:
    t4, models = table4(), list(PAPER_MODELS)
    L = ["", "## Table 4: minimum mean |error| (%)", ""]
    L.append("| rotor | " + " | ".join(f"{PAPER_MODELS[m]} paper | ours [band]" for m in models) + " |")
    L.append("|---|" + "---|---|" * len(models))
    for r in nominal.rotors:
        cells = []
        for m in models:
            f = nominal.fit(r, m)
            lo, hi = band_mae[m][r]
            cells += [f"{getattr(t4[r], core_model(m).paper_error_column):.1f}", f"{f.min_mae_pct:.1f} [{lo:.1f}, {hi:.1f}]"]
        L.append(f"| {r} | " + " | ".join(cells) + " |")
    return L


def _summary_table5(nominal: StudyResult) -> list[str]:
    t5 = table5()
    L = ["", "## Table 5: parameter at the minimum (ours: at the minimum of the paper's criterion; least-squares fit with 95 % interval)", ""]
    L.append("| rotor | model | paper | ours at min | ours lsq [95 % CI] |")
    L.append("|---|---|---|---|---|")
    for r in nominal.rotors:
        for m in PAPER_MODELS:
            f = nominal.fit(r, m)
            pv = getattr(t5[r], core_model(m).paper_value_field)
            flag = f" (on {f.at_bound} bound)" if f.at_bound else ""
            L.append(f"| {r} | {m} | {_fmt_value(pv, f.unit)} | {_fmt_value(f.value_at_min_mae, f.unit)} | "
                     f"{_fmt_value(f.value, f.unit)} [{f.ci95[0]:.3g}, {f.ci95[1]:.3g}]{flag} |")
    return L


def _summary_table6(nominal: StudyResult) -> list[str]:
    t6 = table6()
    L = ["", "## Table 6: mean |error| (%) with one value for all rotors", ""]
    L.append("Columns: the paper's Table 6; the paper's Table 5 average evaluated on our rotors; our per-rotor optima "
             "averaged (the paper's rule); our joint least squares; our minimax; joint least squares calibrated on the "
             "other eight rotors (leave one out).")
    L.append("")
    for m in PAPER_MODELS:
        vals = {o: nominal.joint[(m, o)] for o in OBJECTIVES}
        unit = vals["lsq"].unit
        L.append(f"**{PAPER_MODELS[m]} ({m})**: shared {vals['lsq'].parameter} = paper rule {_fmt_value(vals['paper_rule'].value, unit)}, "
                 f"lsq {_fmt_value(vals['lsq'].value, unit)}, minimax {_fmt_value(vals['minimax'].value, unit)}; "
                 f"worst |error| lsq {vals['lsq'].worst_abs_error_pct:.1f} %, minimax {vals['minimax'].worst_abs_error_pct:.1f} %.")
        L.append("")
        L.append("| rotor | paper | paper avg on ours | paper rule | lsq | minimax | lsq leave-one-out |")
        L.append("|---|---|---|---|---|---|---|")
        for r in nominal.rotors:
            loo = vals["lsq"].leave_one_out[r][1] if vals["lsq"].leave_one_out else float("nan")
            L.append(f"| {r} | {getattr(t6[r], core_model(m).paper_error_column):.1f} | {nominal.paper_values[m][r]:.1f} | "
                     f"{vals['paper_rule'].mean_abs_error_pct[r]:.1f} | {vals['lsq'].mean_abs_error_pct[r]:.1f} | "
                     f"{vals['minimax'].mean_abs_error_pct[r]:.1f} | {loo:.1f} |")
        L.append("")
    return L


def _summary_differences(nominal: StudyResult, band_mae) -> list[str]:
    t4 = table4()
    rotors, models = nominal.rotors, list(PAPER_MODELS)
    L = ["## Where our numbers differ from the paper's, and why", ""]
    ours = [nominal.fit(r, m).min_mae_pct for r in rotors for m in models]
    paper = [getattr(t4[r], core_model(m).paper_error_column) for r in rotors for m in models]
    lows = [band_mae[m][r][0] for r in rotors for m in models]
    L.append(f"- Our minimum errors on the nominal reconstruction span {min(ours):.1f} to {max(ours):.1f} % "
             f"(best over the reconstruction band: {min(lows):.1f} to {max(lows):.1f} %); the paper's span "
             f"{min(paper):.1f} to {max(paper):.1f} %. Larger everywhere: the reconstructed rotors are not the tested ones.")
    n_pattern, n_total = 0, 0
    for r in rotors:
        for m in models:
            e = nominal.fit(r, m).errors_pct
            n_total += 1
            if e[0] < 0 and e[-1] > 0:
                n_pattern += 1
    L.append(f"- Signature: in {n_pattern} of {n_total} rotor-model fits the first mode is predicted too low and the last "
             "too high: the reconstructed rotors' frequency ratios are wider than the measured ones, which no value of a "
             "stiffness parameter can repair (it moves all modes the same way). That points at the mass and stiffness "
             "distribution along the shaft (shaft steps, core position, ring sizes), which the paper does not publish.")
    best = {m: float(np.mean([band_mae[m][r][0] for r in rotors])) for m in models}
    L.append("- Across the band, the layout that best matches is, per model (mean over rotors of the lowest error): "
             + ", ".join(f"{m} {best[m]:.1f} %" for m in models) + "; the band's width per rotor is the honest uncertainty "
             "of any comparison with the paper.")
    checks = [f.optimum_check_ok for f in nominal.fits if f.optimum_check_ok is not None]
    L.append(f"- Optimiser cross-check: in {sum(checks)} of {len(checks)} fits the least-squares optimum is at or below "
             "the minimum of its cost curve on the grid (the figures' dotted line sits at the curve's minimum).")
    on_bound = [f"{f.rotor}/{f.model}" for f in nominal.fits if f.at_bound]
    if on_bound:
        L.append(f"- Least-squares optimum on a bound (the data do not bound the parameter): {', '.join(on_bound)}.")
    return L


def _summary_ceiling(ceilings: Sequence[tuple[CoreLimits, np.ndarray]]) -> list[str]:
    """The physical ceiling per rotor: measured frequencies above the bonded-steel-core ones name a geometry problem."""
    if not ceilings:
        return []
    L = ["", "## The physical ceiling: the stiffest admissible core", "",
         "Frequencies (Hz) of each reconstructed rotor with the full stack bonded to the shaft at the shaft's steel "
         "modulus (no core model in its admissible range exceeds them, mode by mode), and with the core as bonded dead "
         "mass (the floor), beside the measured ones paired by order. A measured frequency above the ceiling is a "
         "geometry or mass problem of the reconstruction, not a core parameter.", "",
         "| rotor | measured | ceiling | floor | above the ceiling |", "|---|---|---|---|---|"]
    for lim, measured in ceilings:
        n = len(measured)
        above = beyond_ceiling(lim, measured, range(n))
        text = ", ".join(f"mode {i + 1}" for i in above) if above else "none"
        L.append(f"| {lim.rotor} | {', '.join(f'{f:.0f}' for f in measured)} | "
                 f"{', '.join(f'{f:.0f}' for f in lim.ceiling_hz[:n])} | {', '.join(f'{f:.0f}' for f in lim.floor_hz[:n])} | {text} |")
    n_geo = sum(1 for lim, m in ceilings if beyond_ceiling(lim, m, range(len(m))))
    L += ["", f"{n_geo} of {len(ceilings)} rotors have a measured frequency above their ceiling: on those, every fitted "
          "core parameter compensates for the reconstruction's geometry."]
    return L


def _summary(nominal: StudyResult, studies: dict[str, StudyResult], band_mae, inputs, ceilings=()) -> str:
    """``summary.md``: the paper's Tables 4 to 6 beside ours, where and why they differ, the files and inputs."""
    L = (_summary_head(studies) + _summary_table4(nominal, band_mae) + _summary_table5(nominal)
         + _summary_table6(nominal) + _summary_differences(nominal, band_mae) + _summary_ceiling(ceilings))
    L += ["", "## Files", "",
          "`table4_min_error.csv`, `table5_parameters.csv`, `table6_fixed_parameter.csv`, `shared_values.csv`, "
          "`error_curves.csv`, `reconstruction_band.csv`, `results.json`, `figures/fig7..9_error_curves_*.png`, "
          "`figures/table4_comparison.png`.", "", "## Inputs (SHA-256)", ""]
    for path, digest in sorted(inputs.items()):
        L.append(f"- `{path}`: `{digest[:16]}...`")
    return "\n".join(L) + "\n"


def _insert_section(files: dict[str, bytes], section: str) -> None:
    """Put a Markdown section into ``summary.md`` before its list of files."""
    head, sep, tail = files["summary.md"].decode().partition("## Files")
    files["summary.md"] = (head + section + "\n" + sep + tail).encode()


def _rotor_names(rotors: Sequence[str] | None) -> list[str]:
    """The paper's rotor names to study, in the paper's order; an unknown name is an :class:`InputError`."""
    names = paper_rotor_names()
    if rotors is None:
        return names
    unknown = [r for r in rotors if r not in names]
    if unknown or not rotors:
        raise InputError(f"unknown rotor(s) {unknown}; the paper's rotors are {', '.join(names)}", field="rotors")
    return [n for n in names if n in rotors]


def reproduce(
    out_dir: str | Path,
    *,
    band: bool = True,
    rotors: Sequence[str] | None = None,
    executor: Executor | None = None,
    workers: int | None = None,
    progress: bool = False,
    discrepancy: bool = False,
    sections: Sequence[SummarySection] = (),
) -> dict[str, bytes]:
    """Run the study and write its outputs to ``out_dir`` (replaced whole); returns the files written.

    ``band`` adds the other shaft-layout reconstructions. ``rotors`` restricts the study to
    these of the paper's rotors (default: all nine; e.g. for a quick check). The study's independent cases
    (:func:`~rotor_id.paper.study.run_studies`: each model on each reconstruction)
    run on ``executor`` (any :class:`concurrent.futures.Executor`, e.g. a Dask client's
    ``get_executor()``), on a local pool of ``workers`` processes, or, with neither, in this
    process; the files are the same, byte for byte, for any of them. ``progress`` shows tqdm
    bars on stderr (default: nothing written). ``discrepancy`` adds the diagnosis of every
    rotor (:mod:`rotor_id.paper.discrepancy_study`) to the summary, every base model on the nominal
    reconstruction and, with ``band``, the branched model over the band (the shaft layouts and
    :data:`DISCREPANCY_BAND_SAMPLES` members of :mod:`rotor_id.paper.band`): several minutes more, so
    it is off by default. ``sections`` are further studies whose sections join the summary, each
    run on the same executor after the study, in order: a layer above this one passes its own
    (``rotor-id reproduce --fleet`` passes :func:`rotor_id.fleet.paper_study.reproduce_section`,
    the hierarchical calibration with geometry as an unknown, its baselines and the ceiling over
    the prior: about 10 minutes on a loaded 2-core machine).
    """
    names = _rotor_names(rotors)
    rotor_paths = [rotors_dir() / f"{rotor_file_stem(n)}.toml" for n in names]
    modes_path = modes_table3_path()
    refuse_inputs([out_dir], [modes_path, *rotor_paths], label="the output folder")
    root = rotors_dir().parent.parent
    read = {p: _read_hashed(p) for p in [modes_path, *rotor_paths]}
    inputs = {str(p.relative_to(root)): sha for p, (_, sha) in read.items()}
    modes = loads_modes(read[modes_path][0], source=str(modes_path))
    nominal_rotors = [loads_rotor(decode(read[p][0], str(p)), source=str(p)) for p in rotor_paths]
    others = {k: v for k, v in layout_variants().items() if k != NOMINAL_VARIANT} if band else {}
    specs = [StudySpec(NOMINAL_VARIANT, tuple(nominal_rotors))] + [
        StudySpec(name, tuple(reconstruct(n, assumptions) for n in names), BAND_CURVE_POINTS, leave_one_out=False)
        for name, assumptions in others.items()
    ]
    with executor_scope(executor, workers) as pool:
        run = dict(executor=pool, progress=progress)
        studies = run_studies(specs, modes, **run)
        nominal = studies[NOMINAL_VARIANT]
        variants = {name: studies[name] for name in others}
        ceilings = [(core_limits(r), modes[r.name].frequencies_hz) for r in nominal_rotors]
        files = render_outputs(nominal, variants, inputs, ceilings, executor=pool)
        if discrepancy:
            from .discrepancy_study import diagnose_paper_rotors, summary_section

            rows = diagnose_paper_rotors(variants=None if band else (NOMINAL_VARIANT,), band_models=("branched",),
                                         n_samples=DISCREPANCY_BAND_SAMPLES if band else 0, rotors=names, **run)
            _insert_section(files, summary_section(rows))
        for section in sections:
            _insert_section(files, section(executor=pool))
    write_folder(files, out_dir)
    return files
