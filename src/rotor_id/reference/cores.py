"""The bundled core models in the reference's own terms, registered in :mod:`.core_spans`.

The physics is that of the finite-element builders in :mod:`rotor_id.models` (so that each
converges to it), re-stated here in continuum terms without importing them:

* ``shaft``: no core (and no rings), the bare shaft and its discs;
* ``equivalent`` (eq1 ``d (1 + pt)``, eq2 ``d + (phi_CH - d) pt``) and ``api684``
  (``sqrt(d^2 + 4 M_CH / (pi rho L_CH))``): the shaft thickened under the core, plus the core's
  remaining mass and diametral inertia per length spread uniformly (the continuum limit of the
  FE's node lumps);
* ``unbranched``: a hollow core beam (modulus ``E_core``, :func:`.core_spans.core_beam`) sharing
  the shaft's deflection and rotation, so its properties add to the shaft's;
* ``branched``: the core as a second beam (shaft E and nu) on a translational layer ``Kc / L_CH``
  per metre, optionally a rotational one ``Kr / L_CH``; the rings are held by the core beam.
"""

from __future__ import annotations

import math
from typing import Callable

from ..errors import ModelError
from ..geometry import Rotor
from .core_spans import CoreSpans, ReferenceCore, ReferenceOptions, core_beam, register_reference_core, shaft_beam
from .description import Beam, Span

__all__ = ["pt_upper_bound"]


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


def _equivalent_beam(rotor: Rotor, seg_outer: float, seg_inner: float, d_eq: float, options: ReferenceOptions) -> Beam:
    """Thickened shaft plus the core's remaining mass and inertia, spread uniformly (FE: lumped on the nodes)."""
    rho, core = rotor.material.density_kg_m3, rotor.core
    thick = shaft_beam(rotor, d_eq, seg_inner, options)
    mu_core = core.mass_kg / core.length_m
    mu_rem = mu_core - rho * math.pi / 4.0 * (d_eq**2 - seg_outer**2)
    j_rem = 0.0
    if options.rotary_inertia:
        j_rem = mu_core * (core.outer_diameter_m**2 + rotor.core_bore_m**2) / 16.0 - rho * math.pi / 64.0 * (d_eq**4 - seg_outer**4)
    return Beam(thick.bending_stiffness_n_m2, thick.shear_stiffness_n,
                thick.mass_per_length_kg_m + mu_rem, thick.rotary_inertia_per_length_kg_m + j_rem)


def _thickened(rotor: Rotor, thicken: Callable[[float], float], options: ReferenceOptions) -> CoreSpans:
    return CoreSpans(lambda a, b, seg, shaft: Span(a, b, shaft=_equivalent_beam(
        rotor, seg.outer_diameter_m, seg.inner_diameter_m, thicken(seg.outer_diameter_m), options)))


def _equivalent(rotor: Rotor, value: float | None, options: ReferenceOptions) -> CoreSpans:
    formula = options.equivalent_formula
    upper = pt_upper_bound(rotor, formula)
    if not 0.0 <= value <= upper * (1.0 + 1e-12):
        raise ModelError(f"pt = {value!r} outside [0, {upper!r}] for rotor {rotor.name!r} ({formula})")
    if formula == "eq1":
        return _thickened(rotor, lambda d: d * (1.0 + value), options)
    if formula == "eq2":
        return _thickened(rotor, lambda d: d + (rotor.core.outer_diameter_m - d) * value, options)
    raise ModelError(f"equivalent_formula must be 'eq1' or 'eq2', got {formula!r}")


def _api684(rotor: Rotor, value: float | None, options: ReferenceOptions) -> CoreSpans:
    c = _api_increment_m2(rotor)
    if any(math.sqrt(c + d * d) > rotor.core.outer_diameter_m for d in _under_core_diameters(rotor)):
        raise ModelError(f"rotor {rotor.name!r}: the API 684 diameter exceeds the core's outer diameter")
    return _thickened(rotor, lambda d: math.sqrt(c + d * d), options)


def _unbranched(rotor: Rotor, value: float | None, options: ReferenceOptions) -> CoreSpans:
    beam = core_beam(rotor, value, options)
    return CoreSpans(lambda a, b, seg, shaft: Span(a, b, shaft=shaft.plus(beam)))


def _branched(rotor: Rotor, value: float | None, options: ReferenceOptions) -> CoreSpans:
    beam = core_beam(rotor, rotor.material.youngs_modulus_pa, options)
    length = rotor.core.length_m
    return CoreSpans(lambda a, b, seg, shaft: Span(a, b, shaft=shaft, core=beam, layer_n_m2=value / length,
                                                   layer_rot_n=options.interface_rotation_n_m_rad / length),
                     ring_holder="core")


register_reference_core(ReferenceCore("shaft", None))
register_reference_core(ReferenceCore(
    "equivalent", _equivalent,  # as the FE model's default: capped at the bound
    rotor_default=lambda rotor, default, options: min(default, pt_upper_bound(rotor, options.equivalent_formula))))
register_reference_core(ReferenceCore("api684", _api684))
register_reference_core(ReferenceCore("unbranched", _unbranched))
register_reference_core(ReferenceCore("branched", _branched, takes_interface_rotation=True))
