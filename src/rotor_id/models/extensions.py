"""The catalogue of candidate model extensions: the named physical mechanisms a base core model lacks.

The record, its registry and its application to a build are :mod:`rotor_id.models.extension_registry`
(its names importable from here too); this module registers the mechanisms. Each :class:`Extension` brings its own parameters (CasADi symbols, so the
exact sensitivities come for free) and acts on the model in two ways only:
:attr:`Extension.modifies` returns fields of the typed, frozen
:class:`~rotor_id.models.modifiers.Modifiers` that the builders receive as an
argument (a stiffness or mass factor, a layer profile, a moved core face), and
:attr:`Extension.elements` returns elements of its own (a rotational layer, an
end mass), which :meth:`~rotor_id.models.base.ModelAssembly.finish` adds.
:func:`apply_extensions` does both for a build. Adding a mechanism is one
:func:`register` call in this module; the registry names are the cause names
of the diagnosis. The catalogue (parameters, units, bounds, physics) is
``docs/mechanisms.md``.

Every extension's default values leave the base model unchanged, so a base
model and its extension agree at the defaults:

>>> from rotor_id.geometry import Core, Material, Rotor, ShaftSegment
>>> from rotor_id.models import build_model
>>> from rotor_id.modal import solve_modes
>>> rotor = Rotor("r", Material(2.05e11, 0.29, 7850.0), (ShaftSegment(0.3, 0.07), ShaftSegment(0.2, 0.09),
...               ShaftSegment(0.3, 0.07)), core=Core(start_m=0.3, length_m=0.2, outer_diameter_m=0.22, mass_kg=40.0))
>>> base = solve_modes(build_model(rotor, "branched")).frequencies_hz
>>> ext = build_model(rotor, "branched", extensions=("core_shear",))
>>> ext.parameter_names
('Kc', 'core_shear_factor')
>>> bool(abs(solve_modes(ext).frequencies_hz / base - 1).max() < 1e-9)
True
"""

from __future__ import annotations

from typing import Any, Callable, Sequence

import casadi as ca

from ..errors import ModelError
from ..fe.elements import RigidDisc, RotationalLayer
from ..geometry import Rotor
from ..parameter import ParameterSpec
from .base import ModelAssembly
from .extension_registry import (CORE_MODELS, EXTENSIONS, Extension, Form, Symbols, applicable_extensions,
                                 apply_extensions, register, sets_modifier as _sets)
from .layout import face_room_m

__all__ = ["Extension", "Form", "EXTENSIONS", "register", "apply_extensions", "applicable_extensions", "CORE_MODELS",
           "contact_profile_factors", "CONTACT_EDGE_WIDTH"]

# ============================================================ material and interface
register(Extension(
    name="core_shear",
    mechanism="the laminated stack's transverse shear stiffness is far below its bending stiffness "
    "(the orthotropic core of Garvey et al.): the core beam's kappa G A is scaled by a factor",
    applies_to=("unbranched", "branched"),
    parameters=lambda rotor: (ParameterSpec("core_shear_factor", "1", 1.0, 1e-4, 1.0, log_scale=True,
                                        description="core shear stiffness / isotropic value"),),
    modifies=_sets("core_shear_factor"),
    probe=lambda rotor: (0.1,),
))


def _rotational_layer(asm: ModelAssembly, syms: Symbols) -> list[Any]:
    total_length = sum(pair.length_m for pair in asm.layer_pairs)  # the core's length, moved or not
    k_r = syms[0] / total_length
    return [RotationalLayer(p.shaft_nodes, p.core_nodes, p.length_m, k_r, asm.options.layer_form) for p in asm.layer_pairs]


register(Extension(
    name="interface_rotation",
    mechanism="the core-shaft interface also resists relative rotation of the sections: a rotational "
    "layer of total stiffness Kr spread along the stack",
    applies_to=("branched",),
    parameters=lambda rotor: (ParameterSpec("Kr", "N m/rad", 1e-2, 1e-2, 1e16, log_scale=True,
                                        description="total rotational link stiffness (1e-2: negligible)"),),
    elements=_rotational_layer,
    probe=lambda rotor: (1e7,),
))

register(Extension(
    name="core_mass",
    mechanism="the core's true mass differs from the nominal one (bars, slot fill, ventilation channels)",
    applies_to=CORE_MODELS,
    parameters=lambda rotor: (ParameterSpec("core_mass_factor", "1", 1.0, 0.6, 1.4, description="core mass / nominal"),),
    modifies=_sets("core_mass_factor"),
    probe=lambda rotor: (1.1,),
))

