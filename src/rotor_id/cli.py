"""The ``rotor-id`` command line: parse, call the library, format the result.

Usage::

    rotor-id [--debug] [--version] SUBCOMMAND ...
    rotor-id modes ROTOR.toml --model {shaft,equivalent,api684,unbranched,branched}
             [--param VALUE] [--n-modes N] [--positions X [X ...]]
             [--element-length M] [--json]
    rotor-id fit ROTOR.toml MODES.csv --model {equivalent,unbranched,branched}
             [--shapes SHAPES.csv] [--solver {scipy,ipopt}] [--element-length M] [--json]
    rotor-id calibrate ROTOR.toml [ROTOR.toml ...] --modes MODES.csv
             --model {equivalent,unbranched,branched} [--objective {lsq,minimax,paper_rule}]
             [--element-length M] [--json]
    rotor-id reproduce [--out DIR] [--no-band] [--workers N] [--discrepancy]
    rotor-id diagnose ROTOR.toml MODES.csv [--model {equivalent,unbranched,branched}]
             [--shapes SHAPES.csv] [--no-heldout] [--figures DIR] [--json]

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
:meth:`~rotor_id.fit.result.FitResult.fit_report`. ``calibrate`` finds one
value of the parameter for several rotors (:func:`~rotor_id.fit.joint.calibrate`)
and prints, per rotor, the mean |error| at that value and with the value
calibrated on the other rotors. With ``--json`` both print one object: the
result's ``to_dict()`` plus ``rotor_id_version``, ``options`` and ``inputs``
(each input file's path and the SHA-256 of its bytes), keys sorted, so the
same inputs give byte-identical output. A result that did not converge, sits
on a parameter bound, has competing minima or a doubtful mode pairing is still
a result (exit code 0): its status is in the JSON and, in the human output,
repeated on stderr as warnings.

``diagnose`` tests the base model (default ``branched``) against one rotor's
measured frequencies (:func:`~rotor_id.discrepancy.diagnose`): the chi-square
noise test, and on a discrepancy the missing mechanism with its estimates, the
alternatives and the errors before and after (also held out). With
``--shapes`` it adds the MAC per mode and the COMAC per station of the base
model at its fitted value (:mod:`rotor_id.discrepancy.shapes`). ``--figures
DIR`` writes ``residuals.png``, ``per_mode_values.png`` (and, with shapes,
``mode_shapes.png``), all rendered before any is written. ``--json`` prints
``Diagnosis.to_dict()`` plus ``mode_labels``, ``shapes``, ``rotor_id_version``,
``options`` and ``inputs``.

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
``--debug`` flag adds the traceback. New subcommands register in
:data:`SUBCOMMANDS` (name -> :class:`Subcommand`).

>>> EXIT_CODES["InputError"], EXIT_CODES["ModelError"], EXIT_CODES["SolverError"]
(3, 4, 5)
"""

from __future__ import annotations

import argparse
import hashlib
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

__all__ = [
    "main",
    "build_parser",
    "SUBCOMMANDS",
    "Subcommand",
    "EXIT_CODES",
    "ModesReport",
    "compute_modes",
    "InputFile",
    "read_input",
    "fit_to_json",
    "calibration_to_json",
    "format_calibration_text",
    "diagnosis_to_json",
    "format_diagnosis_text",
    "write_figures",
]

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


_ELEMENT_LENGTH_HELP = "target element length, m (default: shaft length / 50, at most core length / 12 along the core)"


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
        "--element-length", type=_positive_float, metavar="M", help=_ELEMENT_LENGTH_HELP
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


# ================================================================== inputs
@dataclass(frozen=True)
class InputFile:
    """An input file's path (as given), its bytes as read once, and their SHA-256."""

    path: str
    data: bytes
    sha256: str

    def provenance(self) -> dict[str, str]:
        return {"path": self.path, "sha256": self.sha256}


def read_input(path: str | Path) -> InputFile:
    """Read ``path``'s bytes once; a missing or unreadable file is an :class:`InputError`."""
    label = str(path)
    try:
        data = Path(path).read_bytes()
    except OSError as err:
        raise InputError(f"cannot read the file: {err.strerror or err}", file=label) from None
    return InputFile(label, data, hashlib.sha256(data).hexdigest())


def _rotor_from(file: InputFile):
    """The validated rotor parsed from exactly the bytes that were hashed (rules of ``load_rotor``)."""
    from .io import loads_rotor

    try:
        text = file.data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise InputError(f"not UTF-8 text (byte {err.start}): TOML files must be UTF-8", file=file.path) from None
    return loads_rotor(text, source=file.path)


