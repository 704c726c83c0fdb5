"""Measured mode shapes as CSV (``shared/formats.md`` section 3).

Columns: ``mode``, ``position_m``, ``amplitude`` (required) and ``rotor``
(optional). Positions in m from the left shaft end, as in the geometry;
amplitudes are real planar bending displacements in any scale and sign. A
UTF-8 byte-order mark is tolerated (stripped) and whitespace around cells is
ignored. Row numbers in messages are 1-based line numbers (header = row 1).

>>> import tempfile, pathlib
>>> with tempfile.TemporaryDirectory() as tmp:
...     path = pathlib.Path(tmp) / "shapes.csv"
...     _ = path.write_text("mode,position_m,amplitude\\n1,0.5,-0.4\\n1,0.0,1.0\\n")
...     shapes = load_shapes(path, rotor="R1")["R1"]
>>> [a.tolist() for a in shapes.for_mode(1)]
[[0.0, 0.5], [1.0, -0.4]]
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..geometry import Rotor
from . import _csv

__all__ = ["MeasuredShapes", "load_shapes"]

_REQUIRED = ("mode", "position_m", "amplitude")
_OPTIONAL = ("rotor",)
_END_TOLERANCE = 1e-9  # relative: a sensor written at the shaft end is on the shaft despite rounding


@dataclass(frozen=True, eq=False)
class MeasuredShapes:
    """The measured mode shapes of one rotor.

    For the ``i``-th label, ``positions_m[i]`` (m, ascending) and
    ``amplitudes[i]`` (dimensionless, any scale and sign) are read-only arrays
    of equal length.
    """

    rotor: str | None
    labels: tuple[int, ...]
    positions_m: tuple[np.ndarray, ...]
    amplitudes: tuple[np.ndarray, ...]
    source: str | None = None

    def __post_init__(self) -> None:
        labels = tuple(int(label) for label in self.labels)
        positions = tuple(_csv.read_only(p) for p in self.positions_m)
        amplitudes = tuple(_csv.read_only(a) for a in self.amplitudes)
        if not len(labels) == len(positions) == len(amplitudes):
            raise InputError("labels, positions_m and amplitudes differ in length", file=self.source)
        if len(set(labels)) != len(labels):
            raise InputError(f"mode labels must be distinct, got {labels}", file=self.source)
        for label, x, a in zip(labels, positions, amplitudes):
            if x.shape != a.shape:
                raise InputError(f"mode {label}: {x.size} positions but {a.size} amplitudes", file=self.source)
        object.__setattr__(self, "labels", labels)
        object.__setattr__(self, "positions_m", positions)
        object.__setattr__(self, "amplitudes", amplitudes)

    def __len__(self) -> int:
        return len(self.labels)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, MeasuredShapes):
            return NotImplemented
        return (
            (self.rotor, self.labels, self.source) == (other.rotor, other.labels, other.source)
            and all(np.array_equal(a, b) for a, b in zip(self.positions_m, other.positions_m))
            and all(np.array_equal(a, b) for a, b in zip(self.amplitudes, other.amplitudes))
        )

    __hash__ = None  # type: ignore[assignment]  # holds arrays

    def for_mode(self, label: int) -> tuple[np.ndarray, np.ndarray]:
        """``(positions_m, amplitudes)`` of mode ``label``; ``KeyError`` if it was not measured."""
        try:
            i = self.labels.index(label)
        except ValueError:
            raise KeyError(f"no measured shape for mode {label} (measured: {self.labels})") from None
        return self.positions_m[i], self.amplitudes[i]


def _geometries(rotors: Rotor | Sequence[Rotor] | None) -> dict[str, Rotor]:
    """The given geometries by name (none -> empty)."""
    if rotors is None:
        return {}
    if isinstance(rotors, Rotor):
        rotors = [rotors]
    out: dict[str, Rotor] = {}
    for r in rotors:
        if r.name in out:
            raise InputError(f"rotor name {r.name!r} is given twice", field="rotors")
        out[r.name] = r
    return out


def _default_rotor(header: list[str], rotor: str | None, geometries: dict[str, Rotor], label: str) -> str | None:
    """The rotor of every row when the file has no ``rotor`` column: ``rotor=``, else the one geometry."""
    if "rotor" in header:
        return None
    if rotor is not None:
        return rotor
    if len(geometries) == 1:
        return next(iter(geometries))
    raise InputError(
        "the file has no 'rotor' column: add one, or pass rotor=<name> or the one rotor's geometry",
        file=label,
        field="row 1",
    )


def _parse_position(row: _csv.Row, geometry: Rotor | None, label: str) -> float:
    """``position_m``: finite and non-negative, and on the shaft of ``geometry`` when given, m."""
    x = _csv.parse_number(row, "position_m", label)
    if x < 0.0:
        raise InputError(f"column 'position_m': {x!r} m lies off the shaft (negative)", file=label, field=row.field)
    if geometry is not None:
        length = geometry.shaft_length_m
        if x > length * (1.0 + _END_TOLERANCE):
            raise InputError(
                f"column 'position_m': {x!r} m lies off the shaft of rotor {geometry.name!r} (0 to {length!r} m)",
                file=label,
                field=row.field,
            )
    return x


def _collect(rows, default_rotor, geometries, wanted, label) -> dict[str, dict[int, list[tuple[float, float, int]]]]:
    """Validate every row; gather ``{rotor: {mode: [(position, amplitude, line), ...]}}``.

    With geometries, rows of the ``wanted`` rotor (or of every rotor when it is
    ``None``) need a geometry and are checked against its shaft.
    """
    out: dict[str, dict[int, list[tuple[float, float, int]]]] = {}
    first_row: dict[tuple[str, int, float], int] = {}
    for row in rows:
        name = _csv.row_rotor(row, default_rotor, label)
        checked = wanted is None or name == wanted
        if geometries and checked and name not in geometries:
            raise InputError(
                f"no geometry was given for rotor {name!r} (given: {', '.join(geometries)})", file=label, field=row.field
            )
        mode = _csv.parse_label(row, label)
        x = _parse_position(row, geometries.get(name) if checked else None, label)
        amplitude = _csv.parse_number(row, "amplitude", label)
        key = (name, mode, x)
        if key in first_row:
            raise InputError(
                f"duplicate position {x!r} m for mode {mode} of rotor {name!r}: row {first_row[key]} gives it already",
                file=label,
                field=row.field,
            )
        first_row[key] = row.line
        out.setdefault(name, {}).setdefault(mode, []).append((x, amplitude, row.line))
    return out


def _build(name: str, modes: dict[int, list[tuple[float, float, int]]], label: str) -> MeasuredShapes:
    labels = tuple(sorted(modes))
    positions, amplitudes = [], []
    for mode in labels:
        points = sorted(modes[mode])
        if all(a == 0.0 for _, a, _ in points):
            lines = ", ".join(str(line) for _, _, line in points)
            raise InputError(
                f"every amplitude of rotor {name!r} is zero (rows {lines}): a mode shape cannot be all zero",
                file=label,
                field=f"mode {mode}",
            )
        positions.append(np.array([p[0] for p in points]))
        amplitudes.append(np.array([p[1] for p in points]))
    return MeasuredShapes(name, labels, tuple(positions), tuple(amplitudes), source=label)


def load_shapes(
    path: str | os.PathLike[str],
    rotors: Rotor | Sequence[Rotor] | None = None,
    rotor: str | None = None,
) -> dict[str, MeasuredShapes]:
    """Read a mode-shape CSV into ``{rotor name: MeasuredShapes}``; the file is only read.

    ``rotors`` are the geometries: when given, every rotor read must be among
    them and each position must lie on its shaft, 0 to ``shaft_length_m``;
    without them only finite, non-negative positions are checked. ``rotor``
    selects one rotor (it must be in the file; rows of others are left out,
    their cells still checked). The ``rotor`` column may be omitted when ``rotor=``
    is passed or exactly one geometry is given. Per mode, points are sorted
    by position. Errors (:class:`InputError`, naming the file and ``row N``):
    unknown or missing columns, a label that is not a positive integer, a
    position or amplitude that is not a finite number, a position off the
    shaft, a duplicate (rotor, mode, position), and a mode whose amplitudes
    are all zero (field ``mode N``).
    """
    label = str(path)
    geometries = _geometries(rotors)
    header, rows = _csv.read_rows(path, _REQUIRED, _OPTIONAL)
    default = _default_rotor(header, rotor, geometries, label)
    if rotor is not None and geometries and rotor not in geometries:
        raise InputError(f"no geometry was given for the requested rotor {rotor!r}", file=label, field="rotor")
    collected = _collect(rows, default, geometries, rotor, label)
    _csv.check_requested_rotor(list(collected), rotor, label)
    names = [rotor] if rotor is not None else list(collected)
    return {name: _build(name, collected[name], label) for name in names}