register(Extension(
    name="shaft_modulus",
    mechanism="the shaft's Young's (and shear) modulus differs from the nominal one",
    applies_to=CORE_MODELS,
    parameters=lambda rotor: (ParameterSpec("shaft_modulus_factor", "1", 1.0, 0.7, 1.3, description="shaft E / nominal"),),
    modifies=_sets("shaft_modulus_factor"),
    probe=lambda rotor: (1.05,),
))


# ================================================================== contact profile
#: Width of the smoothed edges of a lost-contact zone, as a fraction of the stack length.
CONTACT_EDGE_WIDTH = 0.02
_LOST_MAX = 0.8  # at most 80 % of the stack loses contact (the rest carries Kc)


def _softplus(z: Any) -> Any:
    """log(1 + e^z), written to stay finite for large |z| (floats or CasADi)."""
    return ca.fmax(z, 0.0) + ca.log1p(ca.exp(-ca.fabs(z)))


def _lost_average(s0: float, s1: float, lost_fraction: Any, centre: Any) -> Any:
    """Element average over [s0, s1] of the smoothed indicator of the lost zone, periodic in s.

    The zone is ``[centre - lost/2, centre + lost/2]`` on the stack wrapped into a circle
    (period 1), so a zone centred at an end plate loses contact at both ends. Its edges
    are logistic steps of width :data:`CONTACT_EDGE_WIDTH`, integrated exactly
    (the integral of a logistic is a softplus).
    """
    w = CONTACT_EDGE_WIDTH
    a, b = centre - 0.5 * lost_fraction, centre + 0.5 * lost_fraction
    total = 0.0
    for k in (-2.0, -1.0, 0.0, 1.0, 2.0):
        total = total + (_softplus((s1 - a + k) / w) - _softplus((s0 - a + k) / w)
                         - _softplus((s1 - b + k) / w) + _softplus((s0 - b + k) / w))
    return w * total / (s1 - s0)


def contact_profile_factors(s_left: Sequence[float], s_right: Sequence[float], *, a: Any, lost_fraction: Any,
                            centre: Any) -> list[Any]:
    """Link-stiffness factor of each layer element ``[s_left[i], s_right[i]]`` (stack fraction).

    ``(1 + a (3 xi^2 - 1))`` averaged over the element (xi = 2 s - 1), times the share of
    the element still in contact (1 - the lost zone's smoothed indicator), normalised so
    that the factors' length-weighted mean is exactly 1: ``Kc`` stays the total link
    stiffness, a lost zone moving its share onto the contact that remains.
    """
    raw, widths = [], []
    for s0, s1 in zip(s_left, s_right):
        x0, x1 = 2.0 * s0 - 1.0, 2.0 * s1 - 1.0
        parabola = 1.0 + a * (x0 * x0 + x0 * x1 + x1 * x1 - 1.0)  # exact mean of 1 + a (3 xi^2 - 1)
        raw.append(parabola * (1.0 - _lost_average(s0, s1, lost_fraction, centre)))
        widths.append(s1 - s0)
    mean = sum(r * w for r, w in zip(raw, widths)) / sum(widths)
    return [r / mean for r in raw]


def _contact_parameters(rotor: Rotor) -> tuple[ParameterSpec, ...]:
    return (
        ParameterSpec("contact_profile_a", "1", 0.0, -0.45, 0.95,
                  description="smooth profile amplitude, k ~ 1 + a (3 xi^2 - 1) (0: uniform)"),
        ParameterSpec("contact_lost_fraction", "1", 0.0, 0.0, _LOST_MAX,
                  description="length of the stack without contact / stack length"),
        ParameterSpec("contact_lost_centre", "1", 0.5, -0.25, 1.25,
                  description="centre of the lost zone in stack fraction, periodic: 0.5 loose middle, "
                  "0 or 1 loose ends, lost/2 left end loose, 1 - lost/2 right end loose"),
    )


def _contact_forms(rotor: Rotor) -> dict[str, Form]:
    a, lost, centre = "contact_profile_a", "contact_lost_fraction", "contact_lost_centre"
    start = 0.3
    return {
        "smooth": Form(free=(a,), fixed={lost: 0.0, centre: 0.5}, start={a: 0.5}),
        "loose_middle": Form(free=(lost,), fixed={a: 0.0, centre: 0.5}, start={lost: start}),
        "loose_ends": Form(free=(lost,), fixed={a: 0.0, centre: 0.0}, start={lost: start}),
        "lost_zone": Form(free=(lost, centre), fixed={a: 0.0}, start={lost: start, centre: 0.5 * start}),
        "full": Form(free=(a, lost, centre), start={a: 0.0, lost: start, centre: 0.5}),
    }


