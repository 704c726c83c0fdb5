"""The held-out gain, nested: each mode predicted by a diagnosis that never saw it.

For every measured mode ``j`` (except one the chosen explanation sets aside: it has no
prediction) the **whole selection** (:func:`~rotor_id.discrepancy.selection.select`: base fit,
noise test, screening, refits, decision) runs on the data without ``j``; mode ``j`` is then
predicted by the base fit of that fold (*before*) and by the model the fold chose (*after*; the
base again where the fold found its data consistent or unexplained). So a held-out mode never
helped choose the cause that predicts it. The predicted model mode is the one whose shape
matches ``j``'s measured shape best (MAC) when ``j`` has one, else ``j``'s place in order (the
fold keeps every mode's place: ``j`` is unseen, not removed; a mode the fold sets aside below
``j`` moves it down one).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..fit.single import EXTRA_PAIRING_MODES
from ..modal.eigen import solve_modes
from ..modal.mac import mac_matrix
from .candidates import SPURIOUS
from .refit import CandidateFit, DiagnosisData
from .selection import select

__all__ = ["HeldOut", "nested_heldout"]


@dataclass(frozen=True)
class HeldOut:
    """Per held-out mode: its label, the causes the fold chose, the errors (%) before and after; and the means."""

    labels: tuple[int, ...]
    fold_causes: tuple[tuple[str, ...], ...]
    errors_before_pct: tuple[float, ...]
    errors_after_pct: tuple[float, ...]

    @property
    def mean_before_pct(self) -> float:
        return float(np.mean(self.errors_before_pct)) if self.errors_before_pct else float("nan")

    @property
    def mean_after_pct(self) -> float:
        return float(np.mean(self.errors_after_pct)) if self.errors_after_pct else float("nan")


def _predict(data: DiagnosisData, fit: CandidateFit, label: int) -> float:
    """|error| (%) of mode ``label`` of ``data`` predicted by ``fit`` (a fit to a fold without ``label``)."""
    exts = tuple(c for c in fit.causes if c != SPURIOUS)
    model = data.model(exts)
    n = max(len(data.measured), max(data.places) + 1) + EXTRA_PAIRING_MODES
    modes = solve_modes(model, np.asarray(fit.all_values), n)
    f_meas = float(np.asarray(data.measured.frequencies_hz)[list(data.measured.labels).index(label)])
    if data.shapes is not None and label in data.shapes.labels:
        x, a = data.shapes.for_mode(label)
        k = int(np.argmax(mac_matrix(a[:, None], modes.surface_deflection_at(x))[0]))
    else:  # its place, the modes the fold set aside below it moving it down
        k = data.place_of(label) - sum(1 for e in fit.excluded_modes if data.place_of(e) < data.place_of(label))
    return abs(float(modes.frequencies_hz[k]) - f_meas) / f_meas * 100.0


def nested_heldout(data: DiagnosisData, families: Sequence[str], allow_spurious: bool,
                   skip: Sequence[int] = ()) -> HeldOut:
    """Each mode but those in ``skip`` held out of a whole selection (module docstring)."""
    labels, causes, before, after = [], [], [], []
    for label in data.measured.labels:
        if label in skip:
            continue
        fold = data.without(label, held_out=True)
        if len(fold.measured) < 2:
            continue
        sel = select(fold, families, allow_spurious, per_mode=False)
        labels.append(int(label))
        causes.append(sel.causes)
        before.append(_predict(data, sel.base, label))
        after.append(_predict(data, sel.chosen if sel.chosen is not None else sel.base, label))
    return HeldOut(tuple(labels), tuple(causes), tuple(before), tuple(after))
