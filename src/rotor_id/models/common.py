"""Pieces every core model shares: shaft beams, the core beam, rings (:mod:`.rings`) and discs."""

from __future__ import annotations

from dataclasses import replace
from typing import Any, Callable

from ..core_models import core_model
from ..errors import InputError
from ..fe.elements import RigidDisc, TimoshenkoBeam
from ..fe.sections import area_m2, second_moment_m4, shear_coefficient
from ..geometry import Rotor, ShaftSegment
from ..parameter import ParameterSpec
from .base import ModelAssembly, ModelOptions
from .layout import shaft_node_positions
from .modifiers import Modifiers
from .rings import add_rings

__all__ = [
    "core_parameter",
    "shaft_beam",
    "add_shaft",
    "core_element_indices",
    "element_lengths",
    "core_beam",
    "core_mass_per_length_kg_m",
    "core_rotary_inertia_per_length_kg_m",
    "core_beam_for",
    "add_rings",
    "add_discs",
    "require_core",
]


def require_core(rotor: Rotor, model: str) -> None:
    if rotor.core is None:
        raise InputError(f"the {model!r} model needs a [core] table", file=rotor.source, field="core")


def shaft_beam(
    rotor: Rotor,
    options: ModelOptions,
    nodes: tuple[int, int],
    x_left_m: float,
    length_m: Any,
    outer_diameter_m: Any = None,
    modulus_factor: Any = 1.0,
    *,
    segment: ShaftSegment | None = None,
) -> TimoshenkoBeam:
    """A shaft element over ``[x_left_m, x_left_m + length_m]``.

    ``outer_diameter_m`` overrides the segment's outer diameter (the
    equivalent-diameter model and the ``shaft_diameter_*`` extensions pass
    CasADi expressions here); ``modulus_factor`` scales the shaft's E and G
    (the ``shaft_modulus`` extension). ``segment`` is the shaft segment the
    element lies in (default: the one at its midpoint; give it when
    ``length_m`` is a CasADi expression).
    """
    seg = rotor.segment_at(x_left_m + 0.5 * length_m) if segment is None else segment
    mat = rotor.material
    do = seg.outer_diameter_m if outer_diameter_m is None else outer_diameter_m
    di = seg.inner_diameter_m
    area, inertia = area_m2(do, di), second_moment_m4(do, di)
    kappa_ga = None
    if options.shaft_shear:
        kappa_ga = modulus_factor * shear_coefficient(di / do, mat.poisson_ratio, options.shear_formula) * mat.shear_modulus_pa * area
    return TimoshenkoBeam(
        nodes=nodes,
        length_m=length_m,
        bending_stiffness_n_m2=modulus_factor * mat.youngs_modulus_pa * inertia,
        shear_stiffness_n=kappa_ga,
        mass_per_length_kg_m=mat.density_kg_m3 * area,
        rotary_inertia_per_length_kg_m=mat.density_kg_m3 * inertia if options.rotary_inertia else 0.0,
    )


def core_element_indices(asm: ModelAssembly) -> list[int]:
    """Indices of the shaft elements that lie under the core (at its nominal position)."""
    core = asm.rotor.core
    mids = asm.mesh.element_midpoints_m()
    return [i for i, x in enumerate(mids) if core.start_m < x < core.end_m]


def element_lengths(asm: ModelAssembly, modifiers: Modifiers) -> list[Any]:
    """Length of every shaft element, floats or CasADi expressions when the core's faces move, m."""
    x = shaft_node_positions(asm.rotor, asm.mesh, modifiers)
    return [x[e + 1] - x[e] for e in range(asm.mesh.n_elements)]


def _outer_diameter_factor(rotor: Rotor, x_mid_m: float, modifiers: Modifiers) -> Any:
    """The ``shaft_diameter_*`` factor of an element outside the core (1 under it or without a core)."""
    if rotor.core is None:
        return 1.0
    if x_mid_m < rotor.core.start_m:
        return modifiers.shaft_diameter_factor_left
    if x_mid_m > rotor.core.end_m:
        return modifiers.shaft_diameter_factor_right
    return 1.0


def add_shaft(
    asm: ModelAssembly, modifiers: Modifiers, outer_diameter_under_core: Callable[[float], Any] | None = None
) -> None:
    """Add the shaft's beams, with the modifiers' modulus and diameter factors and moved nodes.

    ``outer_diameter_under_core(d_shaft)`` maps the segment's outer diameter to
    the one to use under the core (the equivalent-diameter model's thickening).
    For interpolating deflections, :attr:`ModelAssembly.shaft_beams` keeps each
    element at its nominal length.
    """
    x = asm.mesh.x_m
    under = set(core_element_indices(asm)) if outer_diameter_under_core is not None else set()
    lengths = element_lengths(asm, modifiers)
    for e in range(asm.mesh.n_elements):
        x_mid = 0.5 * float(x[e] + x[e + 1])
        seg = asm.rotor.segment_at(x_mid)
        if e in under:
            diameter = outer_diameter_under_core(seg.outer_diameter_m)
        else:
            factor = _outer_diameter_factor(asm.rotor, x_mid, modifiers)
            diameter = None if isinstance(factor, float) and factor == 1.0 else factor * seg.outer_diameter_m
        beam = shaft_beam(asm.rotor, asm.options, (e, e + 1), float(x[e]), lengths[e], diameter,
                          modifiers.shaft_modulus_factor, segment=seg)
        asm.elements.append(beam)
        asm.shaft_beams.append(beam if isinstance(lengths[e], float) else replace(beam, length_m=float(x[e + 1] - x[e])))