def _rotors_from(files: Sequence[InputFile]) -> list:
    """Rotors of several files, refusing a name used twice (as ``load_rotors`` does)."""
    seen: dict[str, str] = {}
    rotors = []
    for file in files:
        rotor = _rotor_from(file)
        if rotor.name in seen:
            raise InputError(
                f"duplicate rotor name {rotor.name!r}: {seen[rotor.name]} defines it already "
                "(names must be unique among the rotors of a study)",
                file=file.path,
                field="name",
            )
        seen[rotor.name] = file.path
        rotors.append(rotor)
    return rotors


def _measured_sets(modes: InputFile, rotors: Sequence[Any], sources: Sequence[str]) -> list:
    """Each rotor's measured set from the modes file, in the rotors' order.

    One rotor: its rows (or every row of a file without a ``rotor`` column).
    Several: the file must have a ``rotor`` column and rows for each of them.
    The CSV reader takes a path, so it reads the file again after hashing.
    """
    from .io import load_modes

    if len(rotors) == 1:
        name = rotors[0].name
        return [load_modes(modes.path, rotor=name)[name]]
    try:
        sets = load_modes(modes.path)
    except InputError as err:
        if "no 'rotor' column" in err.message:
            raise InputError(
                f"the file has no 'rotor' column, which {len(rotors)} rotors need", file=modes.path, field=err.field
            ) from None
        raise
    out = []
    for rotor, source in zip(rotors, sources):
        if rotor.name not in sets:
            found = ", ".join(repr(n) for n in sets)
            raise InputError(
                f"rotor {rotor.name!r} (from {source}) has no rows in the file (it holds {found})",
                file=modes.path,
                field="rotor",
            )
        out.append(sets[rotor.name])
    return out


def _warn(message: str) -> None:
    """One warning line on stderr, formatted like the library's warnings."""
    print(f"{PROG}: warning: {_one_line(message)}", file=sys.stderr)


def _dumps(obj: dict[str, Any]) -> str:
    """Deterministic JSON: sorted keys, and never NaN or inf (a ValueError if one slipped through)."""
    return json.dumps(obj, indent=2, sort_keys=True, allow_nan=False)


def _with_provenance(result: dict[str, Any], inputs: dict[str, Any], options: dict[str, Any]) -> dict[str, Any]:
    extra = {"rotor_id_version": __version__, "inputs": inputs, "options": options}
    clash = sorted(set(result) & set(extra))
    if clash:  # a result schema change must not silently overwrite provenance
        raise RuntimeError(f"result keys {clash} collide with the CLI's provenance keys")
    return {**result, **extra}


# ======================================================================= fit
_FIT_MODELS = ("equivalent", "unbranched", "branched")


def fit_to_json(result, inputs: dict[str, Any], options: dict[str, Any]) -> dict[str, Any]:
    """The ``--json`` object of ``rotor-id fit``: ``FitResult.to_dict()`` plus provenance."""
    return _with_provenance(result.to_dict(), inputs, options)


def _fit_status_warnings(result) -> list[str]:
    """Everything about a fit's status a reader must not miss (the JSON holds it too)."""
    out = []
    if not result.converged:
        out.append(f"the fit did not converge: {result.status}")
    out.extend(result.warnings)  # bounds, competing minima, pairing, no degrees of freedom
    return list(dict.fromkeys(out))


def _add_fit_arguments(p: argparse.ArgumentParser) -> None:
    from .fit.single import SOLVERS

    p.add_argument("rotor", metavar="ROTOR.toml", help="rotor geometry file")
    p.add_argument("modes", metavar="MODES.csv", help="measured natural frequencies (the rotor's rows are used)")
    p.add_argument("--model", required=True, choices=_FIT_MODELS, help="core model whose parameter is fitted")
    p.add_argument("--shapes", metavar="SHAPES.csv", help="measured mode shapes: pair modes by MAC instead of by order")
    p.add_argument("--solver", choices=SOLVERS, default="scipy", help="least_squares (default) or IPOPT via CasADi")
    p.add_argument("--element-length", type=_positive_float, metavar="M", help=_ELEMENT_LENGTH_HELP)
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the report")


