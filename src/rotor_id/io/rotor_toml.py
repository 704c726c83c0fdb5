"""Rotor geometry as TOML (``docs/formats.md`` section 1): read (and, from :mod:`.rotor_toml_write`, write).

:func:`load_rotor` reads one file and enforces every rule of the format; a
malformed file raises :class:`~rotor_id.errors.InputError` naming the file and
the dotted key, tables counted from 1 as in ``[uncertainty]`` paths
(``shaft.segments.2.outer_diameter_m``: the second segment). Unknown keys are
refused (they are usually typos such as ``lenght_m``). Valid but implausible
values (millimetres written as metres, ...) give an
:class:`~rotor_id.errors.ImplausibleValueWarning`. :func:`dumps_rotor` and
:func:`write_rotor_toml` write a file that reads back to an equal rotor.
All values are SI: m, kg, Pa, kg/m^3, kg m^2.

>>> import tempfile, pathlib
>>> from rotor_id.geometry import Material, Rotor, ShaftSegment
>>> steel = Material(youngs_modulus_pa=2.05e11, poisson_ratio=0.29, density_kg_m3=7850.0)
>>> rotor = Rotor(name="demo", material=steel, segments=(ShaftSegment(0.5, 0.05),))
>>> with tempfile.TemporaryDirectory() as tmp:
...     path = write_rotor_toml(rotor, pathlib.Path(tmp) / "demo.toml")
...     load_rotor(path) == rotor
True
"""

from __future__ import annotations

import dataclasses
import datetime
import difflib
import math
import os
import tomllib
import warnings
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from ..errors import ImplausibleValueWarning, InputError
from ..geometry import Core, Disc, Material, Ring, Rotor, ShaftSegment, plausibility_warnings
from ..value_paths import PATH_KEYS, item_field
from .rotor_toml_mm import flatten, si_lengths
from .rotor_toml_write import dumps_rotor, write_rotor_toml

__all__ = ["load_rotor", "loads_rotor", "load_rotors", "dumps_rotor", "write_rotor_toml"]


# =================================================================== reading
_TYPE_NAMES = {
    str: "a string",
    bool: "a boolean",
    int: "an integer",
    float: "a float",
    list: "an array",
    dict: "a table",
    datetime.datetime: "a date-time",
    datetime.date: "a date",
    datetime.time: "a time",
}

_TOP_KEYS = ("name", "note", "shaft", "core", "rings", "discs", "uncertainty")
_SHAFT_KEYS = ("material", "segments")
# The numeric keys of each table are the value paths' (written once, there); a ring adds its side.
_MATERIAL_KEYS = PATH_KEYS["material"]
_SEGMENT_KEYS = PATH_KEYS["segments"]
_CORE_KEYS = PATH_KEYS["core"]
_RING_KEYS = ("side",) + PATH_KEYS["rings"]
_DISC_KEYS = PATH_KEYS["discs"]


def _type_name(value: Any) -> str:
    return _TYPE_NAMES.get(type(value), type(value).__name__)


def _join(prefix: str, key: str) -> str:
    return f"{prefix}.{key}" if prefix else key


def _missing(field: str) -> InputError:
    return InputError("required key is missing", field=field)


def _reject_unknown(table: Mapping[str, Any], allowed: tuple[str, ...], prefix: str) -> None:
    """Refuse any key of ``table`` not in ``allowed``, suggesting the closest allowed key."""
    for key in table:
        if key in allowed:
            continue
        close = difflib.get_close_matches(key, allowed, n=1, cutoff=0.6)
        hint = f"did you mean {close[0]!r}?" if close else "allowed: " + ", ".join(allowed)
        raise InputError(f"unknown key {key!r} ({hint})", field=_join(prefix, key))


