"""The modelling choices every core model shares (:class:`ModelOptions`)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from ..errors import ModelError
from ..fe.elements import LAYER_FORMS, LayerForm
from ..fe.sections import SHEAR_FORMULAS, ShearFormula

__all__ = ["ModelOptions", "RING_FORMS", "RingForm"]

RingForm = Literal["rigid", "beam"]
#: How a shorting ring is idealised (:func:`rotor_id.models.rings.add_rings`).
RING_FORMS: tuple[str, ...] = ("rigid", "beam")


@dataclass(frozen=True)
class ModelOptions:
    """Modelling choices shared by all core models.

    Attributes
    ----------
    element_length_m: target element size, m (``None``: shaft length / 50, and at most core length / 12
        along the core: :data:`~rotor_id.fe.mesh.DEFAULT_ELEMENTS_ALONG_SHAFT`, :data:`~rotor_id.fe.mesh.DEFAULT_MIN_CORE_ELEMENTS`).
    extra_nodes_m: additional node positions (e.g. accelerometer stations), m.
    shear_formula: Timoshenko shear coefficient, ``"hutchinson"`` (2001) or ``"cowper"`` (1966).
    shaft_shear: shear deformation in the shaft elements.
    rotary_inertia: rotary inertia of beam sections (and of the equivalent model's core
        discs, which stand in for core sections). Rings and discs keep theirs always.
    core_shear: shear deformation in the core beam (unbranched, branched).
    core_section: stiffness section of the core beam: ``"full"`` (bore to phi_CH) or
        ``"yoke"`` (bore to phi_CO, the slotted teeth carrying no bending). The core's
        mass is spread uniformly over the full annulus either way.
    equivalent_formula: ``"eq1"`` phi_EQV = phi_E (1 + pt), or ``"eq2"``
        phi_EQV = phi_E + (phi_CH - phi_E) pt (the paper's Eqs. 1 and 2).
    layer_form: the branched model's core-shaft layer (and the ``interface_rotation`` one):
        ``"consistent"`` (the distributed layer, relative motion interpolated linearly along each
        element) or ``"lumped"`` (node-to-node springs, each carrying half of each adjacent
        element's share: the paper's Model 03, section 2.3). Both converge to the same continuous
        layer as the mesh is refined (:class:`~rotor_id.fe.elements.ElasticLayer`).
    ring_form: a shorting ring as a ``"rigid"`` body held by the end plate's node, or as a short
        ``"beam"`` of its own annulus cantilevered from that node (:mod:`rotor_id.models.rings`).
    ring_youngs_modulus_pa: Young's modulus of a ``"beam"`` ring, Pa (``None``: the shaft's; the
        rotor file states no ring material); its Poisson ratio is the shaft's.
    extensions: names of :mod:`rotor_id.models.extensions` mechanisms to add, each
        with its own parameters after the base model's.
    """

    element_length_m: float | None = None
    extra_nodes_m: tuple[float, ...] = ()
    shear_formula: ShearFormula = "hutchinson"
    shaft_shear: bool = True
    rotary_inertia: bool = True
    core_shear: bool = True
    core_section: Literal["full", "yoke"] = "full"
    equivalent_formula: Literal["eq1", "eq2"] = "eq1"
    layer_form: LayerForm = "consistent"
    ring_form: RingForm = "rigid"
    ring_youngs_modulus_pa: float | None = None
    extensions: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "extra_nodes_m", tuple(float(x) for x in self.extra_nodes_m))
        object.__setattr__(self, "extensions", tuple(self.extensions))
        for name, allowed in (("shear_formula", SHEAR_FORMULAS), ("core_section", ("full", "yoke")),
                              ("equivalent_formula", ("eq1", "eq2")), ("layer_form", LAYER_FORMS),
                              ("ring_form", RING_FORMS)):
            if getattr(self, name) not in allowed:
                raise ModelError(f"{name} must be one of {', '.join(map(repr, allowed))}, got {getattr(self, name)!r}")
        for name in ("element_length_m", "ring_youngs_modulus_pa"):
            value = getattr(self, name)
            if value is not None and not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ModelError(f"{name} must be positive, got {value!r}")