def _run_fit(args: argparse.Namespace) -> int:
    from .fit import fit_rotor
    from .io import load_shapes
    from .models import build_model

    rotor_in = read_input(args.rotor)
    rotor = _rotor_from(rotor_in)
    modes_in = read_input(args.modes)
    measured = _measured_sets(modes_in, [rotor], [rotor_in.path])[0]
    inputs: dict[str, Any] = {"rotor": rotor_in.provenance(), "modes": modes_in.provenance()}
    shapes = None
    if args.shapes is not None:
        shapes_in = read_input(args.shapes)
        shapes = load_shapes(shapes_in.path, rotors=rotor, rotor=rotor.name)[rotor.name]
        inputs["shapes"] = shapes_in.provenance()
    model = build_model(rotor, args.model, element_length_m=args.element_length)
    result = fit_rotor(model, measured, shapes, solver=args.solver)
    if args.json:
        print(_dumps(fit_to_json(result, inputs, {"element_length_m": args.element_length})))
    else:
        print(result.fit_report())
        for message in _fit_status_warnings(result):
            _warn(message)
    return EXIT_OK


# ================================================================= calibrate
def calibration_to_json(result, inputs: dict[str, Any], options: dict[str, Any]) -> dict[str, Any]:
    """The ``--json`` object of ``rotor-id calibrate``: ``JointResult.to_dict()`` plus provenance."""
    return _with_provenance(result.to_dict(), inputs, options)


def _calibration_status_warnings(result) -> list[str]:
    out = []
    if not result.converged:
        out.append(f"the calibration did not converge: {result.status}")
    if result.at_bound is not None:
        out.append(
            f"{result.parameter} sits on its {result.at_bound} bound: the data do not bound it; "
            "its interval is not meaningful"
        )
    return out


def format_calibration_text(result) -> str:
    """The human-readable table of ``rotor-id calibrate``."""
    from .report import format_value

    d = result.to_dict()
    unit = result.unit
    low, high = d["ci95"]
    interval = (
        f"  95% [{format_value(low, unit)}, {format_value(high, unit)}]"
        if low is not None and high is not None
        else f"  (no interval for objective {result.objective})"
        if result.objective != "lsq"
        else "  (no interval)"
    )
    bound = f"  ON {result.at_bound.upper()} BOUND" if result.at_bound else ""
    lines = [
        f"model {result.model}, objective {result.objective}, {len(result.rotors)} rotors",
        f"{result.parameter} = {format_value(result.value, unit)}{interval}{bound}",
        "",
        f"{'rotor':<12}  {'mean |error| %':>14}  {'leave-one-out %':>15}  {'value without it':>16}",
    ]
    loo, loo_values = d["leave_one_out"], d["leave_one_out_values"]
    for name in result.rotors:
        mean = d["per_rotor"][name]
        left_out = "-" if loo is None or loo[name] is None else f"{loo[name]:.2f}"
        without = "-" if loo_values is None or loo_values[name] is None else format_value(loo_values[name], unit)
        lines.append(f"{name:<12}  {mean:>14.2f}  {left_out:>15}  {without:>16}")
    lines += [
        "",
        f"worst |error| over all rotors and modes: {result.worst_abs_error_pct:.2f} %",
        f"converged: {result.converged} ({result.status}); evaluations: {result.evaluations}",
    ]
    return "\n".join(lines)


def _add_calibrate_arguments(p: argparse.ArgumentParser) -> None:
    from .fit.joint import OBJECTIVES

    p.add_argument("rotors", metavar="ROTOR.toml", nargs="+", help="rotor geometry files (distinct rotor names)")
    p.add_argument(
        "--modes", required=True, metavar="MODES.csv", help="measured frequencies of every rotor (a 'rotor' column)"
    )
    p.add_argument("--model", required=True, choices=_FIT_MODELS, help="core model whose one parameter is shared")
    p.add_argument(
        "--objective",
        choices=OBJECTIVES,
        default="lsq",
        help="lsq: weighted least squares over all modes (default); minimax: smallest worst error; "
        "paper_rule: mean of the per-rotor optima",
    )
    p.add_argument("--element-length", type=_positive_float, metavar="M", help=_ELEMENT_LENGTH_HELP)
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the table")


def _run_calibrate(args: argparse.Namespace) -> int:
    from .fit import calibrate
    from .models import build_model

    rotor_ins = [read_input(path) for path in args.rotors]
    rotors = _rotors_from(rotor_ins)
    modes_in = read_input(args.modes)
    measured = _measured_sets(modes_in, rotors, [f.path for f in rotor_ins])
    models = [build_model(r, args.model, element_length_m=args.element_length) for r in rotors]
    result = calibrate(models, measured, args.objective)
    if args.json:
        inputs = {"rotors": [f.provenance() for f in rotor_ins], "modes": modes_in.provenance()}
        print(_dumps(calibration_to_json(result, inputs, {"element_length_m": args.element_length})))
    else:
        print(format_calibration_text(result))
        for message in _calibration_status_warnings(result):
            _warn(message)
    return EXIT_OK