def _number(table: Mapping[str, Any], key: str, prefix: str, *, required: bool = True, default: float | None = None) -> float | None:
    """A finite number (TOML integer or float) as ``float``; ``default`` when optional and absent."""
    field = _join(prefix, key)
    if key not in table:
        if required:
            raise _missing(field)
        return default
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"must be a number, got {_type_name(value)} {value!r}", field=field)
    try:
        value = float(value)
    except OverflowError:  # a TOML integer too large for a float
        raise InputError(f"must be finite, got an integer of {len(str(abs(value)))} digits", field=field) from None
    if not math.isfinite(value):
        raise InputError(f"must be finite, got {value!r}", field=field)
    return value


def _string(table: Mapping[str, Any], key: str, prefix: str, *, required: bool = True, default: str | None = None) -> str | None:
    """A TOML string; ``default`` when optional and absent."""
    field = _join(prefix, key)
    if key not in table:
        if required:
            raise _missing(field)
        return default
    value = table[key]
    if not isinstance(value, str):
        raise InputError(f"must be a string, got {_type_name(value)} {value!r}", field=field)
    return value


def _table(parent: Mapping[str, Any], key: str, prefix: str, *, required: bool) -> dict[str, Any] | None:
    """The sub-table ``[prefix.key]``, or ``None`` when optional and absent."""
    field = _join(prefix, key)
    if key not in parent:
        if required:
            raise _missing(field)
        return None
    value = parent[key]
    if not isinstance(value, dict):
        raise InputError(f"must be a table [{field}], got {_type_name(value)} {value!r}", field=field)
    return value


def _array_of_tables(parent: Mapping[str, Any], key: str, prefix: str, *, required: bool) -> list[dict[str, Any]]:
    """The array of tables ``[[prefix.key]]``; empty when optional and absent."""
    field = _join(prefix, key)
    if key not in parent:
        if required:
            raise _missing(field)
        return []
    value = parent[key]
    if not isinstance(value, list) or not all(isinstance(item, dict) for item in value):
        raise InputError(f"must be an array of tables [[{field}]], got {_type_name(value)}", field=field)
    return value


def _read_material(shaft: Mapping[str, Any]) -> Material:
    prefix = "shaft.material"
    table = _table(shaft, "material", "shaft", required=True)
    _reject_unknown(table, _MATERIAL_KEYS, prefix)
    return Material(**{key: _number(table, key, prefix) for key in _MATERIAL_KEYS})


def _read_segments(shaft: Mapping[str, Any]) -> tuple[ShaftSegment, ...]:
    segments = []
    for i, table in enumerate(_array_of_tables(shaft, "segments", "shaft", required=True)):
        prefix = item_field("segments", i)
        _reject_unknown(table, _SEGMENT_KEYS, prefix)
        segments.append(
            ShaftSegment(
                length_m=_number(table, "length_m", prefix),
                outer_diameter_m=_number(table, "outer_diameter_m", prefix),
                inner_diameter_m=_number(table, "inner_diameter_m", prefix, required=False, default=0.0),
            )
        )
    return tuple(segments)


def _read_core(data: Mapping[str, Any]) -> Core | None:
    table = _table(data, "core", "", required=False)
    if table is None:
        return None
    _reject_unknown(table, _CORE_KEYS, "core")
    return Core(
        start_m=_number(table, "start_m", "core"),
        length_m=_number(table, "length_m", "core"),
        outer_diameter_m=_number(table, "outer_diameter_m", "core"),
        mass_kg=_number(table, "mass_kg", "core"),
        inner_diameter_m=_number(table, "inner_diameter_m", "core", required=False),
        yoke_diameter_m=_number(table, "yoke_diameter_m", "core", required=False),
    )


def _read_rings(data: Mapping[str, Any]) -> tuple[Ring, ...]:
    rings = []
    for i, table in enumerate(_array_of_tables(data, "rings", "", required=False)):
        prefix = item_field("rings", i)
        _reject_unknown(table, _RING_KEYS, prefix)
        rings.append(
            Ring(
                side=_string(table, "side", prefix),
                length_m=_number(table, "length_m", prefix),
                outer_diameter_m=_number(table, "outer_diameter_m", prefix),
                mass_kg=_number(table, "mass_kg", prefix),
                cg_offset_m=_number(table, "cg_offset_m", prefix),
                inner_diameter_m=_number(table, "inner_diameter_m", prefix, required=False),
            )
        )
    return tuple(rings)


