"""Model 03, branched: the core as a second beam, linked to the shaft by an elastic layer.

The core beam has the shaft's material (E, nu), its own nodes at the shaft's
node positions under the core, the stiffness section per
``options.core_section`` and the core's mass spread uniformly. The shaft and
core beams are linked by translational stiffness spread evenly along the stack:
``Kc / L_CH`` per metre, assembled as consistent elastic-layer elements
(:class:`~rotor_id.fe.elements.ElasticLayer`), so ``Kc`` is the total link
stiffness whatever the mesh and the frequencies converge as it is refined.
Rings hang off the core beam's end nodes.
"""

from __future__ import annotations

from ..fe.elements import ElasticLayer
from ..fe.mesh import rotor_mesh
from ..geometry import Rotor
from .base import FEModel, ModelAssembly, ModelOptions, Parameter
from .extensions import complete_extensions, install_extensions
from .common import add_discs, add_rings, add_shaft, core_beam_for, core_element_indices, require_core

__all__ = ["build_branched", "KC_DEFAULT_N_M"]

KC_DEFAULT_N_M = 5.1e10  # paper Table 5, average


def build_branched(rotor: Rotor, options: ModelOptions = ModelOptions()) -> FEModel:
    """Model 03 with parameter ``Kc`` (total link stiffness, N/m, fitted in log scale)."""
    require_core(rotor, "branched")
    asm = ModelAssembly(rotor, options, rotor_mesh(rotor, options.element_length_m, options.extra_nodes_m))
    kc = asm.add_parameter(
        Parameter(
            name="Kc",
            unit="N/m",
            default=KC_DEFAULT_N_M,
            lower=1.0e6,
            upper=1.0e15,
            log_scale=True,
            description="total stiffness of the core-shaft links, spread evenly along the stack",
        )
    )
    install_extensions(asm, "branched")
    add_shaft(asm)
    elems = core_element_indices(asm)
    x = asm.mesh.x_m
    shaft_nodes = list(range(elems[0], elems[-1] + 2))
    core_nodes = asm.add_nodes("core", [float(x[n]) for n in shaft_nodes])
    to_core = dict(zip(shaft_nodes, core_nodes))
    k_per_length = kc / rotor.core.length_m
    profile = asm.modifier("layer_profile", None)  # the contact_profile extension: k(x) = k * profile(x)
    for e in elems:
        length = float(x[e + 1] - x[e])
        nodes_core = (to_core[e], to_core[e + 1])
        x_mid = 0.5 * float(x[e] + x[e + 1])
        k = k_per_length if profile is None else k_per_length * profile(x_mid)
        beam = core_beam_for(asm, nodes_core, length, rotor.material.youngs_modulus_pa)
        asm.elements.append(beam)
        asm.core_beams.append(beam)
        asm.elements.append(ElasticLayer((e, e + 1), nodes_core, length, k))
        asm.layer_pairs.append(((e, e + 1), nodes_core, length, x_mid))
    add_rings(asm, lambda x_plate: to_core[asm.mesh.node_at(x_plate)])
    add_discs(asm)
    complete_extensions(asm)
    return asm.finish("branched", rotor.total_mass_kg)
