"""Model 01, equivalent diameter, and the API 684 rule (paper Eqs. 1, 2 and 4).

Under the core each shaft element's outer diameter d becomes
``d (1 + pt)`` (Eq. 1) or ``d + (phi_CH - d) pt`` (Eq. 2), shaft material.
The rest of the core, its mass ``M_CH`` less the thickening's and its
diametral inertia less the thickening's, is lumped as discs on the core's
nodes (half of each element's share to either end node), so the model
carries the rotor's mass and the core's inertia exactly. ``pt`` is bounded
above by the value at which the thickening alone weighs ``M_CH`` (where the
remaining mass would turn negative) and by 1.

``api684`` takes the diameter that carries all of ``M_CH`` (Eq. 4) and has
no free parameter; the core's remaining diametral inertia is lumped as in
Model 01.
"""

from __future__ import annotations

import math
from typing import Any, Callable

from ..errors import ModelError
from ..fe.elements import RigidDisc
from ..fe.mesh import rotor_mesh
from ..geometry import Rotor
from .base import FEModel, ModelAssembly, ModelOptions
from .common import (
    add_discs,
    add_rings,
    add_shaft,
    core_element_indices,
    core_parameter,
    element_lengths,
    core_mass_per_length_kg_m,
    core_rotary_inertia_per_length_kg_m,
    require_core,
)
from .extensions import apply_extensions
from .modifiers import NO_EXTENSIONS, Modifiers

__all__ = ["build_equivalent", "build_api684", "pt_upper_bound"]


def _diameters_under_core(rotor: Rotor) -> list[float]:
    core = rotor.core
    edges = rotor.segment_edges_m
    return sorted(
        {s.outer_diameter_m for i, s in enumerate(rotor.segments) if edges[i] < core.end_m and edges[i + 1] > core.start_m}
    )


def _thickened(formula: str, phi_ch: float, pt: Any) -> Callable[[float], Any]:
    if formula == "eq1":
        return lambda d: d * (1.0 + pt)
    return lambda d: d + (phi_ch - d) * pt


def pt_upper_bound(rotor: Rotor, formula: str = "eq1") -> float:
    """Largest ``pt`` (at most 1) for which the thickening weighs no more than the core, dimensionless."""
    core = rotor.core
    rho = rotor.material.density_kg_m3
    c = 4.0 * core.mass_kg / (math.pi * rho * core.length_m)  # d_eq^2 - d^2 at zero remaining mass
    limits = []
    for d in _diameters_under_core(rotor):
        d_api = math.sqrt(d * d + c)
        limits.append(d_api / d - 1.0 if formula == "eq1" else (d_api - d) / (core.outer_diameter_m - d))
    return min([1.0] + limits)


def _add_core_remainder(asm: ModelAssembly, modifiers: Modifiers, thicken: Callable[[float], Any]) -> None:
    """Lump the core's mass and inertia not carried by the thickened shaft onto the core nodes."""
    rotor = asm.rotor
    rho = rotor.material.density_kg_m3
    mass_factor, length_factor = modifiers.core_mass_factor, modifiers.core_length_factor
    mu_core = mass_factor * core_mass_per_length_kg_m(rotor, length_factor)
    j_core = mass_factor * core_rotary_inertia_per_length_kg_m(rotor, length_factor) if asm.options.rotary_inertia else 0.0
    x = asm.mesh.x_m
    lengths = element_lengths(asm, modifiers)
    for e in core_element_indices(asm):
        d = rotor.segment_at(0.5 * (x[e] + x[e + 1])).outer_diameter_m
        d_eq = thicken(d)
        mu_rem = mu_core - rho * math.pi / 4.0 * (d_eq**2 - d**2)
        j_rem = j_core - (rho * math.pi / 64.0 * (d_eq**4 - d**4) if asm.options.rotary_inertia else 0.0)
        half = 0.5 * lengths[e]
        for node in (e, e + 1):
            # an axisymmetric slice's polar inertia is twice its diametral one
            asm.elements.append(
                RigidDisc(node=node, mass_kg=mu_rem * half, diametral_inertia_kg_m2=j_rem * half, polar_inertia_kg_m2=2.0 * j_rem * half)
            )


def build_equivalent(rotor: Rotor, options: ModelOptions = ModelOptions()) -> FEModel:
    """Model 01 with parameter ``pt`` (Eq. 1 or Eq. 2 per ``options.equivalent_formula``)."""
    require_core(rotor, "equivalent")
    asm = ModelAssembly(rotor, options, rotor_mesh(rotor, options.element_length_m, options.extra_nodes_m))
    upper = pt_upper_bound(rotor, options.equivalent_formula)
    pt = asm.add_parameter(core_parameter(
        "equivalent", 0.0, upper, f"relative increase of the shaft diameter under the core ({options.equivalent_formula})"))
    applied = apply_extensions(asm, "equivalent")
    thicken = _thickened(options.equivalent_formula, rotor.core.outer_diameter_m, pt)
    add_shaft(asm, applied.modifiers, thicken)
    _add_core_remainder(asm, applied.modifiers, thicken)
    add_rings(asm, applied.modifiers, asm.mesh.node_at)
    add_discs(asm)
    return asm.finish("equivalent", rotor.total_mass_kg, extensions=applied)


def build_api684(rotor: Rotor, options: ModelOptions = ModelOptions()) -> FEModel:
    """The API 684 equivalent diameter (Eq. 4): the thickening carries all of ``M_CH``."""
    require_core(rotor, "api684")
    core = rotor.core
    c = 4.0 * core.mass_kg / (math.pi * rotor.material.density_kg_m3 * core.length_m)
    thicken = lambda d: math.sqrt(c + d * d)  # noqa: E731
    if any(thicken(d) > core.outer_diameter_m for d in _diameters_under_core(rotor)):
        raise ModelError(
            f"rotor {rotor.name!r}: the API 684 diameter exceeds the core's outer diameter "
            "(the core is denser than the shaft material)"
        )
    asm = ModelAssembly(rotor, options, rotor_mesh(rotor, options.element_length_m, options.extra_nodes_m))
    neutral = NO_EXTENSIONS.modifiers
    add_shaft(asm, neutral, thicken)
    _add_core_remainder(asm, neutral, thicken)
    add_rings(asm, neutral, asm.mesh.node_at)
    add_discs(asm)
    return asm.finish("api684", rotor.total_mass_kg, extensions=NO_EXTENSIONS)
