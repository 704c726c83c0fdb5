"""Model 03, branched: the core as a second beam, linked to the shaft by an elastic layer.

The core beam has the shaft's material (E, nu), its own nodes at the shaft's
node positions under the core, the stiffness section per
``options.core_section`` and the core's mass spread uniformly. The shaft and
core beams are linked by translational stiffness spread evenly along the stack:
``Kc / L_CH`` per metre, assembled as elastic-layer elements
(:class:`~rotor_id.fe.elements.ElasticLayer`; consistent by default,
node-to-node springs with ``options.layer_form="lumped"``, the paper's
form), so ``Kc`` is the total link stiffness whatever the mesh and the
frequencies converge as it is refined. Rings hang off the core beam's end nodes.
"""

from __future__ import annotations

from dataclasses import replace

from ..fe.elements import ElasticLayer
from ..fe.mesh import rotor_mesh
from ..geometry import Rotor
from .base import FEModel, LayerPair, ModelAssembly, ModelOptions
from .common import add_discs, core_parameter, add_rings, add_shaft, core_beam_for, core_element_indices, element_lengths, require_core
from .extensions import apply_extensions
from .layout import shaft_node_positions

__all__ = ["build_branched"]


def build_branched(rotor: Rotor, options: ModelOptions = ModelOptions()) -> FEModel:
    """Model 03 with parameter ``Kc`` (total link stiffness, N/m, fitted in log scale)."""
    require_core(rotor, "branched")
    asm = ModelAssembly(rotor, options, rotor_mesh(rotor, options.element_length_m, options.extra_nodes_m))
    kc = asm.add_parameter(core_parameter("branched", 1.0e6, 1.0e15,
                                          "total stiffness of the core-shaft links, spread evenly along the stack"))
    applied = apply_extensions(asm, "branched")
    mods = applied.modifiers
    add_shaft(asm, mods)
    elems = core_element_indices(asm)
    x = asm.mesh.x_m
    shaft_nodes = list(range(elems[0], elems[-1] + 2))
    positions = shaft_node_positions(rotor, asm.mesh, mods)
    core_nodes = asm.add_nodes("core", [float(x[n]) for n in shaft_nodes], [positions[n] for n in shaft_nodes])
    to_core = dict(zip(shaft_nodes, core_nodes))
    lengths = element_lengths(asm, mods)
    core = rotor.core
    s_left = [(float(x[e]) - core.start_m) / core.length_m for e in elems]
    s_right = [(float(x[e + 1]) - core.start_m) / core.length_m for e in elems]
    factors = [1.0] * len(elems) if mods.layer_profile is None else mods.layer_profile(s_left, s_right)
    k_per_length = kc / (core.length_m * mods.core_length_factor)  # Kc the total over the (moved) stack
    for e, f, s0, s1 in zip(elems, factors, s_left, s_right):
        nodes_core = (to_core[e], to_core[e + 1])
        beam = core_beam_for(asm, mods, nodes_core, lengths[e], rotor.material.youngs_modulus_pa)
        asm.elements.append(beam)
        # for interpolating deflections the core beam keeps its nominal length (as the shaft's do)
        asm.core_beams.append(beam if isinstance(lengths[e], float) else replace(beam, length_m=float(x[e + 1] - x[e])))
        asm.elements.append(ElasticLayer((e, e + 1), nodes_core, lengths[e], k_per_length * f, options.layer_form))
        asm.layer_pairs.append(LayerPair((e, e + 1), nodes_core, lengths[e], s0, s1))
    add_rings(asm, mods, lambda x_plate: to_core[asm.mesh.node_at(x_plate)])
    add_discs(asm)
    return asm.finish("branched", rotor.total_mass_kg, extensions=applied)
