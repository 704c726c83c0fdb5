"""``rotor-id calibrate``: one shared core parameter for several rotors (parse and format only)."""

from __future__ import annotations

import argparse

from ..errors import InputError
from ._common import (
    ELEMENT_LENGTH_HELP,
    EXIT_OK,
    FIT_MODEL_CHOICES,
    add_executor_arguments,
    dumps,
    executor_from,
    measured_sets,
    positive_float,
    read_input,
    rotors_from,
    show_progress,
    warn,
    with_provenance,
)
from ._noise import add_noise_arguments, noise_options
from .fit import status_lines as fit_status_lines

HELP = "one value of a core model's parameter for several rotors, with leave-one-rotor-out errors"
#: As ``rotor_id.fit.joint.OBJECTIVES`` (tests/test_cli.py checks they agree).
OBJECTIVE_CHOICES = ("lsq", "minimax", "paper_rule")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("rotors", metavar="ROTOR.toml", nargs="+", help="rotor geometry files (distinct rotor names)")
    p.add_argument(
        "--modes", required=True, metavar="MODES.csv", help="measured frequencies of every rotor (a 'rotor' column)"
    )
    p.add_argument("--model", required=True, choices=FIT_MODEL_CHOICES, help="core model whose one parameter is shared")
    p.add_argument(
        "--objective",
        choices=OBJECTIVE_CHOICES,
        default="lsq",
        help="lsq: weighted least squares over all modes (default); minimax: smallest worst error; "
        "paper_rule: mean of the per-rotor optima",
    )
    p.add_argument("--element-length", type=positive_float, metavar="M", help=ELEMENT_LENGTH_HELP)
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    h = p.add_argument_group("hierarchical (multilevel) calibration: rotor_id.fleet")
    h.add_argument(
        "--hierarchical", action="store_true",
        help="each rotor's parameter from a population, geometry nuisances from each file's [uncertainty] table, "
        "a model-error term; leave-one-rotor-out predictions (needs --out)",
    )  # fmt: skip
    h.add_argument("--out", metavar="CAL.json", help="write the calibration (for rotor-id predict); replaced whole")
    h.add_argument("--method", choices=("laplace", "emcee"), default="laplace", help="posterior: Laplace (default) or the emcee sampler")
    h.add_argument("--no-mode-bias", action="store_true", help="no bias per mode shared by the rotors (default: one from 5 rotors on)")
    h.add_argument("--covariate", action="append", default=[], metavar="NAME", help="a Table 2 ratio as covariate of the population (at most twice)")
    h.add_argument(
        "--geometry", choices=("file", "paper"), default="file",
        help="nuisances: the files' [uncertainty] tables (default), or the paper reconstruction's free choices "
        "(rotors named as in the paper; the file then only names the rotor)",
    )  # fmt: skip
    h.add_argument(
        "--ceiling-draws", type=int, default=0, metavar="N",
        help="also the probability that each measured frequency lies above the physical ceiling over each rotor's "
        "geometry prior, from N rebuilt draws (default 0: not computed; 100 gives a standard error <= 0.05)",
    )  # fmt: skip
    add_noise_arguments(p)
    add_executor_arguments(p)


def status_lines(result) -> list[str]:
    """A calibration's status lines for stderr: its warnings, written by the library (as a fit's)."""
    return fit_status_lines(result)