register(Extension(
    name="contact_profile",
    mechanism="the core-shaft coupling is not uniform along the stack: a smooth profile "
    "k(x) ~ 1 + a (3 xi^2 - 1) times contact lost over a zone of unknown length and place "
    "(loose middle, loose ends, one end loose), Kc kept the total link stiffness",
    applies_to=("branched",),
    parameters=_contact_parameters,
    modifies=lambda rotor, syms: {"layer_profile": lambda s0, s1: contact_profile_factors(
        s0, s1, a=syms[0], lost_fraction=syms[1], centre=syms[2])},
    probe=lambda rotor: (0.5, 0.0, 0.5),
    forms=_contact_forms,
))


# ======================================================================= end masses
#: Largest overhang of an end body's centre of gravity beyond the shaft end, as a fraction of the
#: shaft length.
END_MASS_OVERHANG_MAX = 0.15


def _end_mass_parameters(side: str) -> Callable[[Rotor], tuple[ParameterSpec, ...]]:
    def parameters(rotor: Rotor) -> tuple[ParameterSpec, ...]:
        m_max = 0.2 * rotor.total_mass_kg
        d_ref = rotor.core.outer_diameter_m if rotor.core is not None else max(s.outer_diameter_m for s in rotor.segments)
        l_ref = 0.2 * rotor.shaft_length_m
        return (
            ParameterSpec(f"end_mass_{side}_kg", "kg", 0.0, 0.0, m_max, description=f"rigid mass at the {side} shaft end"),
            ParameterSpec(f"end_mass_{side}_inertia_kg_m2", "kg m^2", 0.0, 0.0, m_max * (d_ref**2 / 16.0 + l_ref**2 / 3.0),
                      description="its diametral inertia about its own centre of gravity"),
            ParameterSpec(f"end_mass_{side}_overhang_m", "m", 0.0, 0.0, END_MASS_OVERHANG_MAX * rotor.shaft_length_m,
                      description="how far its centre of gravity lies beyond the shaft end"),
        )

    return parameters


def _end_mass_elements(side: str) -> Callable[[ModelAssembly, Symbols], list[Any]]:
    def elements(asm: ModelAssembly, syms: Symbols) -> list[Any]:
        mass, inertia, overhang = syms
        node = 0 if side == "left" else asm.mesh.n_nodes - 1
        offset = -overhang if side == "left" else overhang  # outward
        return [RigidDisc(node=node, mass_kg=mass, diametral_inertia_kg_m2=inertia, offset_m=offset)]

    return elements


def _end_mass_probe(side: str) -> Callable[[Rotor], tuple[float, ...]]:
    def probe(rotor: Rotor) -> tuple[float, ...]:
        m = 0.03 * rotor.total_mass_kg
        d_end = rotor.segments[0 if side == "left" else -1].outer_diameter_m
        # a disc twice the shaft end's diameter, overhung by its radius
        return (m, m * (2.0 * d_end) ** 2 / 16.0, d_end)

    return probe


def _end_mass_forms(rotor: Rotor, side: str) -> dict[str, Form]:
    """The body on the end node (a point mass, or with its inertia), or overhung: its centre of
    gravity ``e`` beyond the end, its own inertia by the stated rule ``I = 0`` (``overhung_point``:
    a body small against ``e``; ``m e^2`` then carries the inertia about the end) or free
    (``overhung_body``, four parameters with Kc: for data with shapes)."""
    m, i, e = (f"end_mass_{side}_kg", f"end_mass_{side}_inertia_kg_m2", f"end_mass_{side}_overhang_m")
    return {
        "point_mass": Form(free=(m,), fixed={i: 0.0, e: 0.0}),
        "rigid_body": Form(free=(m, i), fixed={e: 0.0}),
        "overhung_point": Form(free=(m, e), fixed={i: 0.0}),
        "overhung_body": Form(free=(m, i, e)),
    }


for _side in ("left", "right"):
    register(Extension(
        name=f"end_mass_{_side}",
        mechanism=f"an unmodelled rigid body at the {_side} shaft end (a coupling half, a fan, a sensor wheel): "
        "its mass, its diametral inertia and the overhang of its centre of gravity beyond the end",
        applies_to=CORE_MODELS,
        parameters=_end_mass_parameters(_side),
        elements=_end_mass_elements(_side),
        probe=_end_mass_probe(_side),
        forms=lambda rotor, side=_side: _end_mass_forms(rotor, side),
    ))


