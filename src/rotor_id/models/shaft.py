"""The bare shaft (plus the file's discs): no core, no rings. For verification."""

from __future__ import annotations

from ..fe.mesh import rotor_mesh
from ..geometry import Rotor
from .base import FEModel, ModelAssembly, ModelOptions
from .common import add_discs, add_shaft
from .modifiers import NO_EXTENSIONS

__all__ = ["build_shaft"]


def build_shaft(rotor: Rotor, options: ModelOptions = ModelOptions()) -> FEModel:
    """Shaft segments and discs only; carries shaft + disc mass."""
    asm = ModelAssembly(rotor, options, rotor_mesh(rotor, options.element_length_m, options.extra_nodes_m))
    add_shaft(asm, NO_EXTENSIONS.modifiers)
    add_discs(asm)
    expected = rotor.shaft_mass_kg + sum(d.mass_kg for d in rotor.discs)
    return asm.finish("shaft", expected, extensions=NO_EXTENSIONS)
