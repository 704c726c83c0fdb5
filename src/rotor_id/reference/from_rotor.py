"""A :class:`~rotor_id.geometry.Rotor` under one of the core models, as a :class:`ReferenceRotor`.

The physics is that of the finite-element builders in :mod:`rotor_id.models`
(so that each converges to it), re-stated here in continuum terms without
importing them:

* shaft spans: the segments' annuli, shaft material, shear coefficient per
  ``shear_formula`` (``shaft_shear=False``: Euler-Bernoulli), rotary inertia
  ``rho I`` (``rotary_inertia=False``: none);
* ``equivalent`` (eq1 ``d (1 + pt)``, eq2 ``d + (phi_CH - d) pt``) and ``api684``
  (``sqrt(d^2 + 4 M_CH / (pi rho L_CH))``): the shaft thickened under the core,
  plus the core's remaining mass and diametral inertia per length spread
  uniformly (the continuum limit of the FE's node lumps);
* ``unbranched``: a hollow core beam (modulus ``E_core``, the shaft's Poisson
  ratio, section per ``core_section``) sharing the shaft's deflection and
  rotation, so its properties add to the shaft's;
* ``branched``: the core as a second beam (shaft E and nu) on a translational
  layer ``Kc / L_CH`` per metre, optionally a rotational one ``Kr / L_CH``;
* core mass ``M_CH / L_CH`` per metre and rotary inertia ``M_CH/L_CH (D^2 + d^2)/16``
  (mass uniform over the full annulus, whatever ``core_section``);
* rings: rigid bodies at their end plate, CG at their offset, held by the core
  beam (branched) or the shaft; discs: rigid bodies on the shaft.
"""

from __future__ import annotations

import math
from typing import Callable

from ..core_models import core_model
from ..errors import InputError, ModelError
from ..geometry import Rotor, annulus_area_m2, annulus_second_moment_m4
from .description import Beam, ReferenceRotor, RigidBody, Span
from .sections import shear_coefficient

__all__ = ["from_rotor", "REFERENCE_MODELS", "pt_upper_bound"]

#: The core models whose physics the reference builds in its own terms (:func:`_under_core`); their
#: parameters' names and defaults are the registered records' (:mod:`rotor_id.core_models`).
REFERENCE_MODELS = ("shaft", "equivalent", "api684", "unbranched", "branched")


def _shaft_beam(rotor: Rotor, outer_m: float, inner_m: float, *, shear_formula: str, shear: bool, rotary: bool) -> Beam:
    mat = rotor.material
    area, inertia = annulus_area_m2(outer_m, inner_m), annulus_second_moment_m4(outer_m, inner_m)
    kga = shear_coefficient(outer_m, inner_m, mat.poisson_ratio, shear_formula) * mat.shear_modulus_pa * area if shear else math.inf
    return Beam(mat.youngs_modulus_pa * inertia, kga, mat.density_kg_m3 * area, mat.density_kg_m3 * inertia if rotary else 0.0)


def _core_beam(rotor: Rotor, youngs_modulus_pa: float, *, core_section: str, shear_formula: str, shear: bool, rotary: bool) -> Beam:
    core, bore, nu = rotor.core, rotor.core_bore_m, rotor.material.poisson_ratio
    if core_section == "yoke":
        if core.yoke_diameter_m is None:
            raise InputError("core_section='yoke' needs the core's yoke diameter", file=rotor.source, field="core.yoke_diameter_m")
        outer = core.yoke_diameter_m
    elif core_section == "full":
        outer = core.outer_diameter_m
    else:
        raise ModelError(f"core_section must be 'full' or 'yoke', got {core_section!r}")
    area, inertia = annulus_area_m2(outer, bore), annulus_second_moment_m4(outer, bore)
    g = youngs_modulus_pa / (2.0 * (1.0 + nu))
    kga = shear_coefficient(outer, bore, nu, shear_formula) * g * area if shear else math.inf
    mu = core.mass_kg / core.length_m
    j = mu * (core.outer_diameter_m**2 + bore**2) / 16.0 if rotary else 0.0
    return Beam(youngs_modulus_pa * inertia, kga, mu, j)


