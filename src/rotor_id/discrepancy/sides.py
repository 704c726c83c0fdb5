"""Which end: a one-sided mechanism on a mirror-symmetric rotor.

On a rotor whose mass and stiffness are mirrored about its midspan the natural frequencies of a
mechanism at the left end equal those of the same mechanism at the right end: frequencies alone
cannot tell the sides apart, and naming one would be a coin toss. The diagnosis
(:mod:`rotor_id.discrepancy.selection`) then names the mechanism without its side (``end_mass``,
``shaft_diameter``), says the side is ``undetermined`` and lists both sided cause sets in the
alternatives. With measured shapes the mirrored candidate is refitted too; the side is named only
where the shapes tell it apart (the mirrored candidate's AIC exceeds the chosen one's by more than
the alternatives' margin).

**Mirror symmetry** (:func:`mirror_symmetric`) is decided from the drawing: the shaft's bending
stiffness ``E I(x)`` and mass per length ``rho A(x)`` equal ``E I(L - x)`` and ``rho A(L - x)`` on
every piece between the segment edges and their mirror images; the core's faces mirror each other
(``start = L - end``); the rings of the two sides have the same mass, length, diameters and CG
offset; every disc has a mirror disc (``L - x``) of the same mass and inertias; each within the
relative tolerance :data:`MIRROR_RTOL` (lengths and positions relative to the shaft length ``L``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..geometry import Rotor
from ..models.extensions import EXTENSIONS
from .candidates import CandidateSpec, Term
from .refit import CandidateFit
from .search import Search

__all__ = ["MIRROR_RTOL", "UNDETERMINED", "SIDED", "SIDELESS_MECHANISMS", "Sides", "mirror_symmetric", "mirrored_cause", "sideless",
           "resolve_sides"]

#: Relative tolerance of the mirror-symmetry test: a drawing whose mirrored values differ by less than
#: this is symmetric (the 1 % of a drawing's stated dimensions; the bundled reconstructions are mirrored
#: to rounding).
MIRROR_RTOL = 0.01
#: The side of a one-sided mechanism the data cannot tell.
UNDETERMINED = "undetermined"
#: One-sided mechanisms: cause -> (the mechanism without its side, the side).
SIDED = {
    "end_mass_left": ("end_mass", "left"), "end_mass_right": ("end_mass", "right"),
    "shaft_diameter_left": ("shaft_diameter", "left"), "shaft_diameter_right": ("shaft_diameter", "right"),
}
#: What each mechanism named without its side is (the report's sentence).
SIDELESS_MECHANISMS = {
    "end_mass": "an unmodelled rigid body at one shaft end (which end, the data cannot tell)",
    "shaft_diameter": "the shaft's outer diameter on one side of the core differs from the drawing "
                      "(which side, the data cannot tell)",
}


def _close(a: float, b: float, scale: float, rtol: float) -> bool:
    return abs(a - b) <= rtol * max(abs(scale), abs(a), abs(b), 1e-300)


def _shaft_mirrored(rotor: Rotor, rtol: float) -> bool:
    length = rotor.shaft_length_m
    edges = np.asarray(rotor.segment_edges_m, float)
    cuts = np.unique(np.concatenate([edges, length - edges]))
    mids = 0.5 * (cuts[:-1] + cuts[1:])
    for x, w in zip(mids, np.diff(cuts)):
        if w <= rtol * length:  # a sliver between an edge and a near mirror edge: within the tolerance
            continue
        a, b = rotor.segment_at(float(x)), rotor.segment_at(float(length - x))
        if not (_close(a.second_moment_m4, b.second_moment_m4, 0.0, rtol) and _close(a.area_m2, b.area_m2, 0.0, rtol)):
            return False
    return True


def _rings_mirrored(rotor: Rotor, rtol: float) -> bool:
    sides = {r.side: r for r in rotor.rings}
    if len(sides) == 1:
        return False
    if not sides:
        return True
    left, right = sides["left"], sides["right"]
    length = rotor.shaft_length_m
    return (_close(left.mass_kg, right.mass_kg, 0.0, rtol) and _close(left.length_m, right.length_m, length, rtol)
            and _close(left.outer_diameter_m, right.outer_diameter_m, 0.0, rtol)
            and _close(rotor.ring_inner_diameter_m(left), rotor.ring_inner_diameter_m(right), 0.0, rtol)
            and _close(left.cg_offset_m, right.cg_offset_m, length, rtol))


def _discs_mirrored(rotor: Rotor, rtol: float) -> bool:
    length = rotor.shaft_length_m
    for d in rotor.discs:
        if not any(_close(e.position_m, length - d.position_m, length, rtol) and _close(e.mass_kg, d.mass_kg, 0.0, rtol)
                   and _close(e.diametral_inertia_kg_m2, d.diametral_inertia_kg_m2, 0.0, rtol)
                   for e in rotor.discs):
            return False
    return True


def mirror_symmetric(rotor: Rotor, rtol: float = MIRROR_RTOL) -> bool:
    """Whether ``rotor``'s mass and stiffness are mirrored about its midspan within ``rtol`` (module docstring)."""
    length = rotor.shaft_length_m
    if rotor.core is not None and not _close(rotor.core.start_m, length - rotor.core.end_m, length, rtol):
        return False
    return _shaft_mirrored(rotor, rtol) and _rings_mirrored(rotor, rtol) and _discs_mirrored(rotor, rtol)


