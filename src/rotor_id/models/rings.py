"""Shorting rings: a rigid body held by the end plate, or a short beam cantilevered from it.

A shorting ring closes the cage's bars beyond an end plate of the stack. Its bore is the
core's yoke (``phi_CO``) or its own, well clear of the shaft (on the bundled reconstructions
``phi_CO`` is 1.5-2 x the shaft diameter): the ring touches the rotor only through the bars and
the end plate it is brazed or cast to. The models hold it at the end plate's node (the core
beam's end node in the branched model, the shaft's at the face otherwise), in one of two forms
(:attr:`~rotor_id.models.base.ModelOptions.ring_form`):

* ``"rigid"`` (default): a :class:`~rotor_id.fe.elements.RigidDisc` on the plate node with the
  ring's mass, its centre of gravity ``cg_offset_m`` beyond the plate and its diametral inertia
  about that CG (a hollow cylinder's, ``m ((D^2 + d^2)/16 + L^2/12)``).
* ``"beam"``: the ring's own annulus (``D``, ``d``) as Timoshenko beam elements over its length
  ``L`` centred on its CG, **its own branch**, cantilevered from the plate node (sharing its
  deflection and section rotation: the bars and plate hold the ring's face as a clamp) and free
  at its far face. Not in parallel with the shaft: a beam superposed on the shaft's elements
  would be bonded along its length to a shaft it does not touch (a stiffening the ring cannot
  give, and its bending about the shaft's neutral axis instead of its own face). A ring whose CG
  lies further than ``L/2`` from the plate (bar extensions between plate and ring) is carried by
  a rigid arm from the plate to its near face (:class:`~rotor_id.fe.elements.ArmedBeam`); one
  whose CG lies closer would overlap the stack, and is refused. Mass ``m / L`` per metre and
  rotary inertia ``m (D^2 + d^2) / (16 L)`` per metre (the file's mass, not the section's
  density): mass, CG and diametral inertia are exactly the rigid body's, so as the ring's
  modulus grows the beam form tends to the rigid one (tests/test_model_form_swaps.py checks the
  limit and the exact reference's own short-beam ring). Modulus
  ``ring_youngs_modulus_pa`` (``None``: the shaft's; the file names no ring material; cast
  aluminium or copper rings are 2-3 x softer than steel), the shaft's Poisson ratio, shear per
  ``shaft_shear``, the shear coefficient per ``shear_formula``. Elements: the core's element
  size or ``element_length_m``, at least two per ring.

Both forms scale mass and inertia by ``modifiers.ring_mass_factor`` (the ``ring_mass``
extension). The polar inertia (exporters only) is carried by the rigid form alone.
"""

from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np

from ..errors import InputError
from ..fe.elements import ArmedBeam, RigidDisc, TimoshenkoBeam
from ..fe.sections import area_m2, second_moment_m4, shear_coefficient
from ..geometry import Ring
from ..value_paths import item_field
from .base import ModelAssembly
from .layout import shaft_node_positions
from .modifiers import Modifiers

__all__ = ["add_rings", "ring_element_length_m", "MIN_RING_ELEMENTS"]

#: A ring as a beam gets at least this many elements.
MIN_RING_ELEMENTS = 2
_TOL_M = 1e-9


def add_rings(asm: ModelAssembly, modifiers: Modifiers, plate_node: Callable[[float], int]) -> None:
    """The rotor's shorting rings, each held by the node at its end plate (moving with it).

    ``plate_node(x)`` returns the node that holds a ring whose nominal end plate is at ``x``;
    the form per ``asm.options.ring_form`` (module docstring).
    """
    rotor = asm.rotor
    factor = modifiers.ring_mass_factor
    for i, ring in enumerate(rotor.rings):
        x_plate = rotor.ring_plate_m(ring)
        node = plate_node(x_plate)
        if asm.options.ring_form == "beam":
            asm.elements.extend(_ring_beam(asm, modifiers, i, ring, node))
            continue
        asm.elements.append(
            RigidDisc(
                node=node,
                mass_kg=factor * ring.mass_kg,
                diametral_inertia_kg_m2=factor * rotor.ring_diametral_inertia_kg_m2(ring),
                offset_m=rotor.ring_cg_m(ring) - x_plate,
                polar_inertia_kg_m2=rotor.ring_polar_inertia_kg_m2(ring),
            )
        )