# ================================================================== diagnose
_DIAGNOSE_FIGURES = ("residuals.png", "per_mode_values.png", "mode_shapes.png")


def format_diagnosis_text(d: dict[str, Any], **kwargs: Any) -> str:
    """The human-readable report of ``rotor-id diagnose`` (see :mod:`rotor_id.report_diagnosis`)."""
    from .report_diagnosis import format_diagnosis_text as _format

    return _format(d, **kwargs)


def diagnosis_to_json(diagnosis, inputs: dict[str, Any], options: dict[str, Any],
                      extra: dict[str, Any] | None = None) -> dict[str, Any]:
    """The ``--json`` object of ``rotor-id diagnose``: ``Diagnosis.to_dict()``, ``extra``, provenance."""
    result = diagnosis.to_dict()
    for key, value in (extra or {}).items():
        if key in result:
            raise RuntimeError(f"diagnosis key {key!r} collides with the CLI's extra keys")
        result[key] = value
    return _with_provenance(result, inputs, options)


def write_figures(files: dict[str, bytes], out_dir: str | Path, protect: Sequence[str | Path] = ()) -> list[str]:
    """Write already-rendered ``files`` (name -> bytes) into ``out_dir``, all or nothing as far as the OS allows.

    A missing ``out_dir`` is made as a temporary sibling and renamed into place;
    into an existing folder each file is written to a temporary folder inside it
    and renamed over its name. A target that is one of the ``protect``\\ ed
    files (the inputs), or an ``out_dir`` that is a file, is an :class:`InputError`.
    """
    import os
    import shutil
    import tempfile

    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError("--figures must name a folder, not an existing file", file=str(out))
    guarded = {Path(p).resolve() for p in protect}
    for name in files:
        if (out / name).resolve() in guarded:
            raise InputError(f"--figures would overwrite the input file {out / name}", file=str(out))
    try:
        if not out.exists():
            parent = out.resolve().parent
            parent.mkdir(parents=True, exist_ok=True)
            tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=parent))
            try:
                for name, data in files.items():
                    (tmp / name).write_bytes(data)
                umask = os.umask(0)
                os.umask(umask)
                os.chmod(tmp, 0o777 & ~umask)  # mkdtemp makes it private; the result is an ordinary folder
                os.replace(tmp, out)
            except BaseException:
                shutil.rmtree(tmp, ignore_errors=True)
                raise
        else:
            tmp = Path(tempfile.mkdtemp(prefix=".figures.tmp-", dir=out))
            try:
                for name, data in files.items():
                    (tmp / name).write_bytes(data)
                for name in files:
                    os.replace(tmp / name, out / name)
            finally:
                shutil.rmtree(tmp, ignore_errors=True)
    except OSError as err:
        raise InputError(f"cannot write the figures: {err.strerror or err}", file=str(out)) from None
    return [str(out / name) for name in files]


def _add_diagnose_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("rotor", metavar="ROTOR.toml", help="rotor geometry file")
    p.add_argument("modes", metavar="MODES.csv", help="measured natural frequencies (the rotor's rows are used)")
    p.add_argument("--model", choices=_FIT_MODELS, default="branched", help="base core model (default branched)")
    p.add_argument("--shapes", metavar="SHAPES.csv",
                   help="measured mode shapes: MAC per mode and COMAC per station of the base model's fit")
    p.add_argument("--no-heldout", action="store_true",
                   help="skip the leave-one-mode-out errors (faster)")
    p.add_argument("--figures", metavar="DIR", help="write residuals.png, per_mode_values.png (and mode_shapes.png)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the report")


