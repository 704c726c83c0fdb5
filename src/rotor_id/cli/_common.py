"""What every subcommand shares: reading inputs once (bytes + SHA-256), provenance, argument types, stderr lines."""

from __future__ import annotations

import argparse
import hashlib
import math
import sys
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator, Sequence

from .. import __version__
from ..core_models import RegisteredNames, core_model_names, fitted_core_models
from ..errors import InputError

__all__ = [
    "PROG",
    "EXIT_OK",
    "ELEMENT_LENGTH_HELP",
    "MODEL_CHOICES",
    "FIT_MODEL_CHOICES",
    "InputFile",
    "read_input",
    "rotor_from",
    "rotors_from",
    "measured_sets",
    "shapes_from",
    "OneRotorInputs",
    "read_one_rotor",
    "one_line",
    "warn",
    "dumps",
    "with_provenance",
    "positive_int",
    "positive_float",
    "add_executor_arguments",
    "executor_from",
    "show_progress",
]

PROG = "rotor-id"
EXIT_OK = 0
ELEMENT_LENGTH_HELP = "target element length, m (default: shaft length / 50, at most core length / 12 along the core)"
#: The core models, from their records (:mod:`rotor_id.core_models`, which imports nothing heavy, so
#: that ``--help`` and ``--version`` need not import CasADi), read when the arguments are parsed (a
#: model registered after this import is a choice).
MODEL_CHOICES = RegisteredNames(core_model_names)
#: The models with a core parameter to fit.
FIT_MODEL_CHOICES = RegisteredNames(fitted_core_models)


@dataclass(frozen=True)
class InputFile:
    """An input file's path (as given), its bytes as read once, and their SHA-256."""

    path: str
    data: bytes
    sha256: str

    def provenance(self) -> dict[str, str]:
        return {"path": self.path, "sha256": self.sha256}

    def text(self) -> str:
        """The bytes as UTF-8 text (a byte-order mark dropped); not UTF-8 is an :class:`InputError`."""
        from ..io._csv import decode

        return decode(self.data, self.path)


def read_input(path: str | Path) -> InputFile:
    """Read ``path``'s bytes once; a missing or unreadable file is an :class:`InputError`."""
    label = str(path)
    try:
        data = Path(path).read_bytes()
    except OSError as err:
        raise InputError(f"cannot read the file: {err.strerror or err}", file=label) from None
    return InputFile(label, data, hashlib.sha256(data).hexdigest())


def rotor_from(file: InputFile):
    """The validated rotor parsed from exactly the bytes that were hashed (rules of ``load_rotor``)."""
    from ..io import loads_rotor

    return loads_rotor(file.text(), source=file.path)


def rotors_from(files: Sequence[InputFile]) -> list:
    """Rotors of several files, refusing a name used twice (as ``load_rotors`` does)."""
    from ..io.rotor_toml import check_unique_names

    return list(check_unique_names([rotor_from(f) for f in files], [f.path for f in files]))


def measured_sets(modes: InputFile, rotors: Sequence[Any], sources: Sequence[str]) -> list:
    """Each rotor's measured set from the modes file, in the rotors' order.

    One rotor: its rows (or every row of a file without a ``rotor`` column).
    Several: the file must have a ``rotor`` column and rows for each of them.
    The bytes parsed are the bytes hashed (``modes.data``); the file is not read again.
    """
    from ..io import loads_modes

    if len(rotors) == 1:
        name = rotors[0].name
        return [loads_modes(modes.data, rotor=name, source=modes.path)[name]]
    try:
        sets = loads_modes(modes.data, source=modes.path)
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


def shapes_from(path: str | None, rotor, inputs: dict[str, Any]):
    """The rotor's measured shapes from ``path`` (``None``: no shapes); records the file in ``inputs``."""
    if path is None:
        return None
    from ..io import loads_shapes

    shapes_in = read_input(path)
    inputs["shapes"] = shapes_in.provenance()
    return loads_shapes(shapes_in.data, rotors=rotor, rotor=rotor.name, source=shapes_in.path)[rotor.name]


@dataclass(frozen=True, eq=False)
class OneRotorInputs:
    """What ``fit`` and ``diagnose`` read: the rotor, its measured modes (and shapes), and their provenance."""

    rotor: Any
    measured: Any
    shapes: Any
    inputs: dict[str, Any]
    paths: tuple[str, ...]


