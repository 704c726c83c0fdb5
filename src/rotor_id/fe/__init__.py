"""Finite elements for planar rotor bending: sections, elements, mesh, assembly."""

from .assembly import assemble
from .elements import (
    DOFS_PER_NODE,
    LAYER_FORMS,
    ElasticLayer,
    RigidDisc,
    RotationalSpring,
    TimoshenkoBeam,
    TranslationalSpring,
    node_dofs,
)
from .mesh import AxialMesh, axial_mesh, rotor_mesh
from .sections import SHEAR_FORMULAS, area_m2, second_moment_m4, shear_coefficient

__all__ = [
    "assemble",
    "DOFS_PER_NODE",
    "LAYER_FORMS",
    "ElasticLayer",
    "RigidDisc",
    "RotationalSpring",
    "TimoshenkoBeam",
    "TranslationalSpring",
    "node_dofs",
    "AxialMesh",
    "axial_mesh",
    "rotor_mesh",
    "SHEAR_FORMULAS",
    "area_m2",
    "second_moment_m4",
    "shear_coefficient",
]
