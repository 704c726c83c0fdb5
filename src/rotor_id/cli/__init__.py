"""The ``rotor-id`` command line: parse, call the library, format the result.

Usage::

    rotor-id [--debug] [--quiet] [--version] SUBCOMMAND ...
    rotor-id modes ROTOR.toml --model {shaft,equivalent,api684,unbranched,branched}
             [--param VALUE] [--n-modes N] [--positions X [X ...]]
             [--element-length M] [--method {fe,exact}] [--json]
    rotor-id fit ROTOR.toml MODES.csv --model {equivalent,unbranched,branched}
             [--shapes SHAPES.csv] [--solver {scipy,ipopt}] [--element-length M] [--vary NAMES]
             [--ceiling-draws N] [--json] [--noise-model {budget,measured}] [--repeatability-pct P]
             [--shape-repeatability-pct P]
    rotor-id calibrate ROTOR.toml [ROTOR.toml ...] --modes MODES.csv
             --model {equivalent,unbranched,branched} [--objective {lsq,minimax,paper_rule}]
             [--element-length M] [--json] [--workers N | --scheduler ADDRESS]
             [--noise-model {budget,measured}] [--repeatability-pct P]
             [--hierarchical [--out CAL.json] [--method {laplace,emcee}] [--no-mode-bias] [--ceiling-draws N]
              [--covariate NAME] [--geometry {file,paper}]]
    rotor-id diagnose ROTOR.toml MODES.csv [--model {equivalent,unbranched,branched}]
             [--shapes SHAPES.csv] [--no-heldout] [--workers N | --scheduler ADDRESS] [--figures DIR] [--json]
             [--noise-model {budget,measured}] [--repeatability-pct P] [--shape-repeatability-pct P]
    rotor-id reproduce [--out DIR] [--no-band] [--discrepancy] [--fleet]
             [--workers N | --scheduler ADDRESS]
    rotor-id modal FRF.uff [--rotor ROTOR.toml] [--model {shaft,equivalent,api684,unbranched,branched}]
             [--positions NODE=X ...] [--direction {y,z}] --out MODES.csv [--shapes-out SHAPES.csv]
             [--band F_LOW F_HIGH] [--figures DIR] [--phase] [--json]
    rotor-id export-ross ROTOR.toml --model {shaft,equivalent,api684,unbranched,branched}
             [--param VALUE | --fit FIT.json] --out ROTOR_ROSS.toml [--force] [--element-length M]
    rotor-id predict ROTOR.toml --calibration CAL.json [--model {equivalent,unbranched,branched}]
             [--n-modes N] [--json]
    rotor-id plan ROTOR.toml --model {equivalent,unbranched,branched} [--param V] [--stations N]
             [--candidates X ...] [--band F_LOW F_HIGH] [--modes N] [--frequency-std-pct P] [--sigma-hz S ...]
             [--shape-std S] [--json] [--figures DIR] [--uff-out PLAN.uff] [--csv-out PLAN.csv]

``modes`` prints the model's lowest elastic free-free natural frequencies
(and, with ``--positions``, the mode shapes' deflections there, each mode
normalised to max |w| = 1 over those positions). ``--param`` is the model's
one parameter in SI units (``pt`` as a fraction, ``E_core`` in Pa, ``Kc`` in
N/m); without it the model's default (the paper's Table 5 average) is used.
``--json`` prints exactly one JSON object on stdout. Warnings (e.g.
:class:`~rotor_id.errors.ImplausibleValueWarning`) go to stderr, one line
each, never to stdout.

``fit`` fits the model's parameter to one rotor's measured frequencies (the
rotor's rows of MODES.csv, selected by the geometry's ``name``; a file without
a ``rotor`` column is all that rotor's) and prints
:meth:`~rotor_id.fit.result.FitResult.fit_report`. With ``--vary NAMES`` (comma-separated: the model's parameter, a mechanism of
:mod:`rotor_id.models.extensions` or one of its parameters) several parameters are fitted
(:mod:`rotor_id.fit.vary`), a warning naming each pair the data cannot separate; with
``--shapes`` the report shows the cross-MAC matrix. ``calibrate`` finds one
value of the parameter for several rotors (:func:`~rotor_id.fit.joint.calibrate`)
and prints, per rotor, the mean |error| at that value and with the value
calibrated on the other rotors. With ``--json`` both print one object: the
result's ``to_dict()`` plus ``rotor_id_version``, ``options`` and ``inputs``
(each input file's path and the SHA-256 of its bytes), keys sorted, so the
same inputs give byte-identical output. A result that did not converge, sits
on a parameter bound, has competing minima or a doubtful mode pairing is still
a result (exit code 0): its status is in the JSON and, in the human output,
repeated on stderr as warnings.

``calibrate --hierarchical`` (:func:`rotor_id.fleet.calibrate_fleet`) draws each
rotor's parameter from a population, treats each file's ``[uncertainty]``
entries as geometry nuisances, adds a model-error term, and writes CAL.json
(``--out``) with ``population``, ``per_rotor``, ``leave_one_out`` and
``leave_one_out_summary``; ``predict`` reads it and prints an untested rotor's
predicted frequencies with 50 % and 95 % predictive bands (``--json`` keys
``frequencies_hz``, ``band50_hz``, ``band95_hz``, ``model``, ``calibration``).

``diagnose`` tests the base model (default ``branched``) against one rotor's
measured frequencies (:func:`~rotor_id.discrepancy.diagnose`): the chi-square
noise test, and on a discrepancy the missing mechanism with its estimates, the
alternatives and the errors before and after (also held out). With
``--shapes`` it adds the MAC per mode and the COMAC per station of the base
model at its fitted value (:mod:`rotor_id.modal.shapes`). ``--figures
DIR`` writes ``residuals.png``, ``per_mode_values.png`` (and, with shapes,
``mode_shapes.png``), all rendered before any is written. ``--json`` prints
``Diagnosis.to_dict()`` plus ``mode_labels``, ``shapes``, ``rotor_id_version``,
``options`` and ``inputs``.

``modal`` reads impact-test FRFs from a Universal File (:mod:`rotor_id.io.uff`),
identifies the bending modes automatically (:mod:`rotor_id.modal.ema`: LSCF
poles over model orders and a stated stability rule, seeded by the FE model's
frequencies with ``--rotor``; LSFD shapes) and writes MODES.csv
(``rotor,mode,frequency_hz,std_hz,damping_ratio``) and, with ``--shapes-out``,
SHAPES.csv (``rotor,mode,position_m,amplitude,amplitude_std``), replacing
them; the stable poles left out are listed with their reasons. ``--figures
DIR`` adds ``stabilisation_chart.png`` and ``frf_fit.png``. All outputs are
rendered before any is written; nothing is written on an error. A progress
bar (tqdm, on stderr) only on a terminal and never with ``--quiet``.

``export-ross`` writes the rotor and core model, at ``--param``, the
default or the value of a ``fit --json`` output (whose ``model``, ``rotor``
and ``parameters`` must match), as a ROSS rotor in ROSS's own file format
(:mod:`rotor_id.export.ross`; needs the extra, ``pip install -e '.[ross]'`` in the clone, else exit 4).

``plan`` plans a hammer test (:func:`rotor_id.plan.plan_test`): the accelerometer
stations, the driving point, the band's modes and hammer tip, the expected standard
deviation of the core parameter against uniform stations and effective independence,
and each mechanism's detection strength; ``--uff-out``/``--csv-out`` write the nodes
for the rig (formats.md section 6), ``--figures DIR`` ``plan.png``.

``reproduce`` runs the paper's study on the bundled data
(:mod:`rotor_id.paper.reproduce`) and writes ``summary.md``, CSV tables,
``results.json`` and figures to ``--out`` (replaced whole, only on success).

Exit codes
----------
====  ===================================================================
0     success
1     unexpected internal error (a bug; rerun with ``--debug`` for the traceback)
2     usage error (bad or missing arguments; argparse's own code)
3     bad input (:class:`~rotor_id.errors.InputError`): missing, unreadable or
      malformed rotor, modes or shapes file, a rotor with no rows in the modes
      file, duplicate rotor names, invalid value, ``--positions`` off the shaft
4     model or parameter error (:class:`~rotor_id.errors.ModelError`):
      ``--param`` out of bounds or given to a parameter-free model
5     solver failure (:class:`~rotor_id.errors.SolverError`)
====  ===================================================================

An error is one line on stderr, ``rotor-id: error: <message>``; the global
``--debug`` flag adds the traceback. A reader that closes the pipe early
(``rotor-id modes ... | head``) is no error: the command stops quietly, exit code 0.

Loops over independent cases (``calibrate``: the calibration on all rotors and
each leave-one-out one; ``reproduce``: every rotor, model and joint
calibration of the study) run in this process by default (``reproduce``: on 2
processes), on a local pool with ``--workers N``, or on an existing Dask
distributed cluster with ``--scheduler ADDRESS`` (:mod:`rotor_id.parallel`);
the results are the same for any of them. Long work shows a progress bar on
stderr when it is a terminal; ``--quiet`` (before or after the subcommand)
turns it off.

Layout: one module per subcommand (``modes``, ``fit``, ``calibrate``,
``diagnose``, ``reproduce``, ``modal``, ``predict``), each with ``HELP``, ``add_arguments(parser)``
and ``run(args) -> exit code``, parsing and formatting only; what they share
is in :mod:`._common`. A new subcommand is one module and one line in
:data:`SUBCOMMANDS`. Heavy libraries are imported inside ``run``, so
``rotor-id --version`` and ``--help`` start fast.

>>> EXIT_CODES["InputError"], EXIT_CODES["ModelError"], EXIT_CODES["SolverError"]
(3, 4, 5)
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import traceback
import warnings
from typing import Sequence

from .. import __version__
from ..errors import InputError, ModelError, RotorIdError, SolverError
from ._common import EXIT_OK, PROG, one_line

__all__ = ["main", "build_parser", "SUBCOMMANDS", "EXIT_CODES", "exit_code_for"]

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

#: Subcommand name -> its module in this package (``HELP``, ``add_arguments``, ``run``).
SUBCOMMANDS: dict[str, str] = {
    "modes": "modes",
    "fit": "fit",
    "calibrate": "calibrate",
    "diagnose": "diagnose",
    "reproduce": "reproduce",
    "modal": "modal",
    "export-ross": "export_ross",
    "predict": "predict",
    "plan": "plan",
}


def exit_code_for(err: BaseException) -> int:
    """The documented exit code for an exception raised by a subcommand."""
    for cls, code in _ERROR_EXIT:
        if isinstance(err, cls):
            return code
    return EXIT_INTERNAL


def _subcommand(name: str):
    return importlib.import_module(f".{SUBCOMMANDS[name]}", __name__)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Laminated-core rotor models: modal analysis and model updating.",
        epilog="exit codes: 0 ok, 1 internal error, 2 usage, 3 bad input, 4 model/parameter error, 5 solver failure",
    )
    parser.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    parser.add_argument("--debug", action="store_true", help="show the traceback of an error")
    parser.add_argument("--quiet", action="store_true", help="no progress bar (shown only on a terminal anyway)")
    sub = parser.add_subparsers(dest="command", metavar="SUBCOMMAND", required=True)
    for name in SUBCOMMANDS:
        module = _subcommand(name)
        # argparse %-formats a subcommand's help (not its description): a literal % is written %%
        p = sub.add_parser(name, help=module.HELP.replace("%", "%%"), description=module.HELP)
        # --debug is also accepted after the subcommand; SUPPRESS keeps the global value otherwise
        p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS)
        p.add_argument("--quiet", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS)
        module.add_arguments(p)
    return parser


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:  # noqa: ANN001
    print(f"{PROG}: warning: {one_line(message)}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``rotor-id`` with ``argv`` (default ``sys.argv[1:]``); returns the exit code.

    A reader that closes the pipe early (``rotor-id modes ... | head``) is no error: the
    command stops quietly with exit code 0, its remaining output discarded (the recipe of
    Python's documentation on SIGPIPE: stdout is pointed at the null device, so the
    interpreter's final flush cannot fail either).
    """
    try:
        code = _main(argv)
        sys.stdout.flush()  # a broken pipe surfaces here, inside the handler, not at exit
        return code
    except BrokenPipeError:
        _discard_stdout()
        return EXIT_OK


