"""Markdown table of the diagnosis over a reconstruction band (:class:`~rotor_id.paper.discrepancy_study.CauseStability`).

Formatting only: one row per (rotor, base model) with the nominal reconstruction's verdict,
cause (with its form when one is named), alternatives and closest failing candidate, and how many
of the band's reconstructions name the same cause (per kind of member and in all; for a named cause
also in the same form with the same set-aside mode) and the same closest candidate, and the
tallies of the causes and of the closest candidates over the band.
"""

from __future__ import annotations

from typing import Sequence

__all__ = ["BAND_TABLE_HEADER", "format_band_stability"]

BAND_TABLE_HEADER = ("rotor", "base model", "nominal verdict", "cause", "alternatives", "closest",
                     "band naming the same cause", "same closest", "causes over the band",
                     "closest over the band")


def _count(k: int, n: int) -> str:
    return "n/a" if n == 0 else f"{k}/{n} ({100.0 * k / n:.0f} %)"


def _cells(s) -> list[str]:
    nom = s.nominal
    if nom is None:
        head = ["no nominal run", "", "", ""]
    else:
        cause = f"{nom.cause} ({nom.best_candidate_key})" if nom.named else nom.cause
        head = [nom.verdict, cause, ", ".join(nom.alternatives) or "none", nom.closest or "-"]
    if s.n_band == 0:
        return head + ["no band run", "", "", ""]
    parts = "; ".join(f"{kind} {_count(k, n)}" for kind, k, n in s.by_kind)
    same = _count(s.same_cause, s.n_band) + (f" [{parts}]" if len(s.by_kind) > 1 else "")
    if nom is not None and nom.named:
        same += f"; same form and set-aside mode {_count(s.same_form, s.n_band)}"
    closest = _count(s.same_closest, s.n_band) if nom is not None and nom.closest else "-"
    causes = ", ".join(f"{label} {count}" for label, count in s.tally)
    closest_band = ", ".join(f"{label} {count}" for label, count in s.closest_tally) or "-"
    return head + [same, closest, causes, closest_band]


def format_band_stability(stabilities: Sequence) -> str:
    """The band table in Markdown (header :data:`BAND_TABLE_HEADER`), one line per stability, in order.

    ``-`` for the closest candidate of a diagnosis that is not ``unexplained``; ``n/a`` where
    no band member was run.
    """
    lines = ["| " + " | ".join(BAND_TABLE_HEADER) + " |", "|" + "---|" * len(BAND_TABLE_HEADER)]
    for s in stabilities:
        lines.append("| " + " | ".join([s.rotor, s.base_model, *_cells(s)]) + " |")
    return "\n".join(lines) + "\n"