def ring_element_length_m(asm: ModelAssembly) -> float:
    """Target element size of a ring beam: ``element_length_m``, else the largest element along the core, m."""
    if asm.options.element_length_m is not None:
        return float(asm.options.element_length_m)
    core, x = asm.rotor.core, np.asarray(asm.mesh.x_m, float)
    inside = (x[:-1] >= core.start_m - _TOL_M) & (x[1:] <= core.end_m + _TOL_M)
    return float(np.diff(x)[inside].max())


def _node_position(asm: ModelAssembly, modifiers: Modifiers, node: int) -> Any:
    """Actual position of ``node`` (float, or a CasADi expression when the core's faces move), m."""
    n_shaft = asm.mesh.n_nodes
    if node < n_shaft:
        return shaft_node_positions(asm.rotor, asm.mesh, modifiers)[node]
    return asm.appended_positions[node - n_shaft]


def _ring_beam(asm: ModelAssembly, modifiers: Modifiers, index: int, ring: Ring, holder: int) -> list[Any]:
    """The elements of ring ``index`` as a short beam cantilevered from node ``holder``."""
    rotor, opts = asm.rotor, asm.options
    gap = ring.cg_offset_m - 0.5 * ring.length_m  # plate to the ring's near face, m
    if gap < -_TOL_M:
        raise InputError(
            f"as a beam (ring_form='beam') the ring must lie beyond its end plate, but its cg_offset_m "
            f"{ring.cg_offset_m!r} m is less than half its length_m {ring.length_m!r} m",
            file=rotor.source, field=f"{item_field('rings', index)}.cg_offset_m")
    gap = max(gap, 0.0)
    sign = -1.0 if ring.side == "left" else 1.0
    x_plate = rotor.ring_plate_m(ring)
    n_el = max(MIN_RING_ELEMENTS, math.ceil(ring.length_m / ring_element_length_m(asm) - 1e-9))
    # nominal positions from the near face outwards; the near face is the holder (through the arm)
    offsets = sign * (gap + ring.length_m * np.arange(n_el + 1) / n_el)
    plate_at = _node_position(asm, modifiers, holder)
    x_nominal = [x_plate + float(o) for o in offsets[1:]]
    ids = asm.add_nodes(f"ring_{ring.side}", x_nominal, [plate_at + float(o) for o in offsets[1:]])
    chain = (holder,) + ids
    e = opts.ring_youngs_modulus_pa if opts.ring_youngs_modulus_pa is not None else rotor.material.youngs_modulus_pa
    do, di, nu = ring.outer_diameter_m, rotor.ring_inner_diameter_m(ring), rotor.material.poisson_ratio
    area, inertia = area_m2(do, di), second_moment_m4(do, di)
    kga = shear_coefficient(di / do, nu, opts.shear_formula) * e / (2.0 * (1.0 + nu)) * area if opts.shaft_shear else None
    mu = modifiers.ring_mass_factor * ring.mass_kg / ring.length_m
    h = ring.length_m / n_el
    out: list[Any] = []
    for k in range(n_el):
        a, b = chain[k], chain[k + 1]
        nodes = (b, a) if sign < 0 else (a, b)  # left to right
        beam = TimoshenkoBeam(nodes=nodes, length_m=h, bending_stiffness_n_m2=e * inertia, shear_stiffness_n=kga,
                              mass_per_length_kg_m=mu, rotary_inertia_per_length_kg_m=mu * (do**2 + di**2) / 16.0)
        if k == 0 and gap > 0.0:  # the near face rides on the plate node through the rigid arm
            out.append(ArmedBeam(beam, end=1 if sign < 0 else 0, holder=holder, arm_m=sign * gap))
        else:
            out.append(beam)
    return out
