"""What each core model is in the reference's own terms: one :class:`ReferenceCore` registered per model.

A core model's facts (its parameter's name, unit, default) are its record in
:mod:`rotor_id.core_models`; its finite-element physics is a builder in
:data:`rotor_id.models.MODEL_BUILDERS`; its physics for the exact reference is registered here,
re-stated in continuum terms (beams, layers, rigid bodies) without importing the FE code. A
:class:`ReferenceCore` says, for a rotor and a parameter value, how a span under the core is
built from the shaft's own beam there, and which beam holds the rings (:class:`CoreSpans`); its
builder checks the value (raising :class:`~rotor_id.errors.ModelError`) once, before any span is
built. :func:`~rotor_id.reference.from_rotor` does the rest the same way for every model: the
shaft's spans, the cuts at the core's faces, the discs on the shaft, the parameter's default.

The beams the builders combine are here too (:func:`shaft_beam`, :func:`core_beam`), so that a
new model's reference physics is written with the reference's own pieces.

>>> from rotor_id.geometry import Material, Rotor, ShaftSegment
>>> bar = Rotor("bar", Material(2.1e11, 0.3, 7800.0), (ShaftSegment(1.0, 0.05),))
>>> beam = shaft_beam(bar, 0.05, 0.0, ReferenceOptions())
>>> round(beam.bending_stiffness_n_m2, 1), round(beam.mass_per_length_kg_m, 4)
(64427.2, 15.3153)
>>> reference_core("Branched")
Traceback (most recent call last):
...
rotor_id.errors.ModelError: unknown model 'Branched'; expected one of shaft, equivalent, api684, unbranched, branched
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import MappingProxyType
from typing import Callable, Literal, Mapping

from ..core_models import core_model
from ..errors import InputError, ModelError
from ..geometry import Rotor, ShaftSegment, annulus_area_m2, annulus_second_moment_m4
from .description import Beam, Span
from .sections import shear_coefficient

__all__ = ["ReferenceOptions", "CoreSpans", "ReferenceCore", "SpanUnderCore", "register_reference_core",
           "unregister_reference_core", "reference_core", "REFERENCE_CORES", "shaft_beam", "core_beam"]


@dataclass(frozen=True)
class ReferenceOptions:
    """The physics options of :func:`~rotor_id.reference.from_rotor` (they mean what
    :class:`~rotor_id.models.ModelOptions`' do).

    ``interface_rotation_n_m_rad``: the total rotational link stiffness ``Kr`` between core and
    shaft, N m/rad, spread as ``Kr / L_CH`` per metre (only a :class:`ReferenceCore` with
    ``takes_interface_rotation`` accepts a non-zero one).
    """

    shear_formula: str = "hutchinson"
    core_section: str = "full"
    equivalent_formula: str = "eq1"
    shaft_shear: bool = True
    core_shear: bool = True
    rotary_inertia: bool = True
    interface_rotation_n_m_rad: float = 0.0


#: ``(start_m, end_m, the shaft segment there, the shaft's beam there) -> Span``: a span under the core.
SpanUnderCore = Callable[[float, float, ShaftSegment, Beam], Span]


@dataclass(frozen=True)
class CoreSpans:
    """A core model on one rotor at one parameter value: how a span under the core is built, and
    which beam holds the rings (``"core"``: the core beam of :class:`~rotor_id.reference.Span`)."""

    span_under_core: SpanUnderCore
    ring_holder: Literal["shaft", "core"] = "shaft"


@dataclass(frozen=True)
class ReferenceCore:
    """One core model's reference physics.

    Attributes
    ----------
    name: the core model's name, as registered in :mod:`rotor_id.core_models`.
    build: ``(rotor, value, options) -> CoreSpans``: ``value`` is the parameter in SI units
        (``None`` for a model without one), already defaulted; the builder checks it against the
        rotor (a :class:`~rotor_id.errors.ModelError` naming the bound) and the options it reads.
        ``None``: the model has no core at all (the bare shaft; rings are left out too).
    rotor_default: ``(rotor, record's default, options) -> the default on this rotor``, for a
        default that depends on the rotor (e.g. held within a bound); ``None``: the record's.
    takes_interface_rotation: the model accepts ``interface_rotation_n_m_rad``.
    """

    name: str
    build: Callable[[Rotor, float | None, ReferenceOptions], CoreSpans] | None
    rotor_default: Callable[[Rotor, float, ReferenceOptions], float] | None = None
    takes_interface_rotation: bool = False


_REGISTRY: dict[str, ReferenceCore] = {}
#: The registered reference physics by model name, in registration order (read-only, live).
REFERENCE_CORES: Mapping[str, ReferenceCore] = MappingProxyType(_REGISTRY)


def register_reference_core(core: ReferenceCore) -> ReferenceCore:
    """Add ``core``'s reference physics; its name must be a registered core model, once. Returns it."""
    core_model(core.name)
    if core.name in _REGISTRY:
        raise ModelError(f"the reference physics of core model {core.name!r} is registered twice")
    _REGISTRY[core.name] = core
    return core


def unregister_reference_core(name: str) -> None:
    """Remove ``name``'s reference physics (an unknown name is a :class:`ModelError`)."""
    reference_core(name)
    del _REGISTRY[name]


def reference_core(name: str) -> ReferenceCore:
    """The registered reference physics of ``name``; unknown: a :class:`ModelError` listing the valid ones."""
    try:
        return _REGISTRY[name]
    except (KeyError, TypeError):
        raise ModelError(f"unknown model {name!r}; expected one of {', '.join(_REGISTRY)}") from None


def shaft_beam(rotor: Rotor, outer_m: float, inner_m: float, options: ReferenceOptions) -> Beam:
    """The shaft's material over the annulus ``outer_m``..``inner_m``, m (shear per ``options.shaft_shear``,
    rotary inertia ``rho I`` per ``options.rotary_inertia``)."""
    mat = rotor.material
    rotary = options.rotary_inertia
    area, inertia = annulus_area_m2(outer_m, inner_m), annulus_second_moment_m4(outer_m, inner_m)
    kga = (shear_coefficient(outer_m, inner_m, mat.poisson_ratio, options.shear_formula) * mat.shear_modulus_pa * area
           if options.shaft_shear else math.inf)
    return Beam(mat.youngs_modulus_pa * inertia, kga, mat.density_kg_m3 * area, mat.density_kg_m3 * inertia if rotary else 0.0)


def core_beam(rotor: Rotor, youngs_modulus_pa: float, options: ReferenceOptions) -> Beam:
    """The core as a hollow beam: modulus ``youngs_modulus_pa``, the shaft's Poisson ratio, the section
    per ``options.core_section`` (bore to phi_CH or to the yoke), shear per ``options.core_shear``;
    mass ``M_CH / L_CH`` per metre and rotary inertia ``M_CH/L_CH (D^2 + d^2)/16`` (the mass uniform
    over the full annulus, whatever the section)."""
    core, bore, nu = rotor.core, rotor.core_bore_m, rotor.material.poisson_ratio
    if options.core_section == "yoke":
        if core.yoke_diameter_m is None:
            raise InputError("core_section='yoke' needs the core's yoke diameter", file=rotor.source, field="core.yoke_diameter_m")
        outer = core.yoke_diameter_m
    elif options.core_section == "full":
        outer = core.outer_diameter_m
    else:
        raise ModelError(f"core_section must be 'full' or 'yoke', got {options.core_section!r}")
    area, inertia = annulus_area_m2(outer, bore), annulus_second_moment_m4(outer, bore)
    g = youngs_modulus_pa / (2.0 * (1.0 + nu))
    kga = shear_coefficient(outer, bore, nu, options.shear_formula) * g * area if options.core_shear else math.inf
    mu = core.mass_kg / core.length_m
    j = mu * (core.outer_diameter_m**2 + bore**2) / 16.0 if options.rotary_inertia else 0.0
    return Beam(youngs_modulus_pa * inertia, kga, mu, j)
