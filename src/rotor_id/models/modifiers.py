"""What extensions change in a base model: one typed, frozen object passed to the builders.

An extension (:mod:`rotor_id.models.extensions`) acts on a base model in two
ways only: it sets named fields of a :class:`Modifiers` (factors and profiles
the builders apply while they make the base elements), and it returns elements
of its own (:attr:`AppliedExtensions.completions`), which
:meth:`~rotor_id.models.base.ModelAssembly.finish` adds. Builders receive the
modifiers as an argument; there is no call order to remember. Every field's
default is neutral (the base model unchanged), and a name that is not a field
is a :class:`~rotor_id.errors.ModelError` listing the valid ones:

>>> Modifiers().shaft_modulus_factor
1.0
>>> modifiers_from({"core_shear_factr": 0.5}, source="demo")
Traceback (most recent call last):
...
rotor_id.errors.ModelError: extension 'demo' sets unknown modifier(s) core_shear_factr; valid: shaft_modulus_factor, core_shear_factor, core_mass_factor, ring_mass_factor, shaft_diameter_factor_left, shaft_diameter_factor_right, layer_profile, core_offset_m, core_length_factor
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any, Callable, Mapping, Sequence

from ..errors import ModelError

__all__ = ["Modifiers", "LayerProfile", "modifiers_from", "AppliedExtensions", "NO_EXTENSIONS", "MODIFIER_NAMES"]

#: ``(s_left, s_right) -> factors``: the link-stiffness factor of each layer element spanning
#: ``[s_left[i], s_right[i]]`` in stack fraction (0 at the left end plate, 1 at the right);
#: floats or CasADi expressions, one per element.
LayerProfile = Callable[[Sequence[float], Sequence[float]], Sequence[Any]]


@dataclass(frozen=True)
class Modifiers:
    """The changes a base model builder applies, each a float or a CasADi expression.

    Attributes (neutral default in brackets)
    ----------------------------------------
    shaft_modulus_factor: shaft E and G / nominal [1].
    core_shear_factor: the core beam's kappa G A / isotropic value [1].
    core_mass_factor: core mass (and its diametral inertia) / nominal [1].
    ring_mass_factor: both shorting rings' mass (and inertia) / nominal [1].
    shaft_diameter_factor_left, shaft_diameter_factor_right: outer diameter of the shaft
        elements left of the core's left face (right of its right face) / nominal; their
        stiffness, shear stiffness, mass and rotary inertia follow the section [1].
    layer_profile: the branched model's link-stiffness profile along the stack
        (:data:`LayerProfile`) [None: uniform].
    core_offset_m: axial shift of the core (and of the shaft steps at its faces), m [0].
    core_length_factor: core length / nominal, the faces moving symmetrically about the
        core's centre, its mass kept [1].
    """

    shaft_modulus_factor: Any = 1.0
    core_shear_factor: Any = 1.0
    core_mass_factor: Any = 1.0
    ring_mass_factor: Any = 1.0
    shaft_diameter_factor_left: Any = 1.0
    shaft_diameter_factor_right: Any = 1.0
    layer_profile: LayerProfile | None = None
    core_offset_m: Any = 0.0
    core_length_factor: Any = 1.0

    @property
    def moves_core_faces(self) -> bool:
        """True when the core's faces (and so some shaft nodes) move with the parameters."""
        return not (_is_zero(self.core_offset_m) and _is_one(self.core_length_factor))


def _is_zero(v: Any) -> bool:
    return isinstance(v, (int, float)) and v == 0.0


def _is_one(v: Any) -> bool:
    return isinstance(v, (int, float)) and v == 1.0


MODIFIER_NAMES: tuple[str, ...] = tuple(f.name for f in fields(Modifiers))


def modifiers_from(changes: Mapping[str, Any], *, source: str | Mapping[str, str]) -> Modifiers:
    """A :class:`Modifiers` with ``changes`` set, the rest neutral.

    ``source`` names the extension(s) setting them (a mapping field -> extension
    when several contributed), for the error message of an unknown field.
    """
    unknown = [k for k in changes if k not in MODIFIER_NAMES]
    if unknown:
        who = source if isinstance(source, str) else ", ".join(sorted({source[k] for k in unknown}))
        raise ModelError(f"extension {who!r} sets unknown modifier(s) {', '.join(unknown)}; valid: {', '.join(MODIFIER_NAMES)}")
    return Modifiers(**dict(changes))


@dataclass(frozen=True)
class AppliedExtensions:
    """The extensions of one model build: their names, the modifiers, and their element makers.

    ``completions`` are ``assembly -> list of elements`` functions, called once the base
    elements are in place (they may read the assembly's nodes and layer pairs, never change it).
    """

    names: tuple[str, ...] = ()
    modifiers: Modifiers = Modifiers()
    completions: tuple[Callable[[Any], list[Any]], ...] = ()


#: For builders that take no extensions (``shaft``, ``api684``).
NO_EXTENSIONS = AppliedExtensions()