def _under_core_diameters(rotor: Rotor) -> list[float]:
    core, edges = rotor.core, rotor.segment_edges_m
    return sorted({s.outer_diameter_m for i, s in enumerate(rotor.segments) if edges[i] < core.end_m and edges[i + 1] > core.start_m})


def _api_increment_m2(rotor: Rotor) -> float:
    """d_api^2 - d^2: the thickening that weighs exactly M_CH, m^2."""
    core = rotor.core
    return 4.0 * core.mass_kg / (math.pi * rotor.material.density_kg_m3 * core.length_m)


def pt_upper_bound(rotor: Rotor, formula: str = "eq1") -> float:
    """Largest ``pt`` (at most 1) whose thickening weighs no more than the core (re-derived, dimensionless)."""
    c = _api_increment_m2(rotor)
    limits = [1.0]
    for d in _under_core_diameters(rotor):
        d_api = math.sqrt(d * d + c)
        limits.append(d_api / d - 1.0 if formula == "eq1" else (d_api - d) / (rotor.core.outer_diameter_m - d))
    return min(limits)


def _thickening(rotor: Rotor, model: str, value: float, formula: str) -> Callable[[float], float]:
    if model == "api684":
        c = _api_increment_m2(rotor)
        if any(math.sqrt(c + d * d) > rotor.core.outer_diameter_m for d in _under_core_diameters(rotor)):
            raise ModelError(f"rotor {rotor.name!r}: the API 684 diameter exceeds the core's outer diameter")
        return lambda d: math.sqrt(c + d * d)
    upper = pt_upper_bound(rotor, formula)
    if not 0.0 <= value <= upper * (1.0 + 1e-12):
        raise ModelError(f"pt = {value!r} outside [0, {upper!r}] for rotor {rotor.name!r} ({formula})")
    if formula == "eq1":
        return lambda d: d * (1.0 + value)
    if formula == "eq2":
        return lambda d: d + (rotor.core.outer_diameter_m - d) * value
    raise ModelError(f"equivalent_formula must be 'eq1' or 'eq2', got {formula!r}")


def _equivalent_beam(rotor: Rotor, seg_outer: float, seg_inner: float, d_eq: float, *, rotary: bool, **kw) -> Beam:
    """Thickened shaft plus the core's remaining mass and inertia, spread uniformly (FE: lumped on the nodes)."""
    rho, core = rotor.material.density_kg_m3, rotor.core
    thick = _shaft_beam(rotor, d_eq, seg_inner, rotary=rotary, **kw)
    mu_core = core.mass_kg / core.length_m
    mu_rem = mu_core - rho * math.pi / 4.0 * (d_eq**2 - seg_outer**2)
    j_rem = 0.0
    if rotary:
        j_rem = mu_core * (core.outer_diameter_m**2 + rotor.core_bore_m**2) / 16.0 - rho * math.pi / 64.0 * (d_eq**4 - seg_outer**4)
    return Beam(thick.bending_stiffness_n_m2, thick.shear_stiffness_n,
                thick.mass_per_length_kg_m + mu_rem, thick.rotary_inertia_per_length_kg_m + j_rem)


