"""Hidden effects expressed in the reference's own terms: small pure functions on a :class:`ReferenceRotor`.

Each returns a new description; none goes through the FE code or an FE
extension's modifier, so a synthetic truth built with them shares no code with
any fitted model. Geometry changes (a shaft diameter, the core's position or
length, a ring's mass) are made on the :class:`~rotor_id.geometry.Rotor` and
passed through :func:`~rotor_id.reference.from_rotor` instead.

>>> import math
>>> from rotor_id.reference import Beam, Span, ReferenceRotor
>>> bar = ReferenceRotor("bar", (Span(0.0, 1.0, shaft=Beam(1e5, math.inf, 10.0)),))
>>> flawed = with_shaft_flaw(bar, x_start_m=0.4, x_end_m=0.45, stiffness_factor=0.5)
>>> [(s.x_start_m, s.x_end_m, s.shaft.bending_stiffness_n_m2) for s in flawed.spans]
[(0.0, 0.4, 100000.0), (0.4, 0.45, 50000.0), (0.45, 1.0, 100000.0)]
"""

from __future__ import annotations

from dataclasses import replace
from typing import Callable, Literal

from ..errors import ModelError
from .description import POSITION_TOLERANCE_M, Beam, ReferenceRotor, RigidBody, Span

__all__ = [
    "split_spans",
    "map_spans",
    "with_end_body",
    "with_layer_factor",
    "with_core_beam",
    "with_shaft_modulus",
    "with_shaft_flaw",
    "with_sleeve",
    "scaled_beam",
]


def split_spans(rotor: ReferenceRotor, positions_m) -> ReferenceRotor:
    """The same rotor with spans cut at ``positions_m`` (nothing else changes)."""
    spans = []
    for s in rotor.spans:
        cuts = sorted({s.x_start_m, s.x_end_m, *(float(x) for x in positions_m
                                                 if s.x_start_m + POSITION_TOLERANCE_M < x < s.x_end_m - POSITION_TOLERANCE_M)})
        spans += [replace(s, x_start_m=a, x_end_m=b) for a, b in zip(cuts[:-1], cuts[1:])]
    return replace(rotor, spans=tuple(spans))


def map_spans(rotor: ReferenceRotor, x_start_m: float, x_end_m: float, change: Callable[[Span], Span]) -> ReferenceRotor:
    """Apply ``change`` to the spans within ``[x_start_m, x_end_m]`` (cut there first)."""
    if not x_end_m > x_start_m:
        raise ModelError(f"interval [{x_start_m!r}, {x_end_m!r}] m is empty")
    cut = split_spans(rotor, (x_start_m, x_end_m))
    mid = lambda s: 0.5 * (s.x_start_m + s.x_end_m)  # noqa: E731
    return replace(cut, spans=tuple(change(s) if x_start_m < mid(s) < x_end_m else s for s in cut.spans))


def scaled_beam(beam: Beam, *, bending: float = 1.0, shear: float = 1.0, mass: float = 1.0) -> Beam:
    """``beam`` with EI, kappa G A and (rho A, rho I) scaled by the factors."""
    return Beam(beam.bending_stiffness_n_m2 * bending, beam.shear_stiffness_n * shear,
                beam.mass_per_length_kg_m * mass, beam.rotary_inertia_per_length_kg_m * mass)


def with_end_body(rotor: ReferenceRotor, *, side: Literal["left", "right"], mass_kg: float,
                  diametral_inertia_kg_m2: float = 0.0, overhang_m: float = 0.0) -> ReferenceRotor:
    """A rigid body (coupling half, fan) at a shaft end, its CG ``overhang_m`` beyond the end."""
    if side not in ("left", "right"):
        raise ModelError(f"side must be 'left' or 'right', got {side!r}")
    x, offset = (rotor.x_start_m, -overhang_m) if side == "left" else (rotor.x_end_m, overhang_m)
    body = RigidBody("shaft", x, mass_kg, diametral_inertia_kg_m2, offset)
    return replace(rotor, bodies=rotor.bodies + (body,))


def with_layer_factor(rotor: ReferenceRotor, x_start_m: float, x_end_m: float, factor: float,
                      rotation_factor: float | None = None) -> ReferenceRotor:
    """The core-shaft layer stiffness times ``factor`` over ``[x_start_m, x_end_m]`` (0: contact lost there)."""
    rf = factor if rotation_factor is None else rotation_factor

    def change(s: Span) -> Span:
        if s.core is None:
            return s
        return replace(s, layer_n_m2=s.layer_n_m2 * factor, layer_rot_n=s.layer_rot_n * rf)

    return map_spans(rotor, x_start_m, x_end_m, change)


def with_core_beam(rotor: ReferenceRotor, *, bending: float = 1.0, shear: float = 1.0, mass: float = 1.0) -> ReferenceRotor:
    """Every core beam's EI, kappa G A and mass (with its rotary inertia) scaled (the core modulus, shear, mass)."""
    if not any(s.core is not None for s in rotor.spans):
        raise ModelError(f"reference rotor {rotor.name!r} has no core beam (build it with the branched model)")
    spans = tuple(s if s.core is None else replace(s, core=scaled_beam(s.core, bending=bending, shear=shear, mass=mass))
                  for s in rotor.spans)
    return replace(rotor, spans=spans)


def with_shaft_modulus(rotor: ReferenceRotor, factor: float) -> ReferenceRotor:
    """The shaft's E and G times ``factor`` everywhere (EI and kappa G A scale, mass unchanged)."""
    spans = tuple(replace(s, shaft=scaled_beam(s.shaft, bending=factor, shear=factor)) for s in rotor.spans)
    return replace(rotor, spans=spans)


def with_shaft_flaw(rotor: ReferenceRotor, *, x_start_m: float, x_end_m: float, stiffness_factor: float) -> ReferenceRotor:
    """A local flaw (crack, groove): the shaft's EI and kappa G A times ``stiffness_factor`` over a short interval."""
    return map_spans(rotor, x_start_m, x_end_m,
                     lambda s: replace(s, shaft=scaled_beam(s.shaft, bending=stiffness_factor, shear=stiffness_factor)))


def with_sleeve(rotor: ReferenceRotor, *, x_start_m: float, x_end_m: float, sleeve: Beam) -> ReferenceRotor:
    """A sleeve shrunk on the shaft (a bearing seat): its section properties add to the shaft's there."""
    return map_spans(rotor, x_start_m, x_end_m, lambda s: replace(s, shaft=s.shaft.plus(sleeve)))