def run(args: argparse.Namespace) -> int:
    noise_model, repeatability_pct = noise_options(args)
    if args.hierarchical:
        if noise_model != "budget" or repeatability_pct is not None:
            raise InputError("--noise-model and --repeatability-pct apply to the single-value calibration; "
                             "--hierarchical has its own model-error term", field="--noise-model")
        return _run_hierarchical(args)
    if args.ceiling_draws:
        raise InputError("--ceiling-draws needs --hierarchical", field="--ceiling-draws")
    for flag in ("out", "covariate"):
        if getattr(args, flag):
            raise InputError(f"--{flag} needs --hierarchical", field=f"--{flag}")
    from ..fit.batch import calibrate_many
    from ..fit.budgeted_joint import calibrate_budgeted
    from ..models import ModelOptions, ModelSpec
    from ..report.budget import format_budget
    from ..report.calibration import format_calibration_text

    rotor_ins = [read_input(path) for path in args.rotors]
    rotors = rotors_from(rotor_ins)
    modes_in = read_input(args.modes)
    measured = measured_sets(modes_in, rotors, [f.path for f in rotor_ins])
    spec = ModelSpec(args.model, ModelOptions(element_length_m=args.element_length))
    with executor_from(args) as run:
        if noise_model == "budget":
            budgeted = calibrate_budgeted(rotors, measured, spec, args.objective,
                                          repeatability_pct=repeatability_pct, progress=show_progress(args), **run)
            result, out = budgeted.result, budgeted.to_dict()
        else:
            budgeted = None
            result = calibrate_many(rotors, measured, spec, (args.objective,),
                                    progress=show_progress(args), **run)[args.objective]
            out = {**result.to_dict(), "noise_model": "measured"}
    if args.json:
        inputs = {"rotors": [f.provenance() for f in rotor_ins], "modes": modes_in.provenance()}
        print(dumps(with_provenance(out, inputs, {"element_length_m": args.element_length, "noise_model": noise_model,
                                                  "repeatability_pct": repeatability_pct})))
    else:
        print(format_calibration_text(result))
        for name, budget in zip(result.rotors, budgeted.budgets if budgeted is not None else ()):
            print(format_budget(budget, title=f"[[Error budget {name}]]"))
        for message in status_lines(result):
            warn(message)
    return EXIT_OK


def _run_hierarchical(args: argparse.Namespace) -> int:
    from ..fleet.calibration import calibrate_fleet
    from ..fleet.geometry import geometry_for
    from ..io.atomic import refuse_inputs, write_file
    from ..models import ModelOptions, ModelSpec
    from ..report.fleet import format_fleet_text

    if args.out is None:
        raise InputError("--hierarchical needs --out CAL.json (the calibration that rotor-id predict reads)", field="--out")
    if args.objective != "lsq":
        raise InputError("--objective applies to the single-value calibration, not --hierarchical", field="--objective")
    if args.ceiling_draws < 0:
        raise InputError(f"must not be negative, got {args.ceiling_draws}", field="--ceiling-draws")
    if len(args.covariate) > 2:
        raise InputError(f"at most two covariates (nine rotors cannot carry more), got {args.covariate}", field="--covariate")
    rotor_ins = [read_input(path) for path in args.rotors]
    modes_in = read_input(args.modes)
    refuse_inputs([args.out], [f.path for f in rotor_ins] + [modes_in.path], label="--out")
    rotors = rotors_from(rotor_ins)
    measured = measured_sets(modes_in, rotors, [f.path for f in rotor_ins])
    geometries = [geometry_for(r, args.geometry) for r in rotors]
    with executor_from(args) as run:
        cal = calibrate_fleet(
            geometries, measured, ModelSpec(args.model, ModelOptions(element_length_m=args.element_length)),
            covariates=args.covariate, method=args.method, mode_bias=False if args.no_mode_bias else None,
            ceiling_draws=args.ceiling_draws, **run,
        )  # fmt: skip
    inputs = {"rotors": [f.provenance() for f in rotor_ins], "modes": modes_in.provenance()}
    options = {"element_length_m": args.element_length, "method": args.method, "covariates": args.covariate,
               "geometry": args.geometry, "no_mode_bias": args.no_mode_bias, "ceiling_draws": args.ceiling_draws}  # fmt: skip
    text = dumps(with_provenance(cal.to_dict(), inputs, options))
    write_file(args.out, (text + "\n").encode(), overwrite=True)
    if args.json:
        print(text)
    else:
        print(format_fleet_text(cal))
    return EXIT_OK
