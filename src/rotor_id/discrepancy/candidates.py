"""Candidate explanations of a discrepancy: mechanisms in one of their forms, and set-aside modes.

A :class:`Term` is one mechanism (a registered
:class:`~rotor_id.models.extensions.Extension`, whose name is the cause name) in one of its
named forms (:meth:`Extension.family`: which of its parameters are free, which held). A
:class:`CandidateSpec` is what one refit tests: up to two terms and, optionally, one measured
mode set aside as no bending mode of the rotor (``spurious_mode``). The diagnosis enumerates
singles, ``spurious + single`` and pairs of mechanisms from the registry, so a mechanism added
with :func:`~rotor_id.models.extensions.register` is searched without any change here.

Each mechanism has a **kind** (:data:`KINDS`), so that a geometry error of the drawing and a
material property that explain the data equally are reported as such, never chosen between
silently.

>>> spec = CandidateSpec((Term("end_mass_left", "rigid_body"),), excluded=3)
>>> spec.causes, spec.key
(('end_mass_left', 'spurious_mode'), 'end_mass_left[rigid_body]+spurious_mode:3')
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

from ..errors import ModelError
from ..geometry import Rotor
from ..models.extensions import EXTENSIONS, Form
from ..parameter import ParameterSpec

__all__ = ["SPURIOUS", "KINDS", "KIND_OF", "Term", "CandidateSpec", "kind_of", "bound_neutral"]

#: Name of the candidate that sets one measured frequency aside.
SPURIOUS = "spurious_mode"

#: What each registered mechanism is about. ``material``: a property of a material;
#: ``geometry``: a dimension or mass of the drawing (or of a reconstruction of it);
#: ``interface``: how the core and the shaft are coupled; ``added_body``: something the drawing
#: lacks; ``measurement``: a measured frequency that is no bending mode.
KINDS = ("material", "geometry", "interface", "added_body", "measurement")
KIND_OF: Mapping[str, str] = {
    "core_shear": "material", "core_mass": "material", "shaft_modulus": "material",
    "interface_rotation": "interface", "contact_profile": "interface",
    "end_mass_left": "added_body", "end_mass_right": "added_body",
    "shaft_diameter_left": "geometry", "shaft_diameter_right": "geometry", "core_position": "geometry",
    "core_length": "geometry", "ring_mass": "geometry",
    SPURIOUS: "measurement",
    # one-sided mechanisms named without their side (rotor_id.discrepancy.sides)
    "end_mass": "added_body", "shaft_diameter": "geometry",
}


def kind_of(cause: str) -> str:
    """The kind (:data:`KINDS`) of a cause name; a mechanism registered without one is ``"other"``."""
    return KIND_OF.get(cause, "other")


@dataclass(frozen=True)
class Term:
    """One mechanism (registry name) in one of its forms (a key of ``Extension.family(rotor)``)."""

    extension: str
    form: str

    def form_of(self, rotor: Rotor) -> Form:
        """The :class:`~rotor_id.models.extensions.Form` this term names; a :class:`ModelError` if unknown."""
        if self.extension not in EXTENSIONS:
            raise ModelError(f"unknown mechanism {self.extension!r}; known: {', '.join(EXTENSIONS)}")
        family = EXTENSIONS[self.extension].family(rotor)
        if self.form not in family:
            raise ModelError(f"mechanism {self.extension!r} has no form {self.form!r}; forms: {', '.join(family)}")
        return family[self.form]


@dataclass(frozen=True)
class CandidateSpec:
    """What one refit tests: mechanism terms (distinct mechanisms) and an optional set-aside mode label."""

    terms: tuple[Term, ...] = ()
    excluded: int | None = None

    @property
    def extensions(self) -> tuple[str, ...]:
        """The mechanisms' registry names, in order (the extended model's extensions)."""
        return tuple(t.extension for t in self.terms)

    @property
    def causes(self) -> tuple[str, ...]:
        """Cause names: the mechanisms, then :data:`SPURIOUS` when a mode is set aside."""
        return self.extensions + ((SPURIOUS,) if self.excluded is not None else ())

    @property
    def key(self) -> str:
        """A readable unique name, e.g. ``contact_profile[loose_ends]+spurious_mode:3``."""
        parts = [f"{t.extension}[{t.form}]" for t in self.terms]
        if self.excluded is not None:
            parts.append(f"{SPURIOUS}:{self.excluded}")
        return "+".join(parts) or "base"

    @property
    def size(self) -> int:
        """Number of causes (1 for a single, 2 for a pair or a spurious mode with a mechanism)."""
        return len(self.causes)

    def with_excluded(self, label: int | None) -> "CandidateSpec":
        return CandidateSpec(self.terms, label)

    def plus(self, term: Term) -> "CandidateSpec":
        return CandidateSpec(self.terms + (term,), self.excluded)


def bound_neutral(spec: ParameterSpec) -> bool:
    """Whether a parameter's neutral (default) value lies on one of its bounds (an end mass of
    0 kg, a lost fraction of 0, a shear factor of 1, Kr at its lower bound): its likelihood-ratio
    statistic then follows a chi-bar-square law, not a chi-square one."""
    scale = max(abs(spec.upper - spec.lower), 1e-300)
    return min(abs(spec.default - spec.lower), abs(spec.default - spec.upper)) <= 1e-12 * scale
