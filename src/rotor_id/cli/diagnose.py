"""``rotor-id diagnose``: is the base model consistent with the data, and what is missing (parse and format only)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import InputError
from ._noise import add_noise_arguments, noise_options, shape_noise_option
from ._common import EXIT_OK, FIT_MODEL_CHOICES, add_executor_arguments, dumps, executor_from, read_one_rotor, with_provenance

HELP = "test the base model against one rotor's data and name the missing mechanism"
#: Processes the held-out folds run on by default: none (in this process). The pool costs no
#: measurable CPU (forked with the built models: 6.12 s user with 2, 6.13 s with 1 on 225IIP with an
#: end mass and shapes), but on 2 cores loaded 17 deep by others it did not pay: one process took
#: 0.80-1.07 (median 0.98) of the time of two over 9 cases (benchmarks/bench_diagnose_cli.py
#: --variant "--workers 1"). ``--workers 2`` runs the folds side by side where cores are free.
HELDOUT_WORKERS = None


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("rotor", metavar="ROTOR.toml", help="rotor geometry file")
    p.add_argument("modes", metavar="MODES.csv", help="measured natural frequencies (the rotor's rows are used)")
    p.add_argument("--model", choices=FIT_MODEL_CHOICES, default="branched", help="base core model (default branched)")
    p.add_argument("--shapes", metavar="SHAPES.csv",
                   help="measured mode shapes: fitted with the frequencies in every fit; MAC per mode and COMAC per station at the base fit")
    p.add_argument("--no-heldout", action="store_true",
                   help="skip the leave-one-mode-out errors (faster)")
    add_executor_arguments(p, default_workers=HELDOUT_WORKERS)  # the held-out folds' processes
    p.add_argument("--figures", metavar="DIR", help="write residuals.png, per_mode_values.png (and mode_shapes.png)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the report")
    add_noise_arguments(p, shapes=True)


def _figures(diagnosis, rotor, base, comparison, values, labels, model_name: str) -> dict[str, bytes]:
    from .. import plots

    unit = base.parameters[0].unit
    files = {
        "residuals.png": plots.diagnosis_residuals_png(diagnosis, labels),
        "per_mode_values.png": plots.per_mode_values_png(diagnosis, unit, labels),
    }
    if comparison is not None:
        core = None if rotor.core is None else (rotor.core.start_m, rotor.core.end_m)
        files["mode_shapes.png"] = plots.mode_shapes_png(
            comparison, f"{rotor.name}: measured vs {model_name} model mode shapes "
            f"({base.parameter_names[0]} = {values[0]:.4g} {unit})", core_m=core)
    return files


def run(args: argparse.Namespace) -> int:
    from ..discrepancy import diagnose
    from ..report.budget import format_budget, format_shape_budget
    from ..io.atomic import write_into_folder
    from ..models.spec import PROCESS_MODELS, ModelSpec
    from ..discrepancy.sides import SIDELESS_MECHANISMS
    from ..models.extensions import EXTENSIONS
    from ..report.diagnosis import format_diagnosis_text, parameter_specs

    if args.figures is not None and Path(args.figures).exists() and not Path(args.figures).is_dir():
        raise InputError("--figures must name a folder, not an existing file", file=args.figures)
    case = read_one_rotor(args.rotor, args.modes, args.shapes)
    rotor, measured, shapes, inputs = case.rotor, case.measured, case.shapes, case.inputs
    noise_model, repeatability_pct = noise_options(args)
    shape_pct = shape_noise_option(args)
    with executor_from(args) as where:  # the budget (by default) becomes every fit's sigma inside diagnose
        diagnosis = diagnose(rotor, measured, args.model, heldout=not args.no_heldout, shapes=shapes,
                             noise_model=noise_model, repeatability_pct=repeatability_pct,
                             shape_repeatability_pct=shape_pct, **where)
    budget = diagnosis.error_budget
    labels = [int(v) for v in measured.labels]
    # names and specs only (the numbers come from the diagnosis's mesh): the error budget's base, built once
    base = PROCESS_MODELS.get(ModelSpec(args.model), rotor)
    specs = parameter_specs(rotor, base)
    values = [diagnosis.base.estimates[n] for n in base.parameter_names]
    comparison = diagnosis.shape_comparison  # MAC/COMAC on the mesh the diagnosis decided on
    shapes_dict = None if comparison is None else comparison.to_dict()

    written: list[Path] = []
    if args.figures is not None:
        files = _figures(diagnosis, rotor, base, comparison, values, labels, args.model)
        written = write_into_folder(files, args.figures, protect=case.paths)

    if args.json:
        result = diagnosis.to_dict()
        extra = {"mode_labels": labels, "shapes": shapes_dict, "units": {name: spec.unit for name, spec in specs.items()}}
        clash = sorted(set(result) & set(extra))
        if clash:
            raise RuntimeError(f"diagnosis keys {clash} collide with the CLI's extra keys")
        options = {"model": args.model, "heldout": not args.no_heldout, "figures": args.figures,
                   "noise_model": noise_model, "repeatability_pct": repeatability_pct,
                   "shape_repeatability_pct": shape_pct}
        print(dumps(with_provenance({**result, **extra}, inputs, options)))
    else:
        mechanisms = {name: ext.mechanism for name, ext in EXTENSIONS.items()}
        mechanisms.setdefault("spurious_mode", "a measured frequency that is no bending mode of the rotor")
        mechanisms.update(SIDELESS_MECHANISMS)  # a one-sided mechanism named without its side
        print(format_diagnosis_text(diagnosis, labels=labels, measured_hz=[float(f) for f in measured.frequencies_hz],
                                    specs=specs, mechanisms=mechanisms, heldout=not args.no_heldout,
                                    shapes=comparison))
        if budget is not None:
            print(format_budget(budget, title="[[Error budget]]  (every fit's sigma)"))
        if diagnosis.shape_error_budget is not None:
            print(format_shape_budget(diagnosis.shape_error_budget,
                                      title="[[Shape error budget]]  (every fit's shapes' sigma)"))
        if written:
            print(f"\n{len(written)} figures written to {args.figures}/ ({', '.join(w.name for w in written)})")
    return EXIT_OK
