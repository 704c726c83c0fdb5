"""Two mechanisms at once: the pair search of a selection (:mod:`rotor_id.discrepancy.selection`).

Pairs are searched only when no single cause counts (parsimony). A forward step from a counting
single (the single with its best-predicted additions, a pair taken where it beat the single by a
likelihood-ratio test at 5 % / the pairs tried) was measured and left out: on
benchmarks/bench_diagnosis.py --quick it named a second cause in 5 of 18 single-cause "near"
cases (15/18 -> 10/18 right; the candidates' forms absorbing where the truths' forms differ),
while on benchmarks/bench_pairs.py it changed no pair (17/21 either way). They are formed (:func:`search_pairs`)
among the best :data:`N_PAIR_FAMILIES` singles by AIC and as many by the screening's prediction
at the base fit (each in its best refitted form), and forward from each of those singles (the best by
AIC and the best by prediction): the :data:`N_PAIR_ADDITIONS` mechanisms the screening predicts to gain
most when linearised at that single's fit. The forward step from the best-predicted singles too, not
only from the best by AIC: under the error budget an end mass on 225IIP was fourth by AIC but second by
prediction, and its partner (a stiffer shaft) was among no pair tried (benchmarks/bench_pairs.py,
docs/diagnosis.md). A pair counts when it counts against the base (:meth:`Search.counts`) and beats
each of its parts by a likelihood-ratio test (:func:`beats_parts`).
"""

from __future__ import annotations

import itertools

from .candidates import CandidateSpec, Term
from .refit import CandidateFit, degrees_left, fewest_free
from .screening import LinearScreen, Screen
from .search import Search, lrt_vs, screen_families
from .statistics import ALPHA

__all__ = ["N_PAIR_FAMILIES", "N_PAIR_ADDITIONS", "search_pairs", "fit_pair", "beats_parts"]

#: Pairs are formed among this many best single families.
N_PAIR_FAMILIES = 3
#: From each of those singles, this many second mechanisms predicted best at its fit are refitted with it.
N_PAIR_ADDITIONS = 2


def beats_parts(search: Search, pair: CandidateFit, alpha: float = ALPHA) -> bool:
    """Whether ``pair`` beats each of its refitted parts by a likelihood-ratio test at ``alpha``."""
    for part in pair.causes:
        single = search.best_of((part,))
        if single is not None and single.dof > pair.dof and not (lrt_vs(pair, single) < alpha):
            return False
    return True


def fit_pair(search: Search, a: CandidateFit, b: CandidateFit) -> CandidateFit | None:
    """Refit the pair of singles ``a`` and ``b`` in their forms, started from both singles' estimates
    (the base parameter from ``a``, then from ``b``: each single's base value absorbed part of the
    other's effect); the second start only when the first does not beat both singles."""
    terms = tuple(Term(c.causes[0], c.forms[c.causes[0]]) for c in (a, b))
    starts = [{**b.estimates, **a.estimates}, {**a.estimates, **b.estimates}]
    return search.fit(CandidateSpec(terms), starts, good_below=min(a.chi2, b.chi2))


def search_pairs(search: Search, screen: Screen | None) -> None:
    """Refit pairs of mechanisms (module docstring)."""
    singles = sorted((c for c in search.all() if len(c.causes) == 1 and c.excluded_modes == ()), key=lambda c: c.aic)
    best: dict[str, CandidateFit] = {}
    for c in singles:  # each family in its best-AIC form (of equal chi-square, the one with fewer parameters)
        best.setdefault(c.causes[0], c)
    top = list(best)[:N_PAIR_FAMILIES]
    # with the best singles by the screening's prediction (a single fit can hide a mechanism whose
    # partner it needs: an end mass and a stiffer shaft on 400IIP)
    predicted = [n for n, _ in screen_families(screen, search.data.rotor, list(best))[:N_PAIR_FAMILIES]] if screen else []
    for a, b in itertools.combinations(list(dict.fromkeys(top + predicted)), 2):
        fit_pair(search, best[a], best[b])
    if screen is None:
        return
    for name in dict.fromkeys(top + predicted):
        _forward(search, best[name])


def _forward(search: Search, single: CandidateFit) -> list[CandidateFit]:
    """Refit ``single`` with each of the :data:`N_PAIR_ADDITIONS` mechanisms the screening predicts
    to gain most when linearised at its fit; the pairs fitted. Not linearised where no such pair could
    keep a degree of freedom (:func:`~rotor_id.discrepancy.refit.degrees_left`: the four-mode paper data
    without a held-out mode, frequencies only): every refit it would start would not be made."""
    data, name = search.data, single.causes[0]
    others = [f for f in search.families if f != name]
    form = Term(name, single.forms[name]).form_of(data.rotor)
    fewest = fewest_free(data.rotor, others)
    if fewest is None or degrees_left(data, None, len(form.free) + fewest) < 1:
        return []
    base_name = data.model().parameter_names[0]
    held = {k: float(v) for k, v in form.fixed.items()}
    at = {**held, **{k: v for k, v in single.estimates.items() if k != base_name}}
    forward = search.linearised(("forward", single.key), lambda: LinearScreen(
        data.model(search.families), data.measured, data.shapes, data.shape_sigma, single.estimates[base_name],
        data.rotor, places=data.places, at=at, solves=data.solves))
    out = []
    for other, pred in screen_families(forward, data.rotor, others)[:N_PAIR_ADDITIONS]:
        terms = (Term(name, single.forms[name]),) + pred.terms
        got = search.fit(CandidateSpec(terms), [{**pred.start, **single.estimates}], good_below=single.chi2)
        if got is not None:
            out.append(got)
    return out