# ========================================================================= geometry
def _side_segments(rotor: Rotor, side: str) -> list:
    edges = rotor.segment_edges_m
    core = rotor.core
    if side == "left":
        return [s for i, s in enumerate(rotor.segments) if edges[i] < core.start_m]
    return [s for i, s in enumerate(rotor.segments) if edges[i + 1] > core.end_m]


def _diameter_parameters(side: str) -> Callable[[Rotor], tuple[ParameterSpec, ...]]:
    def parameters(rotor: Rotor) -> tuple[ParameterSpec, ...]:
        ratio = max((s.inner_diameter_m / s.outer_diameter_m for s in _side_segments(rotor, side)), default=0.0)
        lower = max(0.85, 1.02 * ratio)
        return (ParameterSpec(f"shaft_diameter_factor_{side}", "1", 1.0, lower, 1.15,
                          description=f"outer diameter of the shaft {side} of the core / drawing"),)

    return parameters


for _side in ("left", "right"):
    register(Extension(
        name=f"shaft_diameter_{_side}",
        mechanism=f"the shaft's outer diameter {_side} of the core differs from the drawing or reconstruction: "
        "every shaft element there scaled (bending and shear stiffness, mass and rotary inertia with the section)",
        applies_to=CORE_MODELS,
        parameters=_diameter_parameters(_side),
        modifies=_sets(f"shaft_diameter_factor_{_side}"),
        probe=lambda rotor: (1.02,),
        unavailable=lambda rotor, side=_side: None if _side_segments(rotor, side) else f"no shaft {side} of the core",
    ))


def _room_m(rotor: Rotor) -> float:
    """How far either face of the core may move: half the gap to the nearest fixed anchor, m."""
    return 0.5 * min(face_room_m(rotor))


def _no_room(rotor: Rotor) -> str | None:
    return None if _room_m(rotor) > 0 else "the core reaches a shaft end, a disc or a shaft step, so its faces cannot move"


def _require_room(rotor: Rotor) -> float:
    reason = _no_room(rotor)
    if reason is not None:
        raise ModelError(f"rotor {rotor.name!r}: {reason}")
    return _room_m(rotor)


def _offset_parameters(rotor: Rotor) -> tuple[ParameterSpec, ...]:
    b = min(_require_room(rotor), 0.25 * rotor.core.length_m)
    return (ParameterSpec("core_offset_m", "m", 0.0, -b, b, description="axial shift of the core and its seat (+: to the right)"),)


#: The largest relative change of the core's length the candidate allows (room permitting): a
#: reconstruction without a drawing can be this far off.
CORE_LENGTH_MAX_CHANGE = 0.35


def _length_parameters(rotor: Rotor) -> tuple[ParameterSpec, ...]:
    c = min(CORE_LENGTH_MAX_CHANGE, 2.0 * _require_room(rotor) / rotor.core.length_m)
    return (ParameterSpec("core_length_factor", "1", 1.0, 1.0 - c, 1.0 + c,
                      description="core length / drawing, faces moving symmetrically, mass kept"),)


register(Extension(
    name="core_position",
    mechanism="the core (with its rings and the shaft steps at its faces) sits elsewhere along the shaft than "
    "drawn: the mesh follows, the nodes between each face and the nearest fixed anchor moving linearly",
    applies_to=CORE_MODELS,
    parameters=_offset_parameters,
    modifies=_sets("core_offset_m"),
    probe=lambda rotor: (0.5 * _offset_parameters(rotor)[0].upper,),
    unavailable=_no_room,
))

register(Extension(
    name="core_length",
    mechanism="the core is longer or shorter than drawn (its faces and seat steps moving symmetrically about "
    "its centre, its mass kept, spread over the new length)",
    applies_to=CORE_MODELS,
    parameters=_length_parameters,
    modifies=_sets("core_length_factor"),
    probe=lambda rotor: (1.0 + 0.5 * (_length_parameters(rotor)[0].upper - 1.0),),
    unavailable=_no_room,
))

register(Extension(
    name="ring_mass",
    mechanism="the shorting rings' mass differs from the nominal one (both rings by the same factor, "
    "their diametral inertia with it)",
    applies_to=CORE_MODELS,
    parameters=lambda rotor: (ParameterSpec("ring_mass_factor", "1", 1.0, 0.3, 2.5, description="both rings' mass / nominal"),),
    modifies=_sets("ring_mass_factor"),
    probe=lambda rotor: (1.3,),
    unavailable=lambda rotor: None if rotor.rings else "the rotor has no shorting rings",
))