def read_one_rotor(rotor_path: str, modes_path: str, shapes_path: str | None) -> OneRotorInputs:
    """Read a rotor file, its rows of a modes file and (optionally) its shapes, each file once."""
    rotor_in = read_input(rotor_path)
    rotor = rotor_from(rotor_in)
    modes_in = read_input(modes_path)
    measured = measured_sets(modes_in, [rotor], [rotor_in.path])[0]
    inputs: dict[str, Any] = {"rotor": rotor_in.provenance(), "modes": modes_in.provenance()}
    shapes = shapes_from(shapes_path, rotor, inputs)
    paths = (rotor_in.path, modes_in.path) + (() if shapes_path is None else (shapes_path,))
    return OneRotorInputs(rotor, measured, shapes, inputs, paths)


def one_line(text: object) -> str:
    """``text`` with its lines joined, so a message is always one line on stderr."""
    return " ".join(str(text).split())


def warn(message: str) -> None:
    """One warning line on stderr, formatted like the library's warnings."""
    print(f"{PROG}: warning: {one_line(message)}", file=sys.stderr)


def dumps(obj: dict[str, Any]) -> str:
    """Deterministic JSON (sorted keys), NaN and inf written as ``null``."""
    from ..io.json_out import dumps_json

    return dumps_json(obj)


def with_provenance(result: dict[str, Any], inputs: dict[str, Any], options: dict[str, Any]) -> dict[str, Any]:
    """``result`` plus ``rotor_id_version``, ``inputs`` and ``options``; a key collision is a bug."""
    extra = {"rotor_id_version": __version__, "inputs": inputs, "options": options}
    clash = sorted(set(result) & set(extra))
    if clash:  # a result schema change must not silently overwrite provenance
        raise RuntimeError(f"result keys {clash} collide with the CLI's provenance keys")
    return {**result, **extra}


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0.0):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def add_executor_arguments(p: argparse.ArgumentParser, *, default_workers: int | None = None) -> None:
    """``--workers N`` (a local process pool) and ``--scheduler ADDRESS`` (a Dask cluster), mutually exclusive."""
    group = p.add_mutually_exclusive_group()
    default = "in this process" if default_workers is None else f"{default_workers}"
    group.add_argument("--workers", type=positive_int, default=None, metavar="N",
                       help=f"processes of a local pool for the independent cases (default: {default})")
    group.add_argument("--scheduler", metavar="ADDRESS",
                       help="run the cases on an existing Dask distributed cluster, e.g. tcp://host:8786 "
                       "(needs the dask extra)")
    p.set_defaults(default_workers=default_workers)


@contextmanager
def executor_from(args: argparse.Namespace) -> Iterator[dict[str, Any]]:
    """``{"executor": ..., "workers": ...}`` for the library from ``--scheduler``/``--workers``.

    With ``--scheduler`` a Dask client is opened on the address and closed on exit.
    """
    if args.scheduler is None:
        workers = args.workers if args.workers is not None else args.default_workers
        yield {"executor": None, "workers": workers}
        return
    from ..parallel import dask_executor

    client, executor = dask_executor(args.scheduler)
    try:
        yield {"executor": executor, "workers": None}
    finally:
        client.close()


def show_progress(args: argparse.Namespace) -> bool:
    """A progress bar only on a terminal (stderr) and without ``--quiet``."""
    return not getattr(args, "quiet", False) and sys.stderr.isatty()


def check_output_files(targets: Sequence[str | None], inputs: Sequence[str], *, names: str, figures: str | None = None) -> None:
    """Refuse output files (``None``: not asked) that repeat one another, would overwrite an input, name a
    folder or lie in a missing folder, and a ``--figures`` that names an existing file; ``names`` says
    which options they are (e.g. ``"--out and --shapes-out"``)."""
    from ..io.atomic import refuse_inputs

    given = [t for t in targets if t is not None]
    if len({str(Path(t).resolve()) for t in given}) < len(given):
        raise InputError(f"{names} name the same file", file=given[0])
    refuse_inputs(given, inputs, label="the output")
    for t in given:
        if Path(t).is_dir():
            raise InputError("must name a file, not a folder", file=t)
        if not Path(t).resolve().parent.is_dir():
            raise InputError("its folder does not exist", file=t)
    if figures is not None and Path(figures).exists() and not Path(figures).is_dir():
        raise InputError("--figures must name a folder, not an existing file", file=figures)
