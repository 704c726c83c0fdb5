"""Model 02, unbranched: a hollow core beam superimposed on the shaft, same nodes.

Under the core, each shaft element gets a second beam on the same two nodes
with Young's modulus ``E_core`` (the parameter), the shaft's Poisson ratio,
the stiffness section per ``options.core_section``, and the core's mass
spread uniformly (see :func:`~rotor_id.models.common.core_beam`). Both beams
share deflection and section rotation at every node.
"""

from __future__ import annotations

from ..fe.mesh import rotor_mesh
from ..geometry import Rotor
from .base import FEModel, ModelAssembly, ModelOptions
from .common import add_discs, add_rings, add_shaft, core_beam_for, core_parameter, core_element_indices, element_lengths, require_core
from .extensions import apply_extensions

__all__ = ["build_unbranched"]


def build_unbranched(rotor: Rotor, options: ModelOptions = ModelOptions()) -> FEModel:
    """Model 02 with parameter ``E_core`` (Pa, fitted in log scale)."""
    require_core(rotor, "unbranched")
    asm = ModelAssembly(rotor, options, rotor_mesh(rotor, options.element_length_m, options.extra_nodes_m))
    e_core = asm.add_parameter(core_parameter("unbranched", 1.0e7, 5.0 * rotor.material.youngs_modulus_pa,
                                              "Young's modulus of the core beam"))
    applied = apply_extensions(asm, "unbranched")
    mods = applied.modifiers
    add_shaft(asm, mods)
    lengths = element_lengths(asm, mods)
    for e in core_element_indices(asm):
        asm.elements.append(core_beam_for(asm, mods, (e, e + 1), lengths[e], e_core))
    add_rings(asm, mods, asm.mesh.node_at)
    add_discs(asm)
    return asm.finish("unbranched", rotor.total_mass_kg, extensions=applied)