def _read_discs(data: Mapping[str, Any]) -> tuple[Disc, ...]:
    discs = []
    for i, table in enumerate(_array_of_tables(data, "discs", "", required=False)):
        prefix = item_field("discs", i)
        _reject_unknown(table, _DISC_KEYS, prefix)
        discs.append(
            Disc(
                position_m=_number(table, "position_m", prefix),
                mass_kg=_number(table, "mass_kg", prefix),
                diametral_inertia_kg_m2=_number(table, "diametral_inertia_kg_m2", prefix, required=False, default=0.0),
                polar_inertia_kg_m2=_number(table, "polar_inertia_kg_m2", prefix, required=False, default=0.0),
            )
        )
    return tuple(discs)


def _rotor_from_data(data: Mapping[str, Any], source: str | None) -> Rotor:
    """Build (and so validate) the Rotor from parsed TOML, millimetre keys read as metres
    (:mod:`.rotor_toml_mm`); errors carry the dotted key the file wrote."""
    data, given_mm = si_lengths(data)
    try:
        return _rotor_from_si_data(data, source)
    except InputError as err:
        if err.field not in given_mm:
            raise
        raise InputError(f"{err.message} (in metres; the file writes it in millimetres)", file=err.file,
                         field=given_mm[err.field]) from None


def _rotor_from_si_data(data: Mapping[str, Any], source: str | None) -> Rotor:
    _reject_unknown(data, _TOP_KEYS, "")
    name = _string(data, "name", "")
    note = _string(data, "note", "", required=False, default="")
    shaft = _table(data, "shaft", "", required=True)
    _reject_unknown(shaft, _SHAFT_KEYS, "shaft")
    rotor = Rotor(
        name=name,
        material=_read_material(shaft),
        segments=_read_segments(shaft),
        core=_read_core(data),
        rings=_read_rings(data),
        discs=_read_discs(data),
        note=note,
        source=source,
    )
    uncertainty = _read_uncertainty(data, rotor)
    return dataclasses.replace(rotor, uncertainty=uncertainty) if uncertainty else rotor


def _raw_value(data: Mapping[str, Any], path: str) -> Any:
    """The value the file itself writes at ``path`` (``None`` if it writes none); ``path`` is parsed first."""
    from ..value_paths import parse_path

    p = parse_path(path)
    shaft = data.get("shaft", {})
    if p.kind == "material":
        table = shaft.get("material", {})
    elif p.kind == "core":
        table = data.get("core", {})
    elif p.kind == "rings":
        tables = [t for t in data.get("rings", []) if t.get("side") == p.item]
        table = tables[0] if len(tables) == 1 else {}
    else:
        tables = shaft.get("segments", []) if p.kind == "segments" else data.get("discs", [])
        table = tables[p.item - 1] if p.item <= len(tables) else {}
    return table.get(p.key)


def _read_uncertainty(data: Mapping[str, Any], rotor: Rotor) -> tuple[tuple[str, float], ...]:
    """The optional ``[uncertainty]`` table (formats.md section 4): path -> standard uncertainty.

    Each path must name a numeric value of ``rotor`` (the file's rotor, read
    already) that the file itself writes (not an optional value left to its default).
    """
    from ..value_paths import get_value

    table = _table(data, "uncertainty", "", required=False)
    if table is None:
        return ()
    out = []
    for path, value in flatten(table):
        field = f'uncertainty."{path}"'
        try:
            get_value(rotor, path)
        except InputError as err:
            raise InputError(err.message, field=field) from None
        if _raw_value(data, path) is None:
            raise InputError("names no value of this file (the key it points to is not written in the file)", field=field)
        std = _number({f'"{path}"': value}, f'"{path}"', "uncertainty")
        if std < 0.0:
            raise InputError(f"a standard uncertainty must not be negative, got {value!r}", field=field)
        out.append((path, std))
    return tuple(out)


