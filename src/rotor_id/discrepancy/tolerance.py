"""A geometry error inside the drawing's stated tolerances is no cause.

A rotor file may state the standard uncertainty of its values (its ``[uncertainty]`` table,
``docs/formats.md`` section 4). A geometry-kind candidate of the diagnosis changes some of those
values (a shaft diameter, the core's position or length, the rings' mass); when every value it
moves changes by at most :data:`WITHIN_TOLERANCE_SD` of the file's stated standard uncertainty
for that value, the candidate is **within tolerance**: the drawing is allowed to be that wrong,
the candidate is not named as a cause and the decision is taken as if it had not been fitted
(:mod:`rotor_id.discrepancy.selection`). A value the candidate moves that the table does not
list has a tolerance of zero (any change exceeds it); a rotor without the table has no tolerance
to judge by, and the rule does not apply.

Each geometry mechanism's change, per value path (:mod:`rotor_id.value_paths`), SI units:

=======================  ======================================================  ==================================
mechanism                changed value                                          change
=======================  ======================================================  ==================================
shaft_diameter_<side>    ``shaft.segments.<i>.outer_diameter_m`` of each         ``(factor - 1) x d_i``
                         segment starting left of the core (ending right of it)
core_position            ``core.start_m``                                        ``core_offset_m``
core_length              ``core.length_m``                                       ``(factor - 1) x L_CH``
ring_mass                ``rings.<side>.mass_kg`` of each ring                   ``(factor - 1) x m_ring``
=======================  ======================================================  ==================================

>>> from rotor_id.geometry import Core, Material, Rotor, ShaftSegment
>>> rot = Rotor("r", Material(2.05e11, 0.29, 7850.0), (ShaftSegment(0.3, 0.07), ShaftSegment(0.4, 0.08),
...             ShaftSegment(0.3, 0.07)), Core(0.3, 0.4, 0.2, 50.0), uncertainty={"core.start_m": 2e-3})
>>> round(tolerance_sd(rot, "core_position", {"core_offset_m": 3e-3}), 6)
1.5
>>> tolerance_sd(rot, "core_length", {"core_length_factor": 1.01}) == float("inf")  # no tolerance stated
True
"""

from __future__ import annotations

from typing import Mapping

from ..geometry import Rotor

__all__ = ["WITHIN_TOLERANCE_SD", "value_changes", "tolerance_sd", "within_tolerance"]

#: A fitted change of at most this many stated standard uncertainties lies within the drawing's tolerance
#: (two standard uncertainties: about the 95 % range of a normal tolerance).
WITHIN_TOLERANCE_SD = 2.0


def _side_indices(rotor: Rotor, side: str) -> list[int]:
    """Segments (0-based) the shaft-diameter mechanism of ``side`` scales (as models.extensions does)."""
    edges, core = rotor.segment_edges_m, rotor.core
    if side == "left":
        return [i for i in range(len(rotor.segments)) if edges[i] < core.start_m]
    return [i for i in range(len(rotor.segments)) if edges[i + 1] > core.end_m]


def value_changes(rotor: Rotor, cause: str, estimates: Mapping[str, float]) -> dict[str, float] | None:
    """Value path -> the change (SI) a geometry mechanism's fitted ``estimates`` make to the drawing
    (module table); ``None`` for a cause that is no geometry mechanism of the table."""
    if cause.startswith("shaft_diameter_") and rotor.core is not None:
        side = cause.rsplit("_", 1)[1]
        factor = float(estimates[f"shaft_diameter_factor_{side}"])
        return {f"shaft.segments.{i + 1}.outer_diameter_m": (factor - 1.0) * rotor.segments[i].outer_diameter_m
                for i in _side_indices(rotor, side)}
    if cause == "core_position" and rotor.core is not None:
        return {"core.start_m": float(estimates["core_offset_m"])}
    if cause == "core_length" and rotor.core is not None:
        return {"core.length_m": (float(estimates["core_length_factor"]) - 1.0) * rotor.core.length_m}
    if cause == "ring_mass":
        factor = float(estimates["ring_mass_factor"])
        return {f"rings.{r.side}.mass_kg": (factor - 1.0) * r.mass_kg for r in rotor.rings}
    return None


def tolerance_sd(rotor: Rotor, cause: str, estimates: Mapping[str, float]) -> float | None:
    """The largest |change| / stated standard uncertainty over the values ``cause`` moves (``inf``
    where a moved value has none stated); ``None`` when the rotor has no ``[uncertainty]`` table or
    ``cause`` is no geometry mechanism of the module table."""
    table = rotor.uncertainty_map
    changes = value_changes(rotor, cause, estimates) if table else None
    if not changes:
        return None
    ratios = []
    for path, change in changes.items():
        sd = table.get(path, 0.0)
        ratios.append(abs(change) / sd if sd > 0.0 else (0.0 if change == 0.0 else float("inf")))
    return max(ratios)


def within_tolerance(rotor: Rotor, cause: str, estimates: Mapping[str, float]) -> bool:
    """Whether ``cause``'s fitted change lies within :data:`WITHIN_TOLERANCE_SD` stated standard uncertainties."""
    sd = tolerance_sd(rotor, cause, estimates)
    return sd is not None and sd <= WITHIN_TOLERANCE_SD
