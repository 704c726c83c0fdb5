"""A mesh-free description of a rotor in bending: uniform spans and rigid bodies.

Everything the exact solver needs, in its own terms (no finite elements):

* :class:`Beam`: the four section properties of a uniform Timoshenko beam.
* :class:`Span`: an axial interval ``[x_start_m, x_end_m]`` where the shaft (and,
  when present, a second *core* beam coupled to it by an elastic layer) is uniform.
  The layer stores ``1/2 int layer_n_m2 (w_core - w_shaft)^2 dx`` and, optionally,
  ``1/2 int layer_rot_n (psi_core - psi_shaft)^2 dx``.
* :class:`RigidBody`: a rigid body held by the shaft or the core at ``x_m``, its CG
  ``offset_m`` further along the axis, its diametral inertia about its own CG.
* :class:`ReferenceRotor`: spans (contiguous, left to right) plus bodies.

A beam superposed on the shaft and sharing its deflection and section rotation
(the unbranched core) is not a second beam here: its properties simply add to
the shaft's (see :func:`Beam.plus`).

>>> b = Beam(bending_stiffness_n_m2=1.0e5, shear_stiffness_n=math.inf, mass_per_length_kg_m=10.0)
>>> rotor = ReferenceRotor("bar", spans=(Span(0.0, 1.0, shaft=b),))
>>> rotor.length_m
1.0
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

from ..errors import ModelError

__all__ = ["Beam", "Span", "RigidBody", "ReferenceRotor", "BeamName"]

BeamName = Literal["shaft", "core"]
#: Positions closer than this are the same point, m.
POSITION_TOLERANCE_M = 1e-9


def _positive(value: float, name: str, allow_inf: bool = False) -> None:
    ok = isinstance(value, (int, float)) and value > 0 and (allow_inf or math.isfinite(value))
    if not ok:
        raise ModelError(f"{name} must be a positive {'number' if allow_inf else 'finite number'}, got {value!r}")


def _nonnegative(value: float, name: str) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0):
        raise ModelError(f"{name} must be a finite non-negative number, got {value!r}")


@dataclass(frozen=True)
class Beam:
    """Section properties of a uniform Timoshenko beam.

    ``shear_stiffness_n`` (kappa G A, N) may be ``math.inf``: no shear deformation
    (Euler-Bernoulli). ``rotary_inertia_per_length_kg_m`` (rho I, kg m) may be 0.
    """

    bending_stiffness_n_m2: float
    shear_stiffness_n: float
    mass_per_length_kg_m: float
    rotary_inertia_per_length_kg_m: float = 0.0

    def __post_init__(self) -> None:
        _positive(self.bending_stiffness_n_m2, "Beam.bending_stiffness_n_m2")
        _positive(self.shear_stiffness_n, "Beam.shear_stiffness_n", allow_inf=True)
        _positive(self.mass_per_length_kg_m, "Beam.mass_per_length_kg_m")
        _nonnegative(self.rotary_inertia_per_length_kg_m, "Beam.rotary_inertia_per_length_kg_m")

    def plus(self, other: "Beam") -> "Beam":
        """Two beams forced to share deflection and section rotation: every property adds."""
        return Beam(
            bending_stiffness_n_m2=self.bending_stiffness_n_m2 + other.bending_stiffness_n_m2,
            shear_stiffness_n=self.shear_stiffness_n + other.shear_stiffness_n,
            mass_per_length_kg_m=self.mass_per_length_kg_m + other.mass_per_length_kg_m,
            rotary_inertia_per_length_kg_m=self.rotary_inertia_per_length_kg_m + other.rotary_inertia_per_length_kg_m,
        )

    @property
    def shear_flexibility_per_n(self) -> float:
        """1 / (kappa G A), 1/N (0 without shear deformation)."""
        return 0.0 if math.isinf(self.shear_stiffness_n) else 1.0 / self.shear_stiffness_n


@dataclass(frozen=True)
class Span:
    """An interval where the shaft (and the core beam, if any) is uniform, m."""

    x_start_m: float
    x_end_m: float
    shaft: Beam
    core: Beam | None = None
    layer_n_m2: float = 0.0
    layer_rot_n: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.x_start_m) and math.isfinite(self.x_end_m) and self.x_end_m > self.x_start_m):
            raise ModelError(f"Span: x_end_m {self.x_end_m!r} must exceed x_start_m {self.x_start_m!r}")
        _nonnegative(self.layer_n_m2, "Span.layer_n_m2")
        _nonnegative(self.layer_rot_n, "Span.layer_rot_n")
        if self.core is None and (self.layer_n_m2 or self.layer_rot_n):
            raise ModelError("Span: a layer needs a core beam to link to")

    @property
    def length_m(self) -> float:
        return self.x_end_m - self.x_start_m


@dataclass(frozen=True)
class RigidBody:
    """A rigid body held at ``x_m`` by the shaft or the core; its CG sits at ``x_m + offset_m``."""

    beam: BeamName
    x_m: float
    mass_kg: float
    diametral_inertia_kg_m2: float = 0.0
    offset_m: float = 0.0

    def __post_init__(self) -> None:
        if self.beam not in ("shaft", "core"):
            raise ModelError(f"RigidBody.beam must be 'shaft' or 'core', got {self.beam!r}")
        _nonnegative(self.mass_kg, "RigidBody.mass_kg")
        _nonnegative(self.diametral_inertia_kg_m2, "RigidBody.diametral_inertia_kg_m2")
        if not math.isfinite(self.offset_m):
            raise ModelError(f"RigidBody.offset_m must be finite, got {self.offset_m!r}")


@dataclass(frozen=True)
class ReferenceRotor:
    """Spans laid end to end from the first span's start, plus rigid bodies.

    ``core_region_m`` is the axial extent of the laminated stack, where a
    measured "surface" deflection is the core's (formats.md section 3); it is
    the union of the spans with a core beam when not given.
    """

    name: str
    spans: tuple[Span, ...]
    bodies: tuple[RigidBody, ...] = ()
    core_region_m: tuple[float, float] | None = field(default=None)

    def __post_init__(self) -> None:
        object.__setattr__(self, "spans", tuple(self.spans))
        object.__setattr__(self, "bodies", tuple(self.bodies))
        if not self.spans:
            raise ModelError("ReferenceRotor needs at least one span")
        for a, b in zip(self.spans[:-1], self.spans[1:]):
            if abs(a.x_end_m - b.x_start_m) > POSITION_TOLERANCE_M:
                raise ModelError(f"spans must be contiguous: one ends at {a.x_end_m!r} m, the next starts at {b.x_start_m!r} m")
        for i, body in enumerate(self.bodies):
            if not self.x_start_m - POSITION_TOLERANCE_M <= body.x_m <= self.x_end_m + POSITION_TOLERANCE_M:
                raise ModelError(f"bodies[{i}] at x = {body.x_m!r} m lies off the rotor ({self.x_start_m!r} to {self.x_end_m!r} m)")
            if body.beam == "core" and not self.has_core_at(body.x_m):
                raise ModelError(f"bodies[{i}] is held by the core at x = {body.x_m!r} m, where there is no core beam")
        self._check_cores_linked()
        if self.core_region_m is None:
            cored = [s for s in self.spans if s.core is not None]
            if cored:
                object.__setattr__(self, "core_region_m", (cored[0].x_start_m, cored[-1].x_end_m))

    def _check_cores_linked(self) -> None:
        """Each run of spans with a core beam needs some translational layer: a loose core would add
        two rigid-body modes, which the solver's count (two, of the whole rotor) does not allow."""
        run: list[Span] = []
        for s in list(self.spans) + [None]:
            if s is not None and s.core is not None:
                run.append(s)
                continue
            if run and not any(r.layer_n_m2 > 0 for r in run):
                raise ModelError(f"the core beam from {run[0].x_start_m!r} to {run[-1].x_end_m!r} m has no "
                                 "translational layer anywhere: it would float free of the shaft")
            run = []

    @property
    def x_start_m(self) -> float:
        return self.spans[0].x_start_m

    @property
    def x_end_m(self) -> float:
        return self.spans[-1].x_end_m

    @property
    def length_m(self) -> float:
        return self.x_end_m - self.x_start_m

    def has_core_at(self, x_m: float) -> bool:
        """Whether a span with a core beam touches ``x_m``."""
        tol = POSITION_TOLERANCE_M
        return any(s.core is not None and s.x_start_m - tol <= x_m <= s.x_end_m + tol for s in self.spans)

    @property
    def mass_kg(self) -> float:
        """Total mass: beams and bodies, kg."""
        total = sum(b.mass_kg for b in self.bodies)
        for s in self.spans:
            total += s.shaft.mass_per_length_kg_m * s.length_m
            if s.core is not None:
                total += s.core.mass_per_length_kg_m * s.length_m
        return float(total)
