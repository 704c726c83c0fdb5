"""Pieces every core model shares: shaft beams, the core beam, rings and discs."""

from __future__ import annotations

from typing import Any, Callable

from ..errors import InputError
from ..fe.elements import RigidDisc, TimoshenkoBeam
from ..fe.sections import area_m2, second_moment_m4, shear_coefficient
from ..geometry import Rotor
from .base import ModelAssembly, ModelOptions

__all__ = [
    "shaft_beam",
    "add_shaft",
    "core_element_indices",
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
    length_m: float,
    outer_diameter_m: Any = None,
    modulus_factor: Any = 1.0,
) -> TimoshenkoBeam:
    """A shaft element over ``[x_left_m, x_left_m + length_m]``.

    ``outer_diameter_m`` overrides the segment's outer diameter (the
    equivalent-diameter model passes a CasADi expression here);
    ``modulus_factor`` scales the shaft's E and G (the ``shaft_modulus`` extension).
    """
    seg = rotor.segment_at(x_left_m + 0.5 * length_m)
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
    """Indices of the shaft elements that lie under the core."""
    core = asm.rotor.core
    mids = asm.mesh.element_midpoints_m()
    return [i for i, x in enumerate(mids) if core.start_m < x < core.end_m]


def add_shaft(
    asm: ModelAssembly, outer_diameter_under_core: Callable[[float], Any] | None = None
) -> None:
    """Add the shaft's beams; under the core the outer diameter may be overridden.

    ``outer_diameter_under_core(d_shaft)`` maps the segment's outer diameter to
    the one to use (the equivalent-diameter model's thickening).
    """
    x = asm.mesh.x_m
    under = set(core_element_indices(asm)) if outer_diameter_under_core is not None else set()
    for e in range(asm.mesh.n_elements):
        length = float(x[e + 1] - x[e])
        override = None
        if e in under:
            d = asm.rotor.segment_at(0.5 * (x[e] + x[e + 1])).outer_diameter_m
            override = outer_diameter_under_core(d)
        beam = shaft_beam(asm.rotor, asm.options, (e, e + 1), float(x[e]), length, override, asm.modifier("shaft_modulus_factor"))
        asm.elements.append(beam)
        asm.shaft_beams.append(beam)


def core_mass_per_length_kg_m(rotor: Rotor) -> float:
    """M_CH / L_CH: the stack's mass spread uniformly along its length, kg/m."""
    return rotor.core.mass_kg / rotor.core.length_m


def core_rotary_inertia_per_length_kg_m(rotor: Rotor) -> float:
    """Diametral inertia per length of the core, its mass uniform over bore..phi_CH, kg m."""
    core = rotor.core
    return core_mass_per_length_kg_m(rotor) * (core.outer_diameter_m**2 + rotor.core_bore_m**2) / 16.0


def core_beam(
    rotor: Rotor,
    options: ModelOptions,
    nodes: tuple[int, int],
    length_m: float,
    youngs_modulus_pa: Any,
    shear_factor: Any = 1.0,
    mass_factor: Any = 1.0,
) -> TimoshenkoBeam:
    """An element of the core as a hollow beam (section per ``options.core_section``).

    Stiffness from the stiffness section with modulus ``youngs_modulus_pa`` and
    the shaft's Poisson ratio; mass and rotary inertia from the core's mass
    spread uniformly over the full annulus (bore to phi_CH), so the core
    carries exactly ``core.mass_kg`` (times ``mass_factor``, the ``core_mass``
    extension). ``shear_factor`` scales the core's shear stiffness alone (the
    ``core_shear`` extension: a laminated stack is far softer in shear).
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
        mass_per_length_kg_m=mass_factor * core_mass_per_length_kg_m(rotor),
        rotary_inertia_per_length_kg_m=mass_factor * core_rotary_inertia_per_length_kg_m(rotor) if options.rotary_inertia else 0.0,
    )


def add_rings(asm: ModelAssembly, plate_node: Callable[[float], int]) -> None:
    """Shorting rings as rigid bodies held by the node at their end plate.

    ``plate_node(x)`` returns the node that holds a ring whose end plate is at ``x``.
    """
    rotor = asm.rotor
    for ring in rotor.rings:
        x_plate = rotor.ring_plate_m(ring)
        asm.elements.append(
            RigidDisc(
                node=plate_node(x_plate),
                mass_kg=ring.mass_kg,
                diametral_inertia_kg_m2=rotor.ring_diametral_inertia_kg_m2(ring),
                offset_m=rotor.ring_cg_m(ring) - x_plate,
                polar_inertia_kg_m2=rotor.ring_polar_inertia_kg_m2(ring),
            )
        )


def core_beam_for(asm: ModelAssembly, nodes: tuple[int, int], length_m: float, youngs_modulus_pa: Any) -> TimoshenkoBeam:
    """:func:`core_beam` with the assembly's extension modifiers applied."""
    return core_beam(
        asm.rotor, asm.options, nodes, length_m, youngs_modulus_pa,
        shear_factor=asm.modifier("core_shear_factor"), mass_factor=asm.modifier("core_mass_factor"),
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
