"""A :class:`~rotor_id.geometry.Rotor` under one of the core models, as a :class:`ReferenceRotor`.

What every core model shares is built here: the shaft spans (the segments' annuli, shaft
material, shear coefficient per ``shear_formula``, ``shaft_shear=False``: Euler-Bernoulli; rotary
inertia ``rho I``, ``rotary_inertia=False``: none), cut at every segment edge and at the core's
faces; the discs, rigid bodies on the shaft; the rings, rigid bodies at their end plate with
their CG at their offset; the parameter's default (the model's
:class:`~rotor_id.core_models.CoreModel` record). What differs between the models, the spans
under the core and which beam holds the rings, is each model's :class:`~.core_spans.ReferenceCore`,
registered in :mod:`.core_spans` (the bundled ones in :mod:`.cores`), in the reference's own terms:
the physics of the finite-element builders of :mod:`rotor_id.models`, re-stated without
importing them.
"""

from __future__ import annotations

from ..core_models import core_model
from ..errors import InputError, ModelError
from ..geometry import Rotor
from .core_spans import REFERENCE_CORES, CoreSpans, ReferenceCore, ReferenceOptions, reference_core, shaft_beam
from .cores import pt_upper_bound
from .description import ReferenceRotor, RigidBody, Span

__all__ = ["from_rotor", "REFERENCE_MODELS", "pt_upper_bound"]

#: The core models whose physics the reference builds in its own terms, by name (read-only and
#: live: :func:`~.core_spans.register_reference_core` adds one); their parameters' names and
#: defaults are the registered records' (:mod:`rotor_id.core_models`).
REFERENCE_MODELS = REFERENCE_CORES


def from_rotor(
    rotor: Rotor,
    model: str,
    value: float | None = None,
    *,
    shear_formula: str = "hutchinson",
    core_section: str = "full",
    equivalent_formula: str = "eq1",
    shaft_shear: bool = True,
    core_shear: bool = True,
    rotary_inertia: bool = True,
    interface_rotation_n_m_rad: float = 0.0,
) -> ReferenceRotor:
    """``rotor`` under core model ``model`` with its parameter ``value`` (pt, E_core in Pa, Kc in N/m).

    ``value=None`` takes the model's default (its :class:`~rotor_id.core_models.CoreModel` record: the paper's Table 5 average).
    ``interface_rotation_n_m_rad`` (branched only) is the total rotational link
    stiffness ``Kr``, spread as ``Kr / L_CH`` per metre (the ``interface_rotation``
    extension's physics). The keyword options mean what :class:`~rotor_id.models.ModelOptions`' do.
    """
    options = ReferenceOptions(shear_formula=shear_formula, core_section=core_section, equivalent_formula=equivalent_formula,
                               shaft_shear=shaft_shear, core_shear=core_shear, rotary_inertia=rotary_inertia,
                               interface_rotation_n_m_rad=interface_rotation_n_m_rad)
    physics = reference_core(model)
    value = _checked_value(rotor, physics, value, options)
    core = rotor.core if physics.build is not None else None
    spans_of: CoreSpans | None = physics.build(rotor, value, options) if core is not None else None
    spans = []
    for a, b in _span_edges(rotor, core):
        seg = rotor.segment_at(0.5 * (a + b))
        shaft = shaft_beam(rotor, seg.outer_diameter_m, seg.inner_diameter_m, options)
        inside = core is not None and core.start_m < 0.5 * (a + b) < core.end_m
        spans.append(spans_of.span_under_core(a, b, seg, shaft) if inside else Span(a, b, shaft=shaft))
    region = (core.start_m, core.end_m) if core is not None else None
    return ReferenceRotor(name=rotor.name, spans=tuple(spans), bodies=_bodies(rotor, spans_of), core_region_m=region)


def _checked_value(rotor: Rotor, physics: ReferenceCore, value: float | None, options: ReferenceOptions) -> float | None:
    """The model's parameter value (its default when ``None``; ``None`` for a model without one), checked
    for what every model shares (the model's own bounds are its builder's)."""
    model, record = physics.name, core_model(physics.name)
    if physics.build is not None and rotor.core is None:
        raise InputError(f"the {model!r} model needs a [core] table", file=rotor.source, field="core")
    if record.parameter is not None:
        if value is None:
            value = record.default
            if physics.rotor_default is not None:
                value = physics.rotor_default(rotor, value, options)
        value = float(value)
    elif value is not None:
        raise ModelError(f"the {model!r} model has no parameter, got value={value!r}")
    if options.interface_rotation_n_m_rad and not physics.takes_interface_rotation:
        raise ModelError("an interface rotation link needs the branched model")
    return value


def _bodies(rotor: Rotor, spans_of: CoreSpans | None) -> tuple[RigidBody, ...]:
    """The discs on the shaft; with a core, the rings at their end plates, held by ``spans_of.ring_holder``."""
    out = [RigidBody("shaft", d.position_m, d.mass_kg, d.diametral_inertia_kg_m2) for d in rotor.discs]
    if spans_of is not None:
        for ring in rotor.rings:
            plate = rotor.ring_plate_m(ring)
            out.append(RigidBody(spans_of.ring_holder, plate, ring.mass_kg, rotor.ring_diametral_inertia_kg_m2(ring),
                                 rotor.ring_cg_m(ring) - plate))
    return tuple(out)


def _span_edges(rotor: Rotor, core) -> list[tuple[float, float]]:
    """The spans' ``(start, end)``, m: cut at every segment edge and at the core's faces (``core`` not None)."""
    cuts = set(float(x) for x in rotor.segment_edges_m)
    if core is not None:
        cuts |= {core.start_m, core.end_m}
    xs = sorted(cuts)
    return [(a, b) for a, b in zip(xs[:-1], xs[1:]) if b - a > 1e-12]
