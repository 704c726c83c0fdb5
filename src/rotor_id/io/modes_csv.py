"""Measured natural frequencies as CSV (``docs/formats.md`` section 2).

Columns: ``mode`` and ``frequency_hz`` (required), ``rotor``, ``std_hz`` and
``damping_ratio`` (optional; the damping ratio is read and carried, not used
by a stiffness fit); any other column is an error naming it. Frequencies in Hz,
free-free, non-rotating. A UTF-8 byte-order mark is tolerated (stripped) and
whitespace around cells is ignored. Row numbers in messages are 1-based line
numbers of the file (the header is row 1).

The result, :class:`~rotor_id.measured.MeasuredModes`, lives in :mod:`rotor_id.measured`
(re-exported here).

>>> import tempfile, pathlib
>>> with tempfile.TemporaryDirectory() as tmp:
...     path = pathlib.Path(tmp) / "modes.csv"
...     _ = path.write_text("rotor,mode,frequency_hz,std_hz\\nR1,2,1203,\\nR1,1,688,5\\nR1,3,-,\\n")
...     modes = load_modes(path)["R1"]
>>> modes.labels, modes.frequencies_hz.tolist(), modes.std_hz.tolist()
((1, 2), [688.0, 1203.0], [5.0, nan])
>>> modes.notes[0].startswith("row 4: mode 3")
True
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..measured import MeasuredModes
from . import _csv

__all__ = ["MeasuredModes", "load_modes", "loads_modes"]

_REQUIRED = ("mode", "frequency_hz")
_OPTIONAL = ("rotor", "std_hz", "damping_ratio")


@dataclass
class _Collected:
    """Rows of one rotor gathered while reading."""

    modes: dict[int, tuple[float, float, float]] = dataclasses.field(default_factory=dict)
    notes: list[str] = dataclasses.field(default_factory=list)


def _parse_std(row: _csv.Row, label: str) -> float:
    """``std_hz``: empty or ``-`` -> NaN (not given), else finite and positive, Hz."""
    if row.cells.get("std_hz", "") in _csv.NOT_MEASURED:
        return math.nan
    value = _csv.parse_number(row, "std_hz", label)
    if value <= 0.0:
        raise InputError(f"column 'std_hz': must be positive, got {row.cells['std_hz']!r}", file=label, field=row.field)
    return value


def _parse_damping(row: _csv.Row, label: str) -> float:
    """``damping_ratio``: empty or ``-`` -> NaN (not given), else 0 <= value < 1."""
    if row.cells.get("damping_ratio", "") in _csv.NOT_MEASURED:
        return math.nan
    value = _csv.parse_number(row, "damping_ratio", label)
    if not 0.0 <= value < 1.0:
        raise InputError(
            f"column 'damping_ratio': must be a fraction, 0 <= value < 1, got {row.cells['damping_ratio']!r}",
            file=label,
            field=row.field,
        )
    return value


def _parse_frequency(row: _csv.Row, label: str) -> float | None:
    """``frequency_hz`` in Hz, or ``None`` for ``-``/empty (not measured)."""
    cell = row.cells["frequency_hz"]
    if cell in _csv.NOT_MEASURED:
        return None
    try:
        value = _csv.parse_number(row, "frequency_hz", label)
    except InputError as err:
        raise InputError(err.message + " (write '-' or leave it empty if not measured)", file=label, field=row.field) from None
    if value <= 0.0:
        raise InputError(f"column 'frequency_hz': must be positive, got {cell!r}", file=label, field=row.field)
    return value


def _collect(rows: list[_csv.Row], default_rotor: str | None, label: str) -> dict[str, _Collected]:
    """Validate every row and gather them by rotor; duplicates are errors naming both rows."""
    out: dict[str, _Collected] = {}
    first_row: dict[tuple[str, int], int] = {}
    for row in rows:
        name = _csv.row_rotor(row, default_rotor, label)
        mode = _csv.parse_label(row, label)
        freq = _parse_frequency(row, label)
        std = _parse_std(row, label)
        zeta = _parse_damping(row, label)
        if (name, mode) in first_row:
            raise InputError(
                f"duplicate mode {mode} of rotor {name!r}: row {first_row[name, mode]} gives it already",
                file=label,
                field=row.field,
            )
        first_row[name, mode] = row.line
        got = out.setdefault(name, _Collected())
        if freq is None:
            shown = "'-'" if row.cells["frequency_hz"] else "empty"
            got.notes.append(f"row {row.line}: mode {mode} of rotor {name!r} not measured ({shown} frequency), skipped")
        else:
            got.modes[mode] = (freq, std, zeta)
    return out


def _build(name: str, got: _Collected, label: str) -> MeasuredModes:
    labels = tuple(sorted(got.modes))
    return MeasuredModes(
        rotor=name,
        labels=labels,
        frequencies_hz=np.array([got.modes[m][0] for m in labels]),
        std_hz=np.array([got.modes[m][1] for m in labels]),
        source=label,
        notes=tuple(got.notes),
        damping_ratio=np.array([got.modes[m][2] for m in labels]),
    )


def load_modes(path: str | os.PathLike[str], rotor: str | None = None) -> dict[str, MeasuredModes]:
    """Read a measured-modes CSV into ``{rotor name: MeasuredModes}``; the file is only read.

    ``load_modes(path)`` returns every rotor of the file, which then needs a
    ``rotor`` column. ``load_modes(path, rotor="X")`` returns ``{"X": ...}``
    only: with a ``rotor`` column, X must be in the file and rows of other
    rotors are left out (though still checked); without one, every row is
    X's (pass the geometry's ``name``). Modes are sorted by label.

    Errors (:class:`InputError`, naming the file and ``row N`` and the column):
    a missing ``mode``/``frequency_hz`` column or any unknown column; a label
    that is not a positive integer; a frequency that is text, zero, negative,
    NaN or inf; a ``std_hz`` that is given but not finite and positive; a
    duplicate (rotor, mode). A frequency of ``-`` or an empty cell means "not
    measured": the row is skipped with a note in :attr:`MeasuredModes.notes` (the fits and the
    diagnosis repeat it in their notes); the label stays a gap, so pairing by order skips that
    model mode (:func:`rotor_id.modal.shapes.pairing.order_places`).
    An empty ``std_hz`` (or ``-``) is NaN, to be replaced by the fitting
    code's documented default.
    """
    return loads_modes(_csv.read_text(path), rotor, source=str(path))


def loads_modes(
    data: str | bytes, rotor: str | None = None, *, source: str | None = None
) -> dict[str, MeasuredModes]:
    """:func:`load_modes` of CSV text or its UTF-8 bytes (e.g. the bytes a caller hashed).

    Same rules and errors as :func:`load_modes`; ``source`` names the data in
    messages and in :attr:`MeasuredModes.source` (default ``"<string>"``).

    >>> loads_modes("mode,frequency_hz\\n1,688\\n2,1203\\n", rotor="R1")["R1"].frequencies_hz.tolist()
    [688.0, 1203.0]
    >>> loads_modes(b"mode,frequency_hz\\n1,688\\n", source="m.csv")
    Traceback (most recent call last):
    ...
    rotor_id.errors.InputError: m.csv: row 1: the file has no 'rotor' column: add one, or pass rotor=<the geometry's name>
    """
    label = "<string>" if source is None else str(source)
    header, rows = _csv.parse_rows(data, _REQUIRED, _OPTIONAL, label=label)
    if "rotor" not in header and rotor is None:
        raise InputError(
            "the file has no 'rotor' column: add one, or pass rotor=<the geometry's name>", file=label, field="row 1"
        )
    collected = _collect(rows, rotor, label)
    _csv.check_requested_rotor(list(collected), rotor, label)
    names = [rotor] if rotor is not None else list(collected)
    return {name: _build(name, collected[name], label) for name in names}
