"""The refits of one selection (:mod:`rotor_id.discrepancy.selection`), each candidate fitted once,
and what makes one count.

A candidate **counts** when it beats the base by a likelihood-ratio test
(:func:`~rotor_id.discrepancy.statistics.lrt_p_value`, chi-bar-square for parameters whose
neutral value is on a bound), passes the noise test itself, names no geometry error inside
the drawing's stated tolerances (:mod:`rotor_id.discrepancy.tolerance`: such a candidate is
recorded as ``tolerated`` and decided on as if it had not been fitted), and sets aside no mode
whose shape gives no evidence against it (no shapes, or none measured for that mode) while a
single mechanism counts: a real mode is set aside only when its shape says so (it matches no model
mode), or, without a shape, when no single mechanism explains the data.
"""

from __future__ import annotations

from typing import Callable, Collection, Mapping, Sequence

from ..models.extensions import EXTENSIONS
from .candidates import CandidateSpec, Term, kind_of
from .refit import REFIT_TOLERANCE, CandidateFit, DiagnosisData, refit
from .screening import Screen, Screened
from .statistics import ALPHA, lrt_p_value
from .tolerance import tolerance_sd, WITHIN_TOLERANCE_SD

__all__ = ["N_FORMS", "Search", "lrt_vs", "screen_families"]

#: Forms of a family refitted: the best this many by their predicted gain.
N_FORMS = 2


def lrt_vs(bigger: CandidateFit, smaller: CandidateFit) -> float:
    """Likelihood-ratio p-value of ``bigger`` against the nested ``smaller`` (added parameters by dof)."""
    extra = smaller.dof - bigger.dof
    if extra < 1:
        return float("nan")
    n_bounded = max(0, min(bigger.n_bounded - smaller.n_bounded, extra))
    rho = bigger.rho_bounded if n_bounded == 2 else 0.0
    return lrt_p_value(smaller.chi2 - bigger.chi2, n_interior=extra - n_bounded, n_bounded=n_bounded, rho=rho)


def screen_families(screen: Screen, rotor, families: Sequence[str]) -> list[tuple[str, Screened]]:
    """Each family's best form prediction, best first."""
    out = []
    for name in families:
        preds = [screen.predict((Term(name, form),)) for form in EXTENSIONS[name].family(rotor)]
        out.append((name, max(preds, key=lambda s: s.predicted_drop)))
    return sorted(out, key=lambda item: -item[1].predicted_drop)