def _parse(text: str, label: str) -> dict[str, Any]:
    if not text.strip():
        raise InputError("the file is empty", file=label)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:  # its message ends "(at line N, column M)"
        raise InputError(f"TOML syntax error: {err}", file=label) from None
    except ValueError as err:  # tomllib lets int()'s digit limit through (an integer of over 4300 digits)
        raise InputError(f"TOML value not readable: {err}", file=label) from None
    except RecursionError:  # arrays or inline tables nested thousands deep
        raise InputError("TOML syntax error: arrays or inline tables nested too deeply", file=label) from None
    if not data:
        raise InputError("the file holds no keys (only comments or blank lines)", file=label)
    return data


def _warn_implausible(rotor: Rotor, label: str, stacklevel: int) -> None:
    for field, msg in plausibility_warnings(rotor):
        warnings.warn(f"{label}: {field}: {msg}", ImplausibleValueWarning, stacklevel=stacklevel + 1)


def loads_rotor(text: str, *, source: str | None = None) -> Rotor:
    """A validated :class:`Rotor` from TOML text; ``source`` names it in messages (default ``"<string>"``).

    Same rules, errors and warnings as :func:`load_rotor`.
    """
    return _loads_rotor(text, source, stacklevel=3)


def _loads_rotor(text: str, source: str | None, stacklevel: int) -> Rotor:
    """:func:`loads_rotor`; ``stacklevel`` points warnings at the public caller."""
    label = "<string>" if source is None else str(source)
    data = _parse(text, label)
    try:
        rotor = _rotor_from_data(data, source)
    except InputError as err:
        raise (err if err.file else err.with_file(label)) from None
    _warn_implausible(rotor, label, stacklevel)
    return rotor


def load_rotor(path: str | os.PathLike[str]) -> Rotor:
    """Read and validate one rotor TOML file (``formats.md`` section 1); the file is only read.

    Raises :class:`InputError` with ``file=path`` and ``field`` the dotted key
    for a missing required key ("required key is missing"), a value of the
    wrong type, NaN or inf, an unknown key (with a "did you mean" hint), a
    TOML syntax error (the message names the line), an empty file, and any
    rule the :class:`Rotor` checks (positive sizes, inner < outer diameter,
    core on the shaft, 0 < Poisson ratio < 0.5, ring side left/right).
    Optional keys default as in ``formats.md``: segment ``inner_diameter_m``
    0; core ``inner_diameter_m``/``yoke_diameter_m`` and ring
    ``inner_diameter_m`` ``None`` (resolved by :class:`Rotor`); disc inertias 0;
    ``note`` "". Each implausible value warns with :class:`ImplausibleValueWarning`.
    """
    label = str(path)
    try:
        raw = Path(path).read_bytes()
    except OSError as err:
        raise InputError(f"cannot read the file: {err.strerror or err}", file=label) from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise InputError(f"not UTF-8 text (byte {err.start}): TOML files must be UTF-8", file=label) from None
    return _loads_rotor(text, label, stacklevel=3)


def load_rotors(paths: Iterable[str | os.PathLike[str]]) -> tuple[Rotor, ...]:
    """Read several rotor files, in order, refusing a rotor name used twice (the error names both files)."""
    if isinstance(paths, (str, os.PathLike)):
        paths = [paths]
    paths = [str(p) for p in paths]
    return check_unique_names([load_rotor(p) for p in paths], paths)


def check_unique_names(rotors: Iterable[Rotor], sources: Iterable[str]) -> tuple[Rotor, ...]:
    """``rotors`` as a tuple; a name used twice is an :class:`InputError` naming both sources."""
    rotors = tuple(rotors)
    seen: dict[str, str] = {}
    for rotor, source in zip(rotors, sources):
        if rotor.name in seen:
            raise InputError(
                f"duplicate rotor name {rotor.name!r}: {seen[rotor.name]} defines it already "
                "(names must be unique among the rotors of a study)",
                file=source,
                field="name",
            )
        seen[rotor.name] = source
    return rotors