def _run_diagnose(args: argparse.Namespace) -> int:
    from .discrepancy import diagnose
    from .io import load_shapes
    from .models import build_model
    from .models.extensions import EXTENSIONS
    from .report_diagnosis import parameter_specs

    if args.figures is not None and Path(args.figures).exists() and not Path(args.figures).is_dir():
        raise InputError("--figures must name a folder, not an existing file", file=args.figures)
    rotor_in = read_input(args.rotor)
    rotor = _rotor_from(rotor_in)
    modes_in = read_input(args.modes)
    measured = _measured_sets(modes_in, [rotor], [rotor_in.path])[0]
    inputs: dict[str, Any] = {"rotor": rotor_in.provenance(), "modes": modes_in.provenance()}
    shapes = None
    if args.shapes is not None:
        shapes_in = read_input(args.shapes)
        shapes = load_shapes(shapes_in.path, rotors=rotor, rotor=rotor.name)[rotor.name]
        inputs["shapes"] = shapes_in.provenance()
    diagnosis = diagnose(rotor, measured, args.model, heldout=not args.no_heldout)
    d = diagnosis.to_dict()
    labels = [int(v) for v in measured.labels]
    base = build_model(rotor, args.model)
    specs = parameter_specs(rotor, base)

    comparison = None
    shapes_dict = None
    if shapes is not None:
        from .discrepancy.shapes import compare_shapes

        values = [diagnosis.base.estimates[n] for n in base.parameter_names]
        comparison = compare_shapes(base, values, shapes, labels)
        shapes_dict = comparison.to_dict()

    written: list[str] = []
    if args.figures is not None:
        from . import plots

        unit = base.parameters[0].unit
        files = {
            "residuals.png": plots.diagnosis_residuals_png(diagnosis, labels),
            "per_mode_values.png": plots.per_mode_values_png(diagnosis, unit, labels),
        }
        if comparison is not None:
            core = None if rotor.core is None else (rotor.core.start_m, rotor.core.start_m + rotor.core.length_m)
            files["mode_shapes.png"] = plots.mode_shapes_png(
                comparison, f"{rotor.name}: measured vs {args.model} model mode shapes "
                f"({base.parameter_names[0]} = {values[0]:.4g} {unit})", core_m=core)
        protect = [rotor_in.path, modes_in.path] + ([args.shapes] if args.shapes else [])
        written = write_figures(files, args.figures, protect)

    if args.json:
        options = {"model": args.model, "heldout": not args.no_heldout, "figures": args.figures}
        extra = {"mode_labels": labels, "shapes": shapes_dict,
                 "units": {name: spec.unit for name, spec in specs.items()}}
        print(_dumps(diagnosis_to_json(diagnosis, inputs, options, extra)))
    else:
        mechanisms = {name: ext.mechanism for name, ext in EXTENSIONS.items()}
        mechanisms.setdefault("spurious_mode", "a measured frequency that is no bending mode of the rotor")
        print(format_diagnosis_text(d, labels=labels, measured_hz=[float(f) for f in measured.frequencies_hz],
                                    specs=specs, mechanisms=mechanisms, heldout=not args.no_heldout,
                                    shapes=shapes_dict))
        if written:
            print(f"\n{len(written)} figures written to {args.figures}/ ({', '.join(Path(w).name for w in written)})")
    return EXIT_OK


def _add_reproduce_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", default="reproduce_out", metavar="DIR",
                   help="output folder, replaced whole when the run succeeds (default: reproduce_out)")
    p.add_argument("--no-band", action="store_true",
                   help="skip the other shaft-layout reconstructions (no uncertainty band; faster)")
    p.add_argument("--workers", type=_positive_int, default=2, metavar="N",
                   help="processes for the reconstruction band (default 2)")
    p.add_argument("--discrepancy", action="store_true",
                   help="also diagnose every rotor (rotor_id.discrepancy) and add it to the summary (minutes more)")


def _summary_headline(summary: str) -> str:
    """The summary's Table 4 and its findings: what a run should show on the terminal."""
    sections = summary.split("\n## ")
    keep = [sec for sec in sections if sec.startswith(("Table 4", "Where our numbers differ"))]
    return "\n\n".join("## " + sec.strip() for sec in keep)


def _run_reproduce(args: argparse.Namespace) -> int:
    from .paper.reproduce import reproduce

    files = reproduce(args.out, band=not args.no_band, workers=args.workers, discrepancy=args.discrepancy)
    print(_summary_headline(files["summary.md"].decode()))
    print(f"\n{len(files)} files written to {args.out}/ (summary.md, tables as CSV, figures/)")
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


#: Subcommand name -> definition.
SUBCOMMANDS: dict[str, Subcommand] = {
    "modes": Subcommand(
        help="free-free natural frequencies (and mode-shape deflections) of one rotor and model",
        add_arguments=_add_modes_arguments,
        run=_run_modes,
    ),
    "fit": Subcommand(
        help="fit a core model's parameter to one rotor's measured frequencies",
        add_arguments=_add_fit_arguments,
        run=_run_fit,
    ),
    "calibrate": Subcommand(
        help="one value of a core model's parameter for several rotors, with leave-one-rotor-out errors",
        add_arguments=_add_calibrate_arguments,
        run=_run_calibrate,
    ),
    "diagnose": Subcommand(
        help="test the base model against one rotor's data and name the missing mechanism",
        add_arguments=_add_diagnose_arguments,
        run=_run_diagnose,
    ),
    "reproduce": Subcommand(
        help="the paper's study on the bundled data: Tables 4-6, error curves, reconstruction band",
        add_arguments=_add_reproduce_arguments,
        run=_run_reproduce,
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
