"""Measured mode shapes as CSV (``docs/formats.md`` section 3).

Columns: ``mode``, ``position_m``, ``amplitude`` (required), ``rotor`` and
``amplitude_std`` (optional). Positions in m from the left shaft end, as in
the geometry; amplitudes are real planar bending displacements in any scale
and sign. ``amplitude_std`` is the standard uncertainty of the amplitude in
that mode's own scale: finite and non-negative; an empty cell or no column
means "not given" and is stored as NaN, for the package's documented
estimator (:mod:`rotor_id.modal.shapes.sigma`) to supply; a mode gives it on
every one of its rows or on none. Zero is allowed at one station per mode,
the one it was normalised by (amplitude 1, as ``rotor-id modal`` writes it):
the fits leave that station out of the shape residual
(:mod:`rotor_id.modal.shapes.residual`); a zero elsewhere is an error naming the
row. A
UTF-8 byte-order mark is tolerated (stripped) and whitespace around cells is
ignored. Row numbers in messages are 1-based line numbers (header = row 1).

The result, :class:`~rotor_id.measured.MeasuredShapes`, lives in :mod:`rotor_id.measured`
(re-exported here).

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

import numpy as np

from ..errors import InputError
from ..geometry import Rotor
from ..measured import MeasuredShapes, misplaced_zero_std
from . import _csv

__all__ = ["MeasuredShapes", "load_shapes", "loads_shapes"]

_REQUIRED = ("mode", "position_m", "amplitude")
_OPTIONAL = ("rotor", "amplitude_std")
_END_TOLERANCE = 1e-9  # relative: a sensor written at the shaft end is on the shaft despite rounding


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


def _parse_std(row: _csv.Row, label: str) -> float:
    """``amplitude_std``: a finite, non-negative number, or NaN for an empty cell or no column."""
    if row.cells.get("amplitude_std", "") == "":
        return float("nan")
    std = _csv.parse_number(row, "amplitude_std", label)
    if std < 0.0:
        raise InputError(f"column 'amplitude_std': must be non-negative, got {std!r}", file=label, field=row.field)
    return std


_Point = tuple[float, float, int, float]  # position_m, amplitude, line, amplitude_std


def _collect(rows, default_rotor, geometries, wanted, label) -> dict[str, dict[int, list[_Point]]]:
    """Validate every row; gather ``{rotor: {mode: [(position, amplitude, line, std), ...]}}``.

    With geometries, rows of the ``wanted`` rotor (or of every rotor when it is
    ``None``) need a geometry and are checked against its shaft.
    """
    out: dict[str, dict[int, list[_Point]]] = {}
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
        std = _parse_std(row, label)
        key = (name, mode, x)
        if key in first_row:
            raise InputError(
                f"duplicate position {x!r} m for mode {mode} of rotor {name!r}: row {first_row[key]} gives it already",
                file=label,
                field=row.field,
            )
        first_row[key] = row.line
        out.setdefault(name, {}).setdefault(mode, []).append((x, amplitude, row.line, std))
    return out


def _check_std_complete(name: str, mode: int, points: list[_Point], label: str) -> None:
    """A mode gives ``amplitude_std`` on every row or on none."""
    missing = [line for _, _, line, std in points if np.isnan(std)]
    if 0 < len(missing) < len(points):
        raise InputError(
            f"mode {mode} of rotor {name!r} gives amplitude_std on some rows but not on rows "
            f"{', '.join(map(str, missing))}: give it on every row of the mode or on none",
            file=label,
            field=f"row {missing[0]}",
        )


def _check_zero_std(name: str, mode: int, points: list[_Point], label: str) -> None:
    """A zero ``amplitude_std`` only at the station the mode was normalised by (amplitude 1)."""
    j = misplaced_zero_std([p[1] for p in points], [p[3] for p in points])
    if j is not None:
        raise InputError(
            f"column 'amplitude_std': 0 at position {points[j][0]!r} m of mode {mode} of rotor {name!r}, whose "
            f"amplitude is {points[j][1]!r}: zero is allowed only at the one station the mode was normalised by "
            "(amplitude 1); elsewhere give the amplitude's standard uncertainty, or leave the mode's column empty",
            file=label,
            field=f"row {points[j][2]}",
        )


def _build(name: str, modes: dict[int, list[_Point]], label: str) -> MeasuredShapes:
    labels = tuple(sorted(modes))
    positions, amplitudes, stds = [], [], []
    for mode in labels:
        points = sorted(modes[mode])
        _check_std_complete(name, mode, points, label)
        _check_zero_std(name, mode, points, label)
        if all(p[1] == 0.0 for p in points):
            lines = ", ".join(str(p[2]) for p in points)
            raise InputError(
                f"every amplitude of rotor {name!r} is zero (rows {lines}): a mode shape cannot be all zero",
                file=label,
                field=f"mode {mode}",
            )
        positions.append(np.array([p[0] for p in points]))
        amplitudes.append(np.array([p[1] for p in points]))
        stds.append(np.array([p[3] for p in points]))
    return MeasuredShapes(name, labels, tuple(positions), tuple(amplitudes), source=label, amplitude_std=tuple(stds))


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
    shaft, a duplicate (rotor, mode, position), a mode whose amplitudes
    are all zero (field ``mode N``), an ``amplitude_std`` that is negative or
    not a finite number, or zero away from the mode's normalising station (amplitude 1), and a mode that gives ``amplitude_std`` on some of its
    rows only (naming the first row without it).
    """
    return loads_shapes(_csv.read_text(path), rotors, rotor, source=str(path))


def loads_shapes(
    data: str | bytes,
    rotors: Rotor | Sequence[Rotor] | None = None,
    rotor: str | None = None,
    *,
    source: str | None = None,
) -> dict[str, MeasuredShapes]:
    """:func:`load_shapes` of CSV text or its UTF-8 bytes (e.g. the bytes a caller hashed).

    Same rules and errors as :func:`load_shapes`; ``source`` names the data in
    messages and in :attr:`MeasuredShapes.source` (default ``"<string>"``).

    >>> shapes = loads_shapes("mode,position_m,amplitude\\n1,0.0,1.0\\n1,0.5,-0.8\\n", rotor="R1")["R1"]
    >>> shapes.labels, shapes.amplitudes[0].tolist()
    ((1,), [1.0, -0.8])
    """
    label = "<string>" if source is None else str(source)
    geometries = _geometries(rotors)
    header, rows = _csv.parse_rows(data, _REQUIRED, _OPTIONAL, label=label)
    default = _default_rotor(header, rotor, geometries, label)
    if rotor is not None and geometries and rotor not in geometries:
        raise InputError(f"no geometry was given for the requested rotor {rotor!r}", file=label, field="rotor")
    collected = _collect(rows, default, geometries, rotor, label)
    _csv.check_requested_rotor(list(collected), rotor, label)
    names = [rotor] if rotor is not None else list(collected)
    return {name: _build(name, collected[name], label) for name in names}