def _discard_stdout() -> None:
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (AttributeError, OSError, ValueError):  # stdout is not a file (a test's capture): nothing to flush
        pass


def _main(argv: Sequence[str] | None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # usage error (2), --help or --version (0)
        return exc.code if isinstance(exc.code, int) else (EXIT_OK if exc.code is None else EXIT_USAGE)
    with warnings.catch_warnings():
        warnings.simplefilter("default")
        # a library's deprecations are for its callers' developers, not for a user of the command
        # (e.g. an older matplotlib's use of pyparsing names deprecated in pyparsing 3.3); ours still show
        warnings.filterwarnings("ignore", category=DeprecationWarning)
        warnings.filterwarnings("default", category=DeprecationWarning, module=r"rotor_id(\.|$)")
        warnings.showwarning = _show_warning
        try:
            return _subcommand(args.command).run(args)
        except RotorIdError as err:
            if args.debug:
                traceback.print_exc(file=sys.stderr)
            print(f"{PROG}: error: {one_line(err)}", file=sys.stderr)
            return exit_code_for(err)
        except BrokenPipeError:
            raise  # the reader left: handled in main, not an internal error
        except Exception as err:  # noqa: BLE001 - the CLI's last line of defence
            if args.debug:
                traceback.print_exc(file=sys.stderr)
            hint = "" if args.debug else " (rerun with --debug for the traceback)"
            print(f"{PROG}: internal error: {type(err).__name__}: {one_line(err)}{hint}", file=sys.stderr)
            return EXIT_INTERNAL

if __name__ == "__main__":
    sys.exit(main())
