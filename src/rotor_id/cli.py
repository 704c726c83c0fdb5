"""The ``rotor-id`` command line: parse, call the library, format the result.

Usage::

    rotor-id [--debug] [--version] SUBCOMMAND ...
    rotor-id modes ROTOR.toml --model {shaft,equivalent,api684,unbranched,branched}
             [--param VALUE] [--n-modes N] [--positions X [X ...]]
             [--element-length M] [--json]

``modes`` prints the model's lowest elastic free-free natural frequencies
(and, with ``--positions``, the mode shapes' deflections there, each mode
normalised to max |w| = 1 over those positions). ``--param`` is the model's
one parameter in SI units (``pt`` as a fraction, ``E_core`` in Pa, ``Kc`` in
N/m); without it the model's default (the paper's Table 5 average) is used.
``--json`` prints exactly one JSON object on stdout. Warnings (e.g.
:class:`~rotor_id.errors.ImplausibleValueWarning`) go to stderr, one line
each, never to stdout.

Exit codes
----------
====  ===================================================================
0     success
1     unexpected internal error (a bug; rerun with ``--debug`` for the traceback)
2     usage error (bad or missing arguments; argparse's own code)
3     bad input (:class:`~rotor_id.errors.InputError`): missing, unreadable or
      malformed rotor file, invalid value, ``--positions`` off the shaft
4     model or parameter error (:class:`~rotor_id.errors.ModelError`):
      ``--param`` out of bounds or given to a parameter-free model
5     solver failure (:class:`~rotor_id.errors.SolverError`)
====  ===================================================================

An error is one line on stderr, ``rotor-id: error: <message>``; the global
``--debug`` flag adds the traceback. New subcommands register in
:data:`SUBCOMMANDS` (name -> :class:`Subcommand`).

>>> EXIT_CODES["InputError"], EXIT_CODES["ModelError"], EXIT_CODES["SolverError"]
(3, 4, 5)
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import traceback
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from . import __version__
from .errors import InputError, ModelError, RotorIdError, SolverError

__all__ = ["main", "build_parser", "SUBCOMMANDS", "Subcommand", "EXIT_CODES", "ModesReport", "compute_modes"]

PROG = "rotor-id"

EXIT_OK = 0
EXIT_INTERNAL = 1
EXIT_USAGE = 2
EXIT_INPUT = 3
EXIT_MODEL = 4
EXIT_SOLVER = 5

#: Exit code per error class name (documented in the module docstring and the README).
EXIT_CODES: dict[str, int] = {"InputError": EXIT_INPUT, "ModelError": EXIT_MODEL, "SolverError": EXIT_SOLVER}
_ERROR_EXIT: tuple[tuple[type[RotorIdError], int], ...] = (
    (InputError, EXIT_INPUT),
    (ModelError, EXIT_MODEL),
    (SolverError, EXIT_SOLVER),
)


def exit_code_for(err: BaseException) -> int:
    """The documented exit code for an exception raised by a subcommand."""
    for cls, code in _ERROR_EXIT:
        if isinstance(err, cls):
            return code
    return EXIT_INTERNAL


def _one_line(text: object) -> str:
    """``text`` with its lines joined, so a message is always one line on stderr."""
    return " ".join(str(text).split())


# ====================================================================== modes
@dataclass(frozen=True)
class ModesReport:
    """What ``rotor-id modes`` computed, ready to format (plain Python/NumPy values)."""

    rotor_name: str
    rotor_file: str
    model: str
    parameter: dict[str, Any] | None
    n_dof: int
    total_mass_kg: float
    frequencies_hz: np.ndarray
    positions_m: np.ndarray | None = None
    shapes: np.ndarray | None = None  # (n_modes, n_positions), each row max |.| = 1


def _normalise_rows(a: np.ndarray) -> np.ndarray:
    """Each row scaled to max |.| = 1 (an all-zero row is left as is)."""
    peak = np.max(np.abs(a), axis=1, keepdims=True)
    return a / np.where(peak > 0.0, peak, 1.0)


def compute_modes(
    path: str | Path,
    model_name: str,
    param: float | None = None,
    n_modes: int = 4,
    positions_m: Sequence[float] | None = None,
    element_length_m: float | None = None,
) -> ModesReport:
    """Load the rotor, build the model, solve; raises the library's :class:`RotorIdError`\\ s."""
    from .io import load_rotor
    from .modal import solve_modes
    from .models import build_model

    rotor = load_rotor(path)
    model = build_model(rotor, model_name, element_length_m=element_length_m)
    if param is not None and model.n_parameters == 0:
        raise ModelError(f"model {model_name!r} has no free parameter: drop --param")
    values = model.check_values(None if param is None else [param])
    if positions_m is not None:
        x = np.asarray(positions_m, dtype=float)
        length = rotor.shaft_length_m
        bad = [float(v) for v in x if not (math.isfinite(v) and -1e-12 <= v <= length + 1e-12)]
        if bad:
            raise InputError(f"position(s) {bad} m lie off the shaft (0 to {length:.6g} m)", field="--positions")
    modes = solve_modes(model, values, n_modes=n_modes)
    parameter = None
    if model.n_parameters:
        spec = model.parameters[0]
        parameter = {"name": spec.name, "value": float(values[0]), "unit": spec.unit}
    shapes = None
    if positions_m is not None:
        shapes = _normalise_rows(modes.deflection_at(x).T)
    return ModesReport(
        rotor_name=rotor.name,
        rotor_file=str(path),
        model=model.name,
        parameter=parameter,
        n_dof=model.n_dof,
        total_mass_kg=model.total_mass_kg(values),
        frequencies_hz=np.asarray(modes.frequencies_hz, dtype=float),
        positions_m=None if positions_m is None else x,
        shapes=shapes,
    )