def _bodies(rotor: Rotor, model: str) -> tuple[RigidBody, ...]:
    out = [RigidBody("shaft", d.position_m, d.mass_kg, d.diametral_inertia_kg_m2) for d in rotor.discs]
    if model != "shaft":
        holder = "core" if model == "branched" else "shaft"
        for ring in rotor.rings:
            plate = rotor.ring_plate_m(ring)
            out.append(RigidBody(holder, plate, ring.mass_kg, rotor.ring_diametral_inertia_kg_m2(ring), rotor.ring_cg_m(ring) - plate))
    return tuple(out)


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
    value = _checked_value(rotor, model, value, equivalent_formula=equivalent_formula,
                           interface_rotation_n_m_rad=interface_rotation_n_m_rad)
    kw = dict(shear_formula=shear_formula, shear=shaft_shear, rotary=rotary_inertia)
    core = rotor.core if model != "shaft" else None
    under_core = None
    if core is not None:
        core_kw = dict(core_section=core_section, shear_formula=shear_formula, shear=core_shear, rotary=rotary_inertia)
        under_core = _under_core(rotor, model, value, equivalent_formula=equivalent_formula,
                                 interface_rotation_n_m_rad=interface_rotation_n_m_rad, shaft_kw=kw, core_kw=core_kw)
    spans = []
    for a, b in _span_edges(rotor, core):
        seg = rotor.segment_at(0.5 * (a + b))
        shaft = _shaft_beam(rotor, seg.outer_diameter_m, seg.inner_diameter_m, **kw)
        inside = core is not None and core.start_m < 0.5 * (a + b) < core.end_m
        spans.append(under_core(a, b, seg, shaft) if inside else Span(a, b, shaft=shaft))
    region = (core.start_m, core.end_m) if core is not None else None
    return ReferenceRotor(name=rotor.name, spans=tuple(spans), bodies=_bodies(rotor, model), core_region_m=region)


def _checked_value(rotor: Rotor, model: str, value: float | None, *, equivalent_formula: str,
                   interface_rotation_n_m_rad: float) -> float | None:
    """The model's parameter value (its default when ``None``; ``None`` for a model without one), checked."""
    if model not in REFERENCE_MODELS:
        raise ModelError(f"unknown model {model!r}; expected one of {', '.join(REFERENCE_MODELS)}")
    if model != "shaft" and rotor.core is None:
        raise InputError(f"the {model!r} model needs a [core] table", file=rotor.source, field="core")
    if core_model(model).parameter is not None:
        if value is None:
            value = core_model(model).default
            if model == "equivalent":  # as the FE model's default: capped at the bound
                value = min(value, pt_upper_bound(rotor, equivalent_formula))
        value = float(value)
    elif value is not None:
        raise ModelError(f"the {model!r} model has no parameter, got value={value!r}")
    if interface_rotation_n_m_rad and model != "branched":
        raise ModelError("an interface rotation link needs the branched model")
    return value


def _span_edges(rotor: Rotor, core) -> list[tuple[float, float]]:
    """The spans' ``(start, end)``, m: cut at every segment edge and at the core's faces (``core`` not None)."""
    cuts = set(float(x) for x in rotor.segment_edges_m)
    if core is not None:
        cuts |= {core.start_m, core.end_m}
    xs = sorted(cuts)
    return [(a, b) for a, b in zip(xs[:-1], xs[1:]) if b - a > 1e-12]


def _under_core(rotor: Rotor, model: str, value: float | None, *, equivalent_formula: str,
                interface_rotation_n_m_rad: float, shaft_kw: dict, core_kw: dict) -> Callable[..., Span]:
    """How ``model`` builds a span under the core: ``(start, end, segment, its shaft beam) -> Span``.

    The model's checks (the thickening's bound, the core section) run here, once.
    """
    core = rotor.core
    if model in ("equivalent", "api684"):
        thicken = _thickening(rotor, model, value, equivalent_formula)
        return lambda a, b, seg, shaft: Span(a, b, shaft=_equivalent_beam(
            rotor, seg.outer_diameter_m, seg.inner_diameter_m, thicken(seg.outer_diameter_m), **shaft_kw))
    if model == "unbranched":
        core_beam = _core_beam(rotor, value, **core_kw)
        return lambda a, b, seg, shaft: Span(a, b, shaft=shaft.plus(core_beam))
    core_beam = _core_beam(rotor, rotor.material.youngs_modulus_pa, **core_kw)
    return lambda a, b, seg, shaft: Span(a, b, shaft=shaft, core=core_beam, layer_n_m2=value / core.length_m,
                                         layer_rot_n=interface_rotation_n_m_rad / core.length_m)
