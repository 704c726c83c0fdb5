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

**What a fold reuses from the whole data's selection** (passed as ``whole``), none of it data of
mode ``j``: each refit's first start is the same candidate's estimates on the whole data (the
fold's optimum is near; the fold's own starts follow when that one does not beat the fold's
base), and its screening is the whole data's linearisation restricted to the fold's rows
(:meth:`~rotor_id.discrepancy.screening.LinearScreen.without`; where the fold's shapes would pair
otherwise, the fold linearises itself). So are the further linearisations the whole data's search
made (:attr:`~rotor_id.discrepancy.search.Search.made_screens`): the forward step's at a fitted
single (the same candidate, same form) and a set-aside mode's, each restricted to the fold's rows
where the fold asks for the same one; the others the fold makes itself. A fold reads no
alternatives (only its causes and its chosen fit are used), so it skips the refit made only for
them (``select(..., alternatives=False)``), its refits stop at a looser tolerance
(:data:`FOLD_REFIT_TOLERANCE`), and a lost zone the whole data's search refitted again from the end
plates is not refitted from them again (``select(..., restarted=...)``: its first start, the whole
data's estimates, is already the better of those fits).

**Nothing chosen, nothing searched.** When the whole data's selection is ``unexplained`` the diagnosis
keeps the base model (its estimates and its errors "after" are the base's), so the model predicting a
held-out mode *after* is the base too: each fold then fits the base alone (before = after, its causes
``()``: not searched). A fold's search could only name a cause the diagnosis does not give. (Before,
each fold searched in full and predicted by what it chose: on the paper's nine rotors, all
``unexplained``, one fold of 250IVP named interface_rotation, the held-out error after 18.46 % against
22.00 % before; the eight others after = before.) The folds are independent cases
(:func:`rotor_id.parallel.map_cases`: in this process, or over ``workers`` processes or an
``executor``), each returning its label, causes and the two errors.
"""

from __future__ import annotations

from concurrent.futures import Executor
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

from ..fit.single import EXTRA_PAIRING_MODES
from ..modal.eigen import single_blas_thread
from ..modal.mac import mac_matrix
from .candidates import SPURIOUS
from ..parallel import map_cases
from .refit import CandidateFit, DiagnosisData, values_on
from .screening import HeldOutScreen
from .selection import Selection, base_fit_of, select

__all__ = ["FOLD_REFIT_TOLERANCE", "HeldOut", "nested_heldout"]

#: xtol, ftol and gtol of a fold's candidate refits (the whole data's: ``refit.REFIT_TOLERANCE``, 1e-6).
#: A fold only predicts its held-out mode (its choice and that error; the whole data's decision does
#: not depend on it), and its refits start from the whole data's optimum. Measured on 225IIP with an
#: end body and shapes (benchmarks/bench_diagnose_cli.py's case): the folds' CPU 4.61 s at 1e-6,
#: 2.76 s at 1e-4 (the held-out errors as printed the same), 2.35 s at 1e-3 (one printed figure
#: moved, 0.49 -> 0.46 %).
FOLD_REFIT_TOLERANCE = 1e-4


@dataclass(frozen=True)
class HeldOut:
    """Per held-out mode: its label, the causes the fold chose, the errors (%) before and after; and the means.
    ``fold_causes`` is ``()`` for a fold that did not search (the whole data unexplained: module docstring).
    ``fold_restarts``: per fold, the singles it refitted again from the end plates itself;
    ``fold_linearisations``: per fold, the further linearisations it made itself (forward steps, set-aside
    modes; not those taken from the whole data): what a fold computes beyond what it reuses."""

    labels: tuple[int, ...]
    fold_causes: tuple[tuple[str, ...], ...]
    errors_before_pct: tuple[float, ...]
    errors_after_pct: tuple[float, ...]
    fold_restarts: tuple[int, ...] = ()
    fold_linearisations: tuple[int, ...] = ()

    @property
    def mean_before_pct(self) -> float:
        return float(np.mean(self.errors_before_pct)) if self.errors_before_pct else float("nan")

    @property
    def mean_after_pct(self) -> float:
        return float(np.mean(self.errors_after_pct)) if self.errors_after_pct else float("nan")


def _predict(data: DiagnosisData, fit: CandidateFit, label: int, library: Sequence[str]) -> float:
    """|error| (%) of mode ``label`` of ``data`` predicted by ``fit`` (a fit to a fold without
    ``label``), solved on the model its refit used (the library model of ``library`` where it holds
    the fit's mechanisms)."""
    exts = tuple(c for c in fit.causes if c != SPURIOUS)
    model, _ = data.candidate_model(exts, library)
    n = max(len(data.measured), max(data.places) + 1) + EXTRA_PAIRING_MODES
    modes = data.modes(model, values_on(model, fit), n)
    f_meas = float(np.asarray(data.measured.frequencies_hz)[list(data.measured.labels).index(label)])
    if data.shapes is not None and label in data.shapes.labels:
        x, a = data.shapes.for_mode(label)
        k = int(np.argmax(mac_matrix(a[:, None], modes.surface_deflection_at(x))[0]))
    else:  # its place, the modes the fold set aside below it moving it down
        k = data.place_of(label) - sum(1 for e in fit.excluded_modes if data.place_of(e) < data.place_of(label))
    return abs(float(modes.frequencies_hz[k]) - f_meas) / f_meas * 100.0


@dataclass(frozen=True, eq=False)
class _Fold:
    """One fold as plain data (it may travel to a worker): the whole data, the label held out, the
    search's settings, and what it reuses from the whole data's selection (module docstring)."""

    data: DiagnosisData
    label: int
    families: tuple[str, ...]
    allow_spurious: bool
    hints: Mapping[str, Mapping[str, float]] = field(default_factory=dict)
    screen: HeldOutScreen | None = None
    screens: Mapping[tuple, HeldOutScreen] = field(default_factory=dict)
    restarted: frozenset[str] = frozenset()
    base_only: bool = False  # the whole data unexplained: the fold fits the base alone (module docstring)


def _run_fold(fold: _Fold) -> tuple[tuple[str, ...], float, float, int, int]:
    """The fold's chosen causes, the held-out mode's errors (%) before and after, and its own restarts and
    linearisations (:class:`HeldOut`; module level: for workers)."""
    sub = fold.data.without(fold.label, held_out=True)
    if fold.base_only:
        with single_blas_thread(fold.data.model().n_dof):
            _, base = base_fit_of(sub, per_mode=False)
            before = _predict(fold.data, base, fold.label, fold.families)
        return (), before, before, 0, 0
    sel = select(sub, fold.families, fold.allow_spurious, per_mode=False, hints=fold.hints, screen=fold.screen,
                 screens=fold.screens, alternatives=False, refit_tolerance=FOLD_REFIT_TOLERANCE, restarted=fold.restarted)
    with single_blas_thread(fold.data.model().n_dof):
        before = _predict(fold.data, sel.base, fold.label, fold.families)
        after = _predict(fold.data, sel.chosen if sel.chosen is not None else sel.base, fold.label, fold.families)
    return sel.causes, before, after, len(sel.restarted), len(sel.screens)


def _restricted(screens: Mapping[tuple, object], sub: DiagnosisData, label: int) -> dict[tuple, HeldOutScreen]:
    """The whole data's further linearisations (keyed as ``Search.linearised``) restricted to the
    fold ``sub`` without mode ``label``; one whose fold would pair otherwise is left out, and so is
    the set-aside mode ``label``'s (the fold never sets aside a mode it does not see)."""
    out = {}
    for key, screen in screens.items():
        if key[0] == "spurious":
            if key[1] == label:
                continue
            fold = sub.without(key[1])
        else:
            fold = sub
        got = screen.without(label, fold.measured, fold.shapes)
        if got is not None:
            out[key] = got
    return out


def nested_heldout(data: DiagnosisData, families: Sequence[str], allow_spurious: bool,
                   skip: Sequence[int] = (), *, whole: Selection | None = None, executor: Executor | None = None,
                   workers: int | None = None) -> HeldOut:
    """Each mode but those in ``skip`` held out of a whole selection (module docstring); ``whole``:
    the selection on all of ``data``, whose fits and screening the folds reuse; ``executor``,
    ``workers``: where the folds run (:func:`rotor_id.parallel.map_cases`)."""
    hints = {c.key: dict(c.estimates) for c in whole.candidates} if whole is not None else {}
    restarted = whole.restarted if whole is not None else frozenset()
    base_only = whole is not None and whole.causes == ("unexplained",)
    folds = []
    for label in data.measured.labels:
        if label in skip or len(data.measured) - 1 < 2:
            continue
        screen, screens = None, {}
        if whole is not None and whole.screen is not None and not base_only:
            sub = data.without(label, held_out=True)
            screen = whole.screen.without(label, sub.measured, sub.shapes)
            screens = _restricted(whole.screens, sub, int(label))
        folds.append(_Fold(data, int(label), tuple(families), allow_spurious, hints, screen, screens, restarted,
                           base_only))
    got = map_cases(_run_fold, folds, executor=executor, workers=workers)
    return HeldOut(tuple(f.label for f in folds), tuple(g[0] for g in got), tuple(g[1] for g in got),
                   tuple(g[2] for g in got), tuple(g[3] for g in got), tuple(g[4] for g in got))