class Search:
    """The refits of one selection, each candidate fitted once."""

    def __init__(self, data: DiagnosisData, base: CandidateFit, families: Sequence[str],
                 hints: Mapping[str, Mapping[str, float]] | None = None,
                 screens: Mapping[tuple, Screen] | None = None, tolerance: float = REFIT_TOLERANCE,
                 restarted_before: Collection[str] = ()) -> None:
        self.data, self.base, self.families = data, base, tuple(families)
        self.tolerance = tolerance  # every refit's (:func:`~rotor_id.discrepancy.refit.refit`)
        self.hints = dict(hints or {})
        #: linearisations given to this search (key as :meth:`linearised`'s), used instead of making them
        self.given_screens: dict[tuple, Screen] = dict(screens or {})
        #: the linearisations this search made beyond its screening, by key: ``("forward", key)`` at a
        #: fitted single (:mod:`~rotor_id.discrepancy.pairs`), ``("spurious", label)`` at the fit with a
        #: mode set aside (:mod:`~rotor_id.discrepancy.selection`)
        self.made_screens: dict[tuple, Screen] = {}
        self.fits: dict[str, CandidateFit] = {}
        #: the singles this search refitted again from a lost zone at each end plate
        #: (:data:`~rotor_id.discrepancy.selection.END_PLATE_STARTS`), and those the whole data's search
        #: restarted (a held-out fold's, whose hints are their results): not restarted again
        self.restarted: set[str] = set()
        self.restarted_before: frozenset[str] = frozenset(restarted_before)
        self.refitted_families: set[str] = set()
        #: candidate key -> (geometry cause, its change in stated standard uncertainties) for the
        #: candidates that would count but name a geometry error within the drawing's tolerance
        self.tolerated: dict[str, tuple[str, float]] = {}
        #: measured labels whose shape gives no evidence that they are no bending mode (every label
        #: without shapes; with shapes, those without shape rows): set aside only where no single
        #: mechanism counts
        self.unevidenced: frozenset[int] = frozenset()

    def fit(self, spec: CandidateSpec, starts: Sequence[dict], good_below: float | None = None) -> CandidateFit | None:
        """Refit ``spec`` once (later starts only if the first does not reach ``good_below``, default
        the base's chi-square), on the library model of :attr:`families` (one model per rotor,
        :mod:`~rotor_id.discrepancy.refit`); a hint for its key (the same candidate's estimates on
        related data) is the first start."""
        if spec.key not in self.fits:
            hint = self.hints.get(spec.key)
            starts = ([dict(hint)] if hint is not None else []) + list(starts)
            got = refit(self.data, spec, starts, good_below=self.base.chi2 if good_below is None else good_below,
                        tolerance=self.tolerance, library=self.families)
            if got is None:
                return None
            self.fits[spec.key] = got
        return self.fits[spec.key]

    def linearised(self, key: tuple, make: Callable[[], Screen]) -> Screen:
        """The linearisation ``key``: the one given (a held-out fold's: the whole data's restricted to
        the fold's rows, :meth:`~rotor_id.discrepancy.screening.LinearScreen.without`), else ``make()``,
        kept in :attr:`made_screens`."""
        if key in self.given_screens:
            return self.given_screens[key]
        if key not in self.made_screens:
            self.made_screens[key] = make()
        return self.made_screens[key]

    def family(self, name: str, screen: Screen | None, excluded: int | None = None,
               nested: CandidateFit | None = None) -> None:
        """Refit mechanism ``name`` in its :data:`N_FORMS` best-predicted forms (all without a screen).

        ``nested``: the candidate without the mechanism (a mode set aside alone); its estimates, the
        mechanism at its neutral default, are the last start, tried while the others stay above its
        chi-square, so the candidate with the mechanism never fits worse than the one without."""
        forms = EXTENSIONS[name].family(self.data.rotor)
        preds = {f: screen.predict((Term(name, f),)) for f in forms} if screen is not None else {}
        order = sorted(forms, key=lambda f: -preds[f].predicted_drop)[:N_FORMS] if preds else list(forms)
        for form in order:
            spec = CandidateSpec((Term(name, form),), excluded)
            starts = [preds[form].start] if form in preds else []
            starts.append({k: float(v) for k, v in forms[form].start.items()})
            if nested is not None:
                starts.append(dict(nested.estimates))
            self.fit(spec, starts, good_below=None if nested is None else nested.chi2)
        if excluded is None:
            self.refitted_families.add(name)

    def counts(self, c: CandidateFit) -> bool:
        """Whether ``c`` counts (module docstring); a tolerated one is recorded in :attr:`tolerated`."""
        if not (lrt_vs(c, self.base) < ALPHA and c.p_value >= ALPHA):
            return False
        if set(c.excluded_modes) & self.unevidenced and self.mechanism_single_counts():
            return False
        for cause in c.causes:
            if kind_of(cause) != "geometry":
                continue
            sd = tolerance_sd(self.data.rotor, cause, c.estimates)
            if sd is not None and sd <= WITHIN_TOLERANCE_SD:
                self.tolerated[c.key] = (cause, sd)
                return False
        return True

    def mechanism_single_counts(self) -> bool:
        """Whether some single mechanism (no mode set aside) counts."""
        return any(len(c.causes) == 1 and not c.excluded_modes and self.counts(c) for c in self.fits.values())

    def best_of(self, causes: tuple[str, ...]) -> CandidateFit | None:
        same = [c for c in self.fits.values() if c.causes == causes]
        return min(same, key=lambda c: c.chi2) if same else None

    def all(self) -> list[CandidateFit]:
        return sorted(self.fits.values(), key=lambda c: c.chi2)