def core_mass_per_length_kg_m(rotor: Rotor, length_factor: Any = 1.0) -> Any:
    """M_CH / L_CH: the stack's mass spread uniformly along its length (``length_factor`` x L_CH), kg/m."""
    return rotor.core.mass_kg / (rotor.core.length_m * length_factor)


def core_rotary_inertia_per_length_kg_m(rotor: Rotor, length_factor: Any = 1.0) -> Any:
    """Diametral inertia per length of the core, its mass uniform over bore..phi_CH, kg m."""
    core = rotor.core
    return core_mass_per_length_kg_m(rotor, length_factor) * (core.outer_diameter_m**2 + rotor.core_bore_m**2) / 16.0


def core_beam(
    rotor: Rotor,
    options: ModelOptions,
    nodes: tuple[int, int],
    length_m: Any,
    youngs_modulus_pa: Any,
    shear_factor: Any = 1.0,
    mass_factor: Any = 1.0,
    length_factor: Any = 1.0,
) -> TimoshenkoBeam:
    """An element of the core as a hollow beam (section per ``options.core_section``).

    Stiffness from the stiffness section with modulus ``youngs_modulus_pa`` and
    the shaft's Poisson ratio; mass and rotary inertia from the core's mass
    spread uniformly over the full annulus (bore to phi_CH), so the core
    carries exactly ``core.mass_kg`` (times ``mass_factor``, the ``core_mass``
    extension). ``shear_factor`` scales the core's shear stiffness alone (the
    ``core_shear`` extension: a laminated stack is far softer in shear);
    ``length_factor`` is the core's length / nominal (``core_length``: the same
    mass over a longer stack).
    """
    core = rotor.core
    bore = rotor.core_bore_m
    if options.core_section == "yoke":
        if core.yoke_diameter_m is None:
            raise InputError(
                "core_section='yoke' needs the core's yoke diameter", file=rotor.source, field="core.yoke_diameter_m"
            )
        outer = core.yoke_diameter_m
    else:
        outer = core.outer_diameter_m
    nu = rotor.material.poisson_ratio
    area, inertia = area_m2(outer, bore), second_moment_m4(outer, bore)
    kappa_ga = None
    if options.core_shear:
        kappa_ga = shear_factor * shear_coefficient(bore / outer, nu, options.shear_formula) * youngs_modulus_pa / (2.0 * (1.0 + nu)) * area
    return TimoshenkoBeam(
        nodes=nodes,
        length_m=length_m,
        bending_stiffness_n_m2=youngs_modulus_pa * inertia,
        shear_stiffness_n=kappa_ga,
        mass_per_length_kg_m=mass_factor * core_mass_per_length_kg_m(rotor, length_factor),
        rotary_inertia_per_length_kg_m=(
            mass_factor * core_rotary_inertia_per_length_kg_m(rotor, length_factor) if options.rotary_inertia else 0.0
        ),
    )


def core_beam_for(
    asm: ModelAssembly, modifiers: Modifiers, nodes: tuple[int, int], length_m: Any, youngs_modulus_pa: Any
) -> TimoshenkoBeam:
    """:func:`core_beam` with the modifiers' core shear, mass and length factors applied."""
    return core_beam(
        asm.rotor, asm.options, nodes, length_m, youngs_modulus_pa,
        shear_factor=modifiers.core_shear_factor, mass_factor=modifiers.core_mass_factor,
        length_factor=modifiers.core_length_factor,
    )


def add_discs(asm: ModelAssembly) -> None:
    """The file's discs, on the shaft nodes at their positions."""
    for disc in asm.rotor.discs:
        asm.elements.append(
            RigidDisc(
                node=asm.mesh.node_at(disc.position_m),
                mass_kg=disc.mass_kg,
                diametral_inertia_kg_m2=disc.diametral_inertia_kg_m2,
                polar_inertia_kg_m2=disc.polar_inertia_kg_m2,
            )
        )


def core_parameter(model: str, lower: float, upper: float, description: str) -> ParameterSpec:
    """The :class:`~rotor_id.parameter.ParameterSpec` of core model ``model``'s parameter: name, unit,
    default and scale from its :class:`~rotor_id.core_models.CoreModel` record, the bounds (which may
    depend on the rotor) from the builder; the default is held within them."""
    record = core_model(model)
    return ParameterSpec(name=record.parameter, unit=record.unit, default=min(max(record.default, lower), upper),
                         lower=lower, upper=upper, log_scale=record.log_scale, description=description)
