"""Dotted paths to one numeric value of a rotor (``docs/formats.md`` section 4).

A path names a value as the rotor file does, with segment and disc indices
counted from 1 in file order and a ring by its side:

====================================  ======================================
``shaft.material.<key>``              ``youngs_modulus_pa``, ``poisson_ratio``, ``density_kg_m3``
``shaft.segments.<i>.<key>``          ``length_m``, ``outer_diameter_m``, ``inner_diameter_m``
``core.<key>``                        ``start_m``, ``length_m``, ``outer_diameter_m``, ``inner_diameter_m``,
                                      ``yoke_diameter_m``, ``mass_kg``
``rings.<left|right>.<key>``          ``length_m``, ``outer_diameter_m``, ``inner_diameter_m``, ``mass_kg``,
                                      ``cg_offset_m``
``discs.<i>.<key>``                   ``position_m``, ``mass_kg``, ``diametral_inertia_kg_m2``,
                                      ``polar_inertia_kg_m2``
====================================  ======================================

:func:`get_value` reads it, :func:`replace_value` returns a new (validated)
rotor with it changed: the geometry nuisance parameters of a calibration.
This module works on any object shaped like :class:`rotor_id.geometry.Rotor`
and imports nothing of the package but its errors.

>>> from rotor_id.geometry import Material, Rotor, ShaftSegment
>>> rotor = Rotor("r", Material(2.05e11, 0.29, 7850.0), (ShaftSegment(0.3, 0.07), ShaftSegment(0.2, 0.09)))
>>> get_value(rotor, "shaft.segments.2.outer_diameter_m")
0.09
>>> replace_value(rotor, "shaft.segments.2.outer_diameter_m", 0.1).segments[1].outer_diameter_m
0.1
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

from .errors import InputError

__all__ = ["ValuePath", "parse_path", "get_value", "replace_value", "PATH_KEYS", "item_field"]

#: Numeric keys per kind of item, as the rotor file names them: the one list (the file reader's keys are
#: these; tests/test_io_uncertainty.py checks them against the geometry's dataclass fields).
PATH_KEYS: dict[str, tuple[str, ...]] = {
    "material": ("youngs_modulus_pa", "poisson_ratio", "density_kg_m3"),
    "segments": ("length_m", "outer_diameter_m", "inner_diameter_m"),
    "core": ("start_m", "length_m", "outer_diameter_m", "inner_diameter_m", "yoke_diameter_m", "mass_kg"),
    "rings": ("length_m", "outer_diameter_m", "inner_diameter_m", "mass_kg", "cg_offset_m"),
    "discs": ("position_m", "mass_kg", "diametral_inertia_kg_m2", "polar_inertia_kg_m2"),
}
_FORMS = "shaft.material.KEY, shaft.segments.I.KEY, core.KEY, rings.left|right.KEY, discs.I.KEY"


_ITEM_PREFIX = {"segments": "shaft.segments", "rings": "rings", "discs": "discs"}


def item_field(kind: str, i: int) -> str:
    """How messages name the ``i``-th (0-based) table of ``kind`` (``"segments"``, ``"rings"``, ``"discs"``):
    counted from 1 in file order, as these paths count (``shaft.segments.1``, ``rings.2``, ``discs.1``).

    >>> item_field("segments", 0), item_field("rings", 1)
    ('shaft.segments.1', 'rings.2')
    """
    return f"{_ITEM_PREFIX[kind]}.{i + 1}"


@dataclass(frozen=True)
class ValuePath:
    """A parsed path: the kind of item (a :data:`PATH_KEYS` key), its index or side (or ``None``), the key."""

    kind: str
    item: int | str | None
    key: str


def _bad(path: str, why: str) -> InputError:
    return InputError(f"{why} (a path has the form {_FORMS})", field=path)


def _index(path: str, token: str) -> int:
    if not token.isdigit() or int(token) < 1:
        raise _bad(path, f"{token!r} is no index: items are counted from 1")
    return int(token)


def parse_path(path: str) -> ValuePath:
    """Parse a dotted path; a malformed one is an :class:`InputError` naming it (``field=path``)."""
    parts = path.split(".")
    head = parts[0]
    if head == "shaft" and len(parts) == 3 and parts[1] == "material":
        kind, item, key = "material", None, parts[2]
    elif head == "shaft" and len(parts) == 4 and parts[1] == "segments":
        kind, item, key = "segments", _index(path, parts[2]), parts[3]
    elif head == "core" and len(parts) == 2:
        kind, item, key = "core", None, parts[1]
    elif head == "rings" and len(parts) == 3:
        if parts[1] not in ("left", "right"):
            raise _bad(path, f"a ring is named by its side, 'left' or 'right', not {parts[1]!r}")
        kind, item, key = "rings", parts[1], parts[2]
    elif head == "discs" and len(parts) == 3:
        kind, item, key = "discs", _index(path, parts[1]), parts[2]
    else:
        raise _bad(path, "names no value of a rotor file")
    if key not in PATH_KEYS[kind]:
        raise _bad(path, f"{key!r} is no numeric value of {kind}; valid: {', '.join(PATH_KEYS[kind])}")
    return ValuePath(kind, item, key)


def _locate(rotor: Any, path: str) -> tuple[ValuePath, Any, int | None]:
    """(parsed path, the item holding the value, its position in its tuple or ``None``)."""
    p = parse_path(path)
    if p.kind == "material":
        return p, rotor.material, None
    if p.kind == "core":
        if rotor.core is None:
            raise InputError("the rotor has no [core]", field=path)
        return p, rotor.core, None
    items = {"segments": rotor.segments, "discs": rotor.discs, "rings": rotor.rings}[p.kind]
    if p.kind == "rings":
        at = [i for i, ring in enumerate(items) if ring.side == p.item]
        if len(at) != 1:
            raise InputError(f"the rotor has {len(at)} rings on the {p.item} side; a path needs exactly one", field=path)
        return p, items[at[0]], at[0]
    if p.item > len(items):
        raise InputError(f"the rotor has {len(items)} {p.kind}; index {p.item} names none", field=path)
    return p, items[p.item - 1], p.item - 1


def get_value(rotor: Any, path: str) -> float:
    """The numeric value at ``path``; a path naming nothing, or an unset optional value, is an :class:`InputError`."""
    p, item, _ = _locate(rotor, path)
    value = getattr(item, p.key)
    if value is None:
        raise InputError("names an optional value the rotor does not set", field=path)
    return float(value)


def replace_value(rotor: Any, path: str, value: float) -> Any:
    """A copy of ``rotor`` with the value at ``path`` set to ``value`` (validated as any rotor is)."""
    p, item, pos = _locate(rotor, path)
    new_item = dataclasses.replace(item, **{p.key: float(value)})
    if p.kind == "material":
        return dataclasses.replace(rotor, material=new_item)
    if p.kind == "core":
        return dataclasses.replace(rotor, core=new_item)
    field = {"segments": "segments", "discs": "discs", "rings": "rings"}[p.kind]
    items = list(getattr(rotor, field))
    items[pos] = new_item
    return dataclasses.replace(rotor, **{field: tuple(items)})
