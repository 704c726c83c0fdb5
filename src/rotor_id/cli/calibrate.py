"""``rotor-id calibrate``: one shared core parameter for several rotors (parse and format only)."""

from __future__ import annotations

import argparse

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
    add_executor_arguments(p)


def status_lines(result) -> list[str]:
    """A calibration's status lines for stderr."""
    out = [] if result.converged else [f"the calibration did not converge: {result.status}"]
    if result.at_bound is not None:
        out.append(
            f"{result.parameter} sits on its {result.at_bound} bound: the data do not bound it; "
            "its interval is not meaningful"
        )
    return out


def run(args: argparse.Namespace) -> int:
    from ..fit.batch import calibrate_many
    from ..models.base import ModelOptions
    from ..report.calibration import format_calibration_text

    rotor_ins = [read_input(path) for path in args.rotors]
    rotors = rotors_from(rotor_ins)
    modes_in = read_input(args.modes)
    measured = measured_sets(modes_in, rotors, [f.path for f in rotor_ins])
    options = ModelOptions(element_length_m=args.element_length)
    with executor_from(args) as run:
        result = calibrate_many(rotors, measured, args.model, (args.objective,), options=options,
                                progress=show_progress(args), **run)[args.objective]
    if args.json:
        inputs = {"rotors": [f.provenance() for f in rotor_ins], "modes": modes_in.provenance()}
        print(dumps(with_provenance(result.to_dict(), inputs, {"element_length_m": args.element_length})))
    else:
        print(format_calibration_text(result))
        for message in status_lines(result):
            warn(message)
    return EXIT_OK