def modes_to_json(report: ModesReport) -> dict[str, Any]:
    """The ``--json`` object of ``rotor-id modes``."""
    out: dict[str, Any] = {
        "rotor_id_version": __version__,
        "rotor": report.rotor_name,
        "rotor_file": report.rotor_file,
        "model": report.model,
        "parameter": report.parameter,
        "n_dof": report.n_dof,
        "total_mass_kg": float(report.total_mass_kg),
        "frequencies_hz": [float(f) for f in report.frequencies_hz],
    }
    if report.positions_m is not None:
        out["positions_m"] = [float(x) for x in report.positions_m]
        out["shapes"] = [[float(v) for v in row] for row in report.shapes]
    return out


def _parameter_text(parameter: dict[str, Any] | None) -> str:
    if parameter is None:
        return "no free parameter"
    unit = "" if parameter["unit"] == "1" else f" {parameter['unit']}"
    return f"{parameter['name']} = {parameter['value']:.6g}{unit}"


def format_modes_text(report: ModesReport) -> str:
    """The human-readable table of ``rotor-id modes``."""
    lines = [
        f"rotor {report.rotor_name} ({report.rotor_file})",
        f"model {report.model}: {_parameter_text(report.parameter)}",
        f"{report.n_dof} DOFs, model mass {report.total_mass_kg:.6g} kg",
        "",
    ]
    header = f"{'mode':>4}  {'frequency_Hz':>12}"
    if report.positions_m is not None:
        header += "".join(f"  {f'w(x={x:.4g} m)':>14}" for x in report.positions_m)
    lines.append(header)
    for i, f in enumerate(report.frequencies_hz):
        row = f"{i + 1:>4}  {f:>12.2f}"
        if report.shapes is not None:
            row += "".join(f"  {v:>14.4f}" for v in report.shapes[i])
        lines.append(row)
    if report.positions_m is not None:
        lines.append("")
        lines.append("deflections: each mode normalised to max |w| = 1 over the positions given")
    return "\n".join(lines)


def _add_modes_arguments(p: argparse.ArgumentParser) -> None:
    from .models import MODEL_NAMES

    p.add_argument("rotor", metavar="ROTOR.toml", help="rotor geometry file (shared/formats.md section 1)")
    p.add_argument("--model", required=True, choices=MODEL_NAMES, help="core model")
    p.add_argument(
        "--param",
        type=float,
        metavar="VALUE",
        help="the model's parameter in SI units: pt as a fraction, E_core in Pa, Kc in N/m "
        "(default: the paper's Table 5 average)",
    )
    p.add_argument("--n-modes", type=_positive_int, default=4, metavar="N", help="elastic modes to report (default 4)")
    p.add_argument("--positions", type=float, nargs="+", metavar="X", help="axial positions for the deflections, m")
    p.add_argument(
        "--element-length", type=_positive_float, metavar="M", help="target element length, m (default: shaft length / 80)"
    )
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the table")


def _run_modes(args: argparse.Namespace) -> int:
    report = compute_modes(
        args.rotor,
        args.model,
        param=args.param,
        n_modes=args.n_modes,
        positions_m=args.positions,
        element_length_m=args.element_length,
    )
    if args.json:
        print(json.dumps(modes_to_json(report), indent=2, allow_nan=False))
    else:
        print(format_modes_text(report))
    return EXIT_OK


# ================================================================ framework
def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


@dataclass(frozen=True)
class Subcommand:
    """One subcommand: its help line, how it adds its arguments, and its handler (-> exit code)."""

    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]


#: Subcommand name -> definition. Later: fit, calibrate, diagnose, reproduce.
SUBCOMMANDS: dict[str, Subcommand] = {
    "modes": Subcommand(
        help="free-free natural frequencies (and mode-shape deflections) of one rotor and model",
        add_arguments=_add_modes_arguments,
        run=_run_modes,
    ),
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Laminated-core rotor models: modal analysis and model updating.",
        epilog="exit codes: 0 ok, 1 internal error, 2 usage, 3 bad input, 4 model/parameter error, 5 solver failure",
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    parser.add_argument("--debug", action="store_true", help="show the traceback of an error")
    sub = parser.add_subparsers(dest="command", metavar="SUBCOMMAND", required=True)
    for name, cmd in SUBCOMMANDS.items():
        p = sub.add_parser(name, help=cmd.help, description=cmd.help)
        # --debug is also accepted after the subcommand; SUPPRESS keeps the global value otherwise
        p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS)
        cmd.add_arguments(p)
    return parser


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:  # noqa: ANN001
    print(f"{PROG}: warning: {_one_line(message)}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``rotor-id`` with ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # usage error (2), --help or --version (0)
        return exc.code if isinstance(exc.code, int) else (EXIT_OK if exc.code is None else EXIT_USAGE)
    with warnings.catch_warnings():
        warnings.simplefilter("default")
        warnings.showwarning = _show_warning
        try:
            return SUBCOMMANDS[args.command].run(args)
        except RotorIdError as err:
            if args.debug:
                traceback.print_exc(file=sys.stderr)
            print(f"{PROG}: error: {_one_line(err)}", file=sys.stderr)
            return exit_code_for(err)
        except Exception as err:  # noqa: BLE001 - the CLI's last line of defence
            if args.debug:
                traceback.print_exc(file=sys.stderr)
            hint = "" if args.debug else " (rerun with --debug for the traceback)"
            print(f"{PROG}: internal error: {type(err).__name__}: {_one_line(err)}{hint}", file=sys.stderr)
            return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
