"""Shared, private helpers of the CSV readers: header and cell checks with exact row numbers.

Row numbers are 1-based physical line numbers in the file (the header is
line 1), as reported by :attr:`csv.reader.line_num`.
"""

from __future__ import annotations

import csv
import difflib
import io
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError

_LABEL_RE = re.compile(r"[0-9]{1,18}")  # bounded: int() refuses strings of over 4300 digits
NOT_MEASURED = ("", "-")


@dataclass(frozen=True)
class Row:
    """One data row: its line number in the file and its stripped cells by column name."""

    line: int
    cells: dict[str, str]

    @property
    def field(self) -> str:
        return f"row {self.line}"


def decode(data: str | bytes, label: str) -> str:
    """``data`` as text: bytes are decoded as UTF-8 (a byte-order mark dropped), text loses a leading BOM.

    Bytes that are not UTF-8 are an :class:`InputError` naming ``label``.
    """
    if isinstance(data, str):
        return data.removeprefix("\ufeff")
    if not isinstance(data, (bytes, bytearray, memoryview)):
        raise InputError(f"expected CSV text (str or bytes), got {type(data).__name__}", file=label)
    try:
        return bytes(data).decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise InputError(f"not UTF-8 text (byte {err.start})", file=label) from None


def read_text(path: str | os.PathLike[str]) -> str:
    """The file's text, UTF-8 with an optional byte-order mark (stripped); the file is only read."""
    label = str(path)
    try:
        raw = Path(path).read_bytes()
    except OSError as err:
        raise InputError(f"cannot read the file: {err.strerror or err}", file=label) from None
    return decode(raw, label)


def _check_header(header: list[str], required: tuple[str, ...], optional: tuple[str, ...], label: str) -> None:
    allowed = required + optional
    for position, name in enumerate(header, start=1):
        if name not in allowed:
            close = difflib.get_close_matches(name, allowed, n=1, cutoff=0.6)
            hint = f"did you mean {close[0]!r}?" if close else "allowed: " + ", ".join(allowed)
            shown = repr(name) if name else f"(empty name, column {position})"
            raise InputError(f"unknown column {shown} ({hint})", file=label, field="row 1")
        if header.count(name) > 1:
            raise InputError(f"column {name!r} appears more than once", file=label, field="row 1")
    for name in required:
        if name not in header:
            raise InputError(
                f"required column {name!r} is missing (the header has {', '.join(header)})", file=label, field="row 1"
            )


def parse_rows(
    data: str | bytes, required: tuple[str, ...], optional: tuple[str, ...], *, label: str
) -> tuple[list[str], list[Row]]:
    """The header and the non-blank data rows of CSV text (or UTF-8 bytes), every cell stripped of whitespace.

    The header must be on line 1 and hold every ``required`` column and no
    column outside ``required + optional``. A row with a different number of
    cells than the header is an error; blank lines are skipped. ``label``
    names the source in messages.
    """
    text = decode(data, label)
    if not text.strip():
        raise InputError("the file is empty", file=label)
    reader = csv.reader(io.StringIO(text, newline=""))
    try:
        header = [cell.strip() for cell in next(reader)]
        _check_header(header, required, optional, label)
        rows = []
        for cells in reader:
            cells = [cell.strip() for cell in cells]
            if not any(cells):
                continue
            if len(cells) != len(header):
                raise InputError(
                    f"has {len(cells)} cells but the header has {len(header)} ({', '.join(header)})",
                    file=label,
                    field=f"row {reader.line_num}",
                )
            rows.append(Row(reader.line_num, dict(zip(header, cells))))
    except csv.Error as err:
        raise InputError(f"CSV syntax error: {err}", file=label, field=f"row {reader.line_num}") from None
    if not rows:
        raise InputError("the file has a header but no data rows", file=label)
    return header, rows


def parse_label(row: Row, label: str) -> int:
    """The ``mode`` cell as a positive integer label."""
    cell = row.cells["mode"]
    if not _LABEL_RE.fullmatch(cell) or int(cell) <= 0:
        raise InputError(f"column 'mode': must be a positive integer label, got {cell!r}", file=label, field=row.field)
    return int(cell)


def parse_number(row: Row, column: str, label: str) -> float:
    """A finite number from ``column`` of ``row``; text, NaN and inf are errors."""
    cell = row.cells[column]
    if cell == "":
        raise InputError(f"column {column!r}: a value is required, the cell is empty", file=label, field=row.field)
    try:
        value = float(cell)
    except ValueError:
        raise InputError(f"column {column!r}: must be a number, got the text {cell!r}", file=label, field=row.field) from None
    if not math.isfinite(value):
        raise InputError(f"column {column!r}: must be finite, got {cell!r}", file=label, field=row.field)
    return value


def row_rotor(row: Row, default: str | None, label: str) -> str:
    """The row's rotor name: its ``rotor`` cell, else ``default`` (the file has no rotor column)."""
    if "rotor" not in row.cells:
        assert default is not None
        return default
    name = row.cells["rotor"]
    if not name:
        raise InputError("column 'rotor': the rotor name is empty", file=label, field=row.field)
    return name


def check_requested_rotor(names_in_file: list[str], rotor: str | None, label: str) -> None:
    """Refuse a requested ``rotor`` that the file does not hold."""
    if rotor is not None and rotor not in names_in_file:
        found = ", ".join(repr(n) for n in dict.fromkeys(names_in_file))
        raise InputError(f"rotor {rotor!r} is not in the file (it holds {found})", file=label, field="rotor")