def mirrored_cause(cause: str) -> str:
    """The same mechanism at the other end (a cause that is not one-sided is its own mirror)."""
    if cause not in SIDED:
        return cause
    name, side = SIDED[cause]
    return f"{name}_{'right' if side == 'left' else 'left'}"


def sideless(causes: Sequence[str]) -> tuple[str, ...]:
    """``causes`` with each one-sided mechanism named without its side."""
    return tuple(SIDED[c][0] if c in SIDED else c for c in causes)


@dataclass(frozen=True)
class Sides:
    """What :func:`resolve_sides` decided: the causes as named, the alternatives, (mechanism,
    ``"undetermined"``) per one-sided cause whose side is not named, the notes saying why, and the
    candidate to report instead of the chosen one (``None``: the chosen one)."""

    causes: tuple[str, ...]
    alternatives: tuple[str, ...]
    sides: tuple[tuple[str, str], ...] = ()
    notes: tuple[str, ...] = ()
    chosen: CandidateFit | None = None  # the mirrored candidate, where the shapes name the other end


def _mirrored_start(rotor: Rotor, chosen: CandidateFit) -> dict[str, float]:
    """The chosen estimates with each one-sided mechanism's parameters renamed to the other end's."""
    start = dict(chosen.estimates)
    for cause in chosen.causes:
        if cause in SIDED:
            here = [p.name for p in EXTENSIONS[cause].parameters(rotor)]
            there = [p.name for p in EXTENSIONS[mirrored_cause(cause)].parameters(rotor)]
            for a, b in zip(here, there):
                if a in start:
                    start[b] = start.pop(a)
    return start


def _mirror_fit(search: Search, chosen: CandidateFit) -> CandidateFit | None:
    """The chosen candidate refitted with every one-sided mechanism at the other end, in the same forms."""
    terms = tuple(Term(mirrored_cause(c), chosen.forms[c]) for c in chosen.causes if c in chosen.forms)
    excluded = chosen.excluded_modes[0] if chosen.excluded_modes else None
    return search.fit(CandidateSpec(terms, excluded), [_mirrored_start(search.data.rotor, chosen)])


def resolve_sides(search: Search, chosen: CandidateFit, alternatives: Sequence[str], margin: float) -> Sides:
    """Name the side of the chosen one-sided mechanisms, or say it is undetermined (module docstring);
    ``margin``: the AIC difference the shapes must make (the alternatives' margin)."""
    sided = [c for c in chosen.causes if c in SIDED]
    if not sided or not mirror_symmetric(search.data.rotor):
        return Sides(chosen.causes, tuple(alternatives))
    mirror = tuple(mirrored_cause(c) for c in chosen.causes)
    if search.data.shapes is None:
        why = "frequencies alone cannot tell the ends apart"
    else:
        other = _mirror_fit(search, chosen)
        if other is None or not search.counts(other) or other.aic > chosen.aic + margin:
            return Sides(chosen.causes, tuple(alternatives))
        if other.aic < chosen.aic - margin:  # the shapes name the other end
            return Sides(mirror, tuple(a for a in alternatives if a != "+".join(mirror)), chosen=other)
        why = f"the shapes do not tell the ends apart either (AIC {other.aic - chosen.aic:+.2f} at the other end)"
    both = ("+".join(chosen.causes), "+".join(mirror))
    alts = both + tuple(a for a in alternatives if a not in both)
    names = tuple(dict.fromkeys(SIDED[c][0] for c in sided))
    notes = tuple(f"the side of {n} is undetermined: the rotor is mirror-symmetric about its midspan (within "
                  f"{MIRROR_RTOL:.0%}) and {why}; its estimates are given at the {SIDED[c][1]} end, the mirror "
                  f"at the other end is {both[1]}" for n, c in zip(names, sided))
    return Sides(sideless(chosen.causes), alts, tuple((n, UNDETERMINED) for n in names), notes)
