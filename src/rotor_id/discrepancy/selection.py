"""The search and the decision of one diagnosis, on one data set (the whole data or one fold).

1. **Base fit**, noise test: consistent when its upper-tail probability is at least
   :data:`~rotor_id.discrepancy.statistics.ALPHA`. On a rotor file with an ``[uncertainty]``
   table the base is also tested with the drawing free within that table (a normal prior per
   path, :func:`~rotor_id.discrepancy.tolerance.tolerance_prior_test`); where that passes, the
   verdict is consistent unless the chosen cause (step 4, no mode set aside) beats that base by the
   likelihood-ratio test with the same prior (:func:`~rotor_id.discrepancy.tolerance.candidate_lrt`):
   a misfit the drawing's tolerances explain is no discrepancy.
2. **Screening** of every mechanism form (:mod:`rotor_id.discrepancy.screening`); the families
   it ranks first, or predicts a clear gain for, are **refitted in every form**; a form that frees a
   lost zone's length and centre also from a small zone at each end plate (:data:`END_PLATE_STARTS`).
3. **Spurious modes judged by their shapes**: with shapes, a measured mode whose shape matches
   a model mode at the base fit (MAC >= :data:`MAC_BENDING`) is a bending mode and is never set
   aside; a mode without shape rows while others have them is a prime suspect. Without shapes
   every mode may be set aside. Each allowed mode is refitted set aside alone, and — where that
   is significant or the mode is a prime suspect — **together with each single mechanism**
   screened at that optimum (the others re-paired by MAC where they have shapes). A mode whose
   shape gives no evidence (frequencies only, or no shape rows) is set aside only while no single
   mechanism counts; the selection says which rule let it be set aside (``spurious_rule``).
4. **Decision**: a candidate counts (:meth:`~rotor_id.discrepancy.search.Search.counts`) if it
   beats the base by a likelihood-ratio test (:func:`~rotor_id.discrepancy.statistics.lrt_p_value`,
   chi-bar-square for parameters whose neutral value is on a bound), passes the noise test itself
   and names no geometry error within the rotor file's ``[uncertainty]`` tolerances
   (:mod:`~rotor_id.discrepancy.tolerance`: reported in ``within_tolerance``, decided on as if not
   fitted); a double must also beat each of its singles. Among those that count the lowest
   ``chi2 + 2 k`` (AIC) is chosen, searched in stages, each only when nothing counted before
   (parsimony): the screened singles and the prime suspects set aside (alone and with a
   mechanism); every single not yet refitted; the other allowed modes set aside; pairs of
   mechanisms (:mod:`~rotor_id.discrepancy.pairs`). With nothing counting the verdict is
   ``unexplained``, naming the ``closest`` candidate (the best noise-test probability).
5. **Alternatives**: every other cause set that also counts and whose AIC is within
   :data:`ALTERNATIVE_DELTA_AIC` of the chosen one's (AIC differences below 2: "substantial
   support", Burnham & Anderson 2002) — the data cannot tell them apart. Before alternatives are
   read, any family not refitted whose predicted gain is at least :data:`RIVAL_FRACTION` of the chosen one's achieved
   gain is refitted; when the chosen cause is a material property, the pair of the two best
   geometry errors is refitted too (a drawing wrong at both shaft ends looks like a stiffer
   steel). When a geometry error and a material property are both in the answer the notes say
   so: the data do not choose between them.
6. **Sides**: a one-sided mechanism on a mirror-symmetric rotor is named without its side unless
   the shapes tell the ends apart (:mod:`~rotor_id.discrepancy.sides`).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field, replace
from typing import Collection, Mapping, Sequence

import numpy as np

from ..errors import RotorIdError
from ..fit.single import EXTRA_PAIRING_MODES, fit_rotor
from ..modal.eigen import single_blas_thread
from ..modal.shapes import mode_macs
from ..models.extensions import EXTENSIONS
from .candidates import CandidateSpec, Term, kind_of
from .pairs import N_PAIR_FAMILIES, beats_parts, fit_pair, search_pairs
from .refit import REFIT_TOLERANCE, CandidateFit, DiagnosisData, candidate_fit, degrees_left, fewest_free, refit
from .screening import N_REFIT, RECALL_FRACTION, LinearScreen, Screen, Screened
from .search import N_FORMS, Search, lrt_vs, screen_families
from .sides import resolve_sides
from .tolerance import WITHIN_TOLERANCE_SD, ToleranceTest, candidate_lrt, tolerance_prior_test
from .statistics import ALPHA

__all__ = ["RIVAL_FRACTION", "MAC_BENDING", "MAC_SCAN_POINTS", "ALTERNATIVE_DELTA_AIC", "N_PAIR_FAMILIES", "N_FORMS", "N_SPURIOUS_REFIT",
           "Selection", "base_fit_of", "select", "lrt_vs"]

#: A measured shape matching a model mode at least this well (MAC) is a bending mode, never set aside.
MAC_BENDING = 0.9
#: Candidates whose AIC lies within this of the chosen one's are alternatives.
ALTERNATIVE_DELTA_AIC = 2.0
#: Before alternatives are read, a family not yet refitted is refitted when the screening predicts it
#: to gain at least this fraction of the chosen candidate's achieved gain (a core shifted by 0.9 % of
#: its length on 250IVP was predicted 111 against the 515 achieved by a lost contact zone, and explains
#: the data as well).
RIVAL_FRACTION = 0.2
#: With a significant set-aside mode, this many best-predicted mechanisms are refitted with it.
N_SPURIOUS_REFIT = 2
#: Values of the base parameter, evenly spaced over its fit-variable range, at which measured shapes
#: are compared with the model's to judge whether they are bending modes.
MAC_SCAN_POINTS = 7
#: Set-aside modes (beyond the prime suspects) searched together with mechanisms: the best this many.
N_SPURIOUS_LABELS = 2
#: A single whose form frees both a lost zone's length and its centre is refitted again from a small zone at
#: each end plate (stack fractions), the better fit kept: its refit stops at the first start that beats the
#: base, and the screening's start (a zone mid-stack) can stop far from a zone at an end. Found end to end on
#: 400IIP, contact lost from the left end plate at twice its 50 % power limit, frequencies only: the search's
#: lost zone stopped mid-stack at chi2 67 and 74 (the base 72 and 78), from an end plate 0.56 and 0.03.
END_PLATE_STARTS = ({"contact_lost_fraction": 0.1, "contact_lost_centre": 0.05},
                    {"contact_lost_fraction": 0.1, "contact_lost_centre": 0.95})


@dataclass(frozen=True, eq=False)
class Selection:
    """The outcome of :func:`select` on one data set.

    ``base_fit``: the base :class:`~rotor_id.fit.result.FitResult`; ``base``: it as a
    :class:`CandidateFit`; ``verdict``; ``chosen`` (``None`` when consistent or unexplained);
    ``causes``; ``alternatives`` ("+"-joined cause sets); ``closest`` (the best failing candidate
    when unexplained; ``closest_fit`` its fit); ``candidates``: every refit, lowest chi-square first; ``screening``: family
    -> best predicted chi-square drop, in screening order; ``notes``; ``within_tolerance``:
    (geometry cause, its fitted change in stated standard uncertainties) of each candidate that
    would have counted but lies within the drawing's tolerance (:mod:`~rotor_id.discrepancy.tolerance`),
    not named; ``sides``: (mechanism without its side, ``"undetermined"``) for each one-sided cause
    whose side the data cannot tell (:mod:`~rotor_id.discrepancy.sides`); ``spurious_rule``: why the
    chosen candidate's set-aside mode is no bending mode (``None`` when none is set aside);
    ``tolerance_test``: the base's noise test with the drawing free within its ``[uncertainty]``
    table (:func:`~rotor_id.discrepancy.tolerance.tolerance_prior_test`), made when the base fails
    the plain one on a rotor with the table; the verdict is ``consistent`` when it passes.
    """

    base_fit: object
    base: CandidateFit
    verdict: str
    chosen: CandidateFit | None
    causes: tuple[str, ...]
    alternatives: tuple[str, ...]
    closest: str | None
    candidates: tuple[CandidateFit, ...]
    screening: tuple[tuple[str, float], ...]
    spurious_allowed: tuple[int, ...]
    notes: tuple[str, ...] = field(default=())
    closest_fit: CandidateFit | None = None
    screen: object | None = None  # the screening's linearisation (a LinearScreen), None when consistent
    #: the further linearisations the search made (:attr:`~rotor_id.discrepancy.search.Search.made_screens`)
    screens: Mapping[tuple, object] = field(default_factory=dict)
    within_tolerance: tuple[tuple[str, float], ...] = ()
    sides: tuple[tuple[str, str], ...] = ()
    spurious_rule: str | None = None
    #: the base's noise test with the drawing free within its tolerances (None: no table, or the base passed)
    tolerance_test: ToleranceTest | None = None
    #: the candidates this selection refitted again from the end plates (:data:`END_PLATE_STARTS`)
    restarted: frozenset[str] = frozenset()


def _refitted(ranked: Sequence[tuple[str, Screened]]) -> list[str]:
    """Families refitted after screening: the best :data:`N_REFIT`, and any predicted to gain at
    least :data:`RECALL_FRACTION` of the best prediction."""
    if not ranked:
        return []
    best = ranked[0][1].predicted_drop
    return [name for i, (name, pred) in enumerate(ranked) if i < N_REFIT or pred.predicted_drop >= RECALL_FRACTION * best]


def _spurious_allowed(data: DiagnosisData, base_values: np.ndarray) -> tuple[tuple[int, ...], tuple[int, ...], dict[int, float]]:
    """(labels that may be set aside, prime suspects, best MAC per shaped label) by the shapes (module docstring).

    A measured shape is a bending mode's when it matches some model mode (MAC >= :data:`MAC_BENDING`)
    at the base fit or at any of :data:`MAC_SCAN_POINTS` values of the base parameter across its
    range: a spurious frequency distorts the base fit, and the shapes must not be judged only there.
    """
    labels = tuple(data.measured.labels)
    if data.shapes is None:
        return labels, (), {}
    shaped = [lab for lab in labels if lab in data.shapes.labels]
    prime = tuple(lab for lab in labels if lab not in data.shapes.labels)
    model = data.model()
    spec = model.parameters[0]
    scan = np.linspace(spec.to_internal(spec.lower), spec.to_internal(spec.upper), MAC_SCAN_POINTS)
    points = [np.asarray(base_values, float)] + [np.array([spec.from_internal(u)]) for u in scan]
    best = {lab: 0.0 for lab in shaped}
    for p in points:
        try:
            modes = data.modes(model, p, len(labels) + EXTRA_PAIRING_MODES)
        except RotorIdError:
            continue
        for lab in shaped:
            best[lab] = max(best[lab], float(np.max(mode_macs(modes, data.shapes, lab, undefined=np.nan))))
    allowed = list(prime) + [lab for lab in shaped if best[lab] < MAC_BENDING]
    return tuple(sorted(allowed)), prime, best


def base_fit_of(data: DiagnosisData, per_mode: bool):
    """The base fit (per-mode values only with ``per_mode``) and it as a CandidateFit."""
    res = fit_rotor(data.model(), data.measured, data.shapes, per_mode=per_mode, model_modes=data.model_modes,
                    shape_sigma=data.shape_sigma if data.shapes is not None else None, solve_cache=data.solves)
    return res, candidate_fit(data.model(), CandidateSpec(), res, [res.parameters[0]])


def select(data: DiagnosisData, families: Sequence[str], allow_spurious: bool, *, per_mode: bool = True,
           hints: Mapping[str, Mapping[str, float]] | None = None, screen: Screen | None = None,
           screens: Mapping[tuple, Screen] | None = None, alternatives: bool = True,
           refit_tolerance: float = REFIT_TOLERANCE, geometry_sigma_hz: Sequence[float] | None = None,
           restarted: Collection[str] = ()) -> Selection:
    """Search the candidates on ``data`` and decide (module docstring); ``per_mode``: the base fit
    computes its per-mode values (the report's; a held-out fold does without). A held-out fold
    (:mod:`~rotor_id.discrepancy.heldout`) passes ``hints`` (candidate key -> estimates, SI: each
    refit's first start), ``screen`` (the screening to use instead of one linearised at this
    data's base fit), ``screens`` (the further linearisations to use instead of making them, keyed
    as :meth:`~rotor_id.discrepancy.search.Search.linearised`) and ``alternatives=False`` (the
    alternatives are not read, so the pair of geometry errors refitted only for them is not
    refitted: nothing else of the selection depends on either); ``refit_tolerance``: every
    candidate refit's (a fold's is looser: :data:`~rotor_id.discrepancy.heldout.FOLD_REFIT_TOLERANCE`);
    ``geometry_sigma_hz``: the budget's geometry part inside the frequencies' sigma (Hz per mode),
    which the tolerance test (step 1) removes (``None``: none, e.g. a held-out fold, which is then
    conservative); ``restarted``: the candidates the whole data's selection restarted from the end plates
    (a fold's, with ``hints``: not restarted again, step 2). Every eigen-solve of the search runs with BLAS on one thread where the model
    is small (:func:`~rotor_id.modal.eigen.single_blas_thread`), the screening's as the fits'."""
    with single_blas_thread(data.model().n_dof):
        return _select(data, families, allow_spurious, per_mode, hints, screen, screens, alternatives, refit_tolerance,
                       geometry_sigma_hz, frozenset(restarted))


def _select(data: DiagnosisData, families: Sequence[str], allow_spurious: bool, per_mode: bool,
            hints: Mapping[str, Mapping[str, float]] | None, screen: Screen | None,
            screens: Mapping[tuple, Screen] | None, read_alternatives: bool, tolerance: float,
            geometry_sigma_hz: Sequence[float] | None, restarted: frozenset[str]) -> Selection:
    base_fit, base = base_fit_of(data, per_mode)
    if not (base.p_value < ALPHA):  # consistent, or untestable with dof 0
        notes = () if np.isfinite(base.p_value) else ("one mode per parameter: no degrees of freedom to test",)
        return Selection(base_fit, base, "consistent", None, (), (), None, (), (), (), notes)
    drawing = tolerance_prior_test(data, base_fit, geometry_sigma_hz)
    tolerated = drawing is not None and drawing.passes  # the drawing within its tolerances explains the misfit
    search = Search(data, base, families, hints, screens, tolerance, restarted)
    if screen is None and families:
        screen = LinearScreen(data.model(tuple(families)), data.measured, data.shapes, data.shape_sigma,
                              base_fit.value, data.rotor, places=data.places, solves=data.solves)
    ranked = screen_families(screen, data.rotor, families) if screen is not None else []
    for name in _refitted(ranked):
        search.family(name, screen)
    _restart_zones(search)
    allowed, prime, best_mac = (), (), {}
    if allow_spurious and len(data.measured) >= 3:
        allowed, prime, best_mac = _spurious_allowed(data, np.asarray(base.all_values))
        search.unevidenced = frozenset(allowed if data.shapes is None else prime)
        _spurious(search, [lab for lab in allowed if lab in prime], prime, families)
    chosen = _decide(search, pairs=False)
    if chosen is None:  # every single refitted before anything larger
        for name, _ in ranked:
            if name not in search.refitted_families:
                search.family(name, screen)
        _restart_zones(search)
        chosen = _decide(search, pairs=False)
    if chosen is None and allowed:  # the modes with shapes (or all, without shapes) set aside
        _spurious(search, [lab for lab in allowed if lab not in prime], (), families)
        chosen = _decide(search, pairs=False)
    if chosen is None:
        search_pairs(search, screen)
        chosen = _decide(search, pairs=True)
    if chosen is None and tolerated:
        return _within_drawing(base_fit, base, drawing, None)
    if chosen is None:
        return replace(_unexplained(search, base_fit, base, ranked, allowed, screen), tolerance_test=drawing)
    notes: list[str] = []
    _widen_for_alternatives(search, chosen, ranked, screen, read_alternatives)
    chosen = _same_size_best(search, chosen)  # a rival refitted only now may explain the data better
    chosen, form_note = _all_forms(search, chosen)
    notes.extend(form_note)
    if tolerated and not chosen.excluded_modes:  # a cause must explain what the drawing's tolerances cannot
        p_drawing = candidate_lrt(data, drawing, chosen)
        if not p_drawing < ALPHA:
            return _within_drawing(base_fit, base, drawing, (chosen.key, p_drawing))
        notes.append(_beats_drawing_note(chosen, p_drawing))
    alternatives = _alternatives(search, chosen) if read_alternatives else ()
    notes.extend(_kind_notes(chosen, alternatives))
    side = resolve_sides(search, chosen, alternatives, ALTERNATIVE_DELTA_AIC)
    chosen = side.chosen or chosen
    notes.extend(side.notes)
    notes.extend(_tolerated_notes(search))
    rule = _spurious_rule(data, chosen, prime, best_mac)
    notes.extend([f"set aside as no bending mode: {rule}"] if rule else [])
    return Selection(base_fit, base, "discrepancy", chosen, side.causes, side.alternatives, None, tuple(search.all()),
                     tuple((n, p.predicted_drop) for n, p in ranked), allowed, tuple(notes), screen=screen,
                     screens=dict(search.made_screens), within_tolerance=_tolerated(search), sides=side.sides,
                     spurious_rule=rule, tolerance_test=drawing, restarted=frozenset(search.restarted))


def _within_drawing(base_fit, base: CandidateFit, drawing: ToleranceTest, rival: tuple[str, float] | None) -> Selection:
    """The ``consistent`` :class:`Selection` of a misfit the drawing's tolerances explain (step 1); ``rival``:
    the chosen candidate and its likelihood-ratio p-value against that base (``None``: nothing counted)."""
    notes = [drawing.note()]
    if rival is not None:
        notes.append(f"the best candidate {rival[0]} does not beat it (likelihood-ratio p = {rival[1]:.3g})")
    return Selection(base_fit, base, "consistent", None, (), (), None, (), (), (), tuple(notes), tolerance_test=drawing)


def _unexplained(search: Search, base_fit, base: CandidateFit, ranked, allowed: tuple[int, ...],
                 screen: Screen | None) -> Selection:
    """The :class:`Selection` when no candidate counts: the closest one and why it is no cause."""
    notes = list(_tolerated_notes(search))
    fits = search.all()
    closest = max(fits, key=lambda c: (np.nan_to_num(c.p_value, nan=-1.0), -c.chi2)) if fits else None
    if closest is None:
        notes.append("no candidate brings the residuals within the noise")
    elif closest.key in search.tolerated:
        cause, sd = search.tolerated[closest.key]
        notes.append(f"the closest candidate {closest.key} passes the noise test (p = {closest.p_value:.3g}) "
                     f"but its {cause} change ({sd:.2g} sd) lies within the drawing's stated tolerance: no cause")
    else:
        notes.append(f"the closest candidate {closest.key} still fails the noise test (p = {closest.p_value:.3g})")
    return Selection(base_fit, base, "discrepancy", None, ("unexplained",), (),
                     "+".join(closest.causes) if closest is not None else None, tuple(fits),
                     tuple((n, p.predicted_drop) for n, p in ranked), allowed, tuple(notes), closest, screen,
                     dict(search.made_screens), within_tolerance=_tolerated(search),
                     restarted=frozenset(search.restarted))


def _tolerated(search: Search) -> tuple[tuple[str, float], ...]:
    """Each geometry cause tolerated (its smallest change in sd), the notes' and the report's."""
    out: dict[str, float] = {}
    for cause, sd in search.tolerated.values():
        out[cause] = min(sd, out.get(cause, np.inf))
    return tuple(sorted(out.items()))


def _tolerated_notes(search: Search) -> list[str]:
    return [f"{cause} would explain the data with a change of {sd:.2g} stated standard uncertainties, within "
            f"the drawing's tolerance (<= {WITHIN_TOLERANCE_SD:g} sd of its [uncertainty] table): not named as a cause"
            for cause, sd in _tolerated(search)]


def _spurious_rule(data: DiagnosisData, chosen: CandidateFit, prime: Sequence[int], best_mac: Mapping[int, float]) -> str | None:
    """Which rule let the chosen candidate's mode be set aside (module docstring, step 3)."""
    if not chosen.excluded_modes:
        return None
    label = chosen.excluded_modes[0]
    if data.shapes is None:
        return f"mode {label}: frequencies only, and no single mechanism explains the data"
    if label in prime:
        return f"mode {label}: no shape measured (the other modes have one), and no single mechanism explains the data"
    return f"mode {label}: its shape matches no model mode (best MAC {best_mac.get(label, 0.0):.2f} < {MAC_BENDING:g})"


def _spurious(search: Search, allowed: Sequence[int], prime: Sequence[int], families: Sequence[str]) -> None:
    """Refit each allowed mode set aside; then, for the prime suspects and the
    :data:`N_SPURIOUS_LABELS` best significant others, with the :data:`N_SPURIOUS_REFIT` mechanisms
    predicted best at that optimum (in their :data:`N_FORMS` best forms); not linearised where no
    mechanism could be refitted with the mode set aside (:func:`~rotor_id.discrepancy.refit.degrees_left`)."""
    data = search.data
    alone = {label: search.fit(CandidateSpec((), label), [{}]) for label in allowed}
    significant = sorted((lab for lab, c in alone.items() if c is not None and lab not in prime
                          and lrt_vs(c, search.base) < ALPHA), key=lambda lab: alone[lab].chi2)
    fewest = fewest_free(data.rotor, families)
    for label in list(prime) + significant[:N_SPURIOUS_LABELS]:
        if alone.get(label) is None or fewest is None or degrees_left(data, label, fewest) < 1:
            continue
        sub = data.without(label)
        screen = search.linearised(("spurious", label), lambda: LinearScreen(
            sub.model(tuple(families)), sub.measured, sub.shapes, sub.shape_sigma,
            alone[label].estimates[data.model().parameter_names[0]], data.rotor, places=sub.places, solves=sub.solves))
        for name, _ in screen_families(screen, data.rotor, families)[:N_SPURIOUS_REFIT]:
            search.family(name, screen, excluded=label, nested=alone[label])


def _beats_drawing_note(chosen: CandidateFit, p_value: float) -> str:
    return (f"{chosen.key} beats the base model with the drawing free within its [uncertainty] table "
            f"(which alone passes the noise test): likelihood-ratio p = {p_value:.3g}")


def _restart_zones(search: Search) -> None:
    """Refit each single (no mode set aside) whose form frees every parameter of :data:`END_PLATE_STARTS`
    from those starts too, keeping the better fit; not one already restarted (:attr:`Search.restarted`),
    nor one the whole data's selection restarted (:attr:`Search.restarted_before`, a fold's: its first
    start, the whole data's estimates, is already the better of those restarts' fit and the first)."""
    names = set(END_PLATE_STARTS[0])
    for key, c in list(search.fits.items()):
        if (key in search.restarted or key in search.restarted_before or c.excluded_modes or len(c.forms) != 1
                or not names <= set(c.estimates)):
            continue
        search.restarted.add(key)
        (name, form), = c.forms.items()
        got = refit(search.data, CandidateSpec((Term(name, form),)), [dict(s) for s in END_PLATE_STARTS],
                    tolerance=search.tolerance, library=search.families)  # on the search's library model
        if got is not None and got.chi2 < c.chi2:
            search.fits[key] = got


def _decide(search: Search, *, pairs: bool) -> CandidateFit | None:
    """The chosen candidate: the best-AIC counting single, else (a set-aside mode with a mechanism,
    and with ``pairs`` also two mechanisms) the best-AIC counting double."""
    singles = [c for c in search.fits.values() if len(c.causes) == 1 and search.counts(c)]
    if singles:
        return min(singles, key=lambda c: c.aic)
    doubles = [c for c in search.fits.values() if len(c.causes) == 2 and (pairs or c.excluded_modes)
               and search.counts(c) and beats_parts(search, c)]
    return min(doubles, key=lambda c: c.aic) if doubles else None


def _same_size_best(search: Search, chosen: CandidateFit) -> CandidateFit:
    """The best-AIC counting candidate with as many causes as ``chosen`` (a double must beat its parts)."""
    same = [c for c in search.fits.values() if len(c.causes) == len(chosen.causes) and search.counts(c)
            and (len(c.causes) == 1 or beats_parts(search, c))]
    return min(same + [chosen], key=lambda c: c.aic)


def _all_forms(search: Search, chosen: CandidateFit) -> tuple[CandidateFit, list[str]]:
    """Refit the chosen mechanisms in every form of their families; the best-AIC form is kept and the
    forms within :data:`ALTERNATIVE_DELTA_AIC` of it are named in a note (the data cannot tell them apart)."""
    excluded = chosen.excluded_modes[0] if chosen.excluded_modes else None
    names = [c for c in chosen.causes if c in EXTENSIONS]
    families = {n: EXTENSIONS[n].family(search.data.rotor) for n in names}
    for combo in itertools.product(*(list(f) for f in families.values())):
        terms = tuple(Term(n, f) for n, f in zip(names, combo))
        search.fit(CandidateSpec(terms, excluded), [dict(chosen.estimates)])
    same = [c for c in search.fits.values() if c.causes == chosen.causes and c.excluded_modes == chosen.excluded_modes
            and search.counts(c)]
    best = min(same, key=lambda c: c.aic) if same else chosen
    close = sorted({c.key for c in same if c is not best and c.aic <= best.aic + ALTERNATIVE_DELTA_AIC})
    if not close:
        return best, []
    return best, [f"forms the data cannot tell apart from {best.key}: {', '.join(close)}"]


def _widen_for_alternatives(search: Search, chosen: CandidateFit, ranked, screen, geometry_pair: bool = True) -> None:
    """Refit what could rival the chosen candidate before alternatives are read (module docstring);
    the pair of geometry errors (an alternative only) with ``geometry_pair``."""
    gain = search.base.chi2 - chosen.chi2
    for name, pred in ranked:
        if name not in search.refitted_families and pred.predicted_drop >= RIVAL_FRACTION * gain:
            search.family(name, screen)
    if geometry_pair and len(chosen.causes) == 1 and kind_of(chosen.causes[0]) == "material":
        geometry = [c for c in search.all() if len(c.causes) == 1 and kind_of(c.causes[0]) == "geometry"]
        best: dict[str, CandidateFit] = {}
        for c in geometry:
            best.setdefault(c.causes[0], c)
        if len(best) >= 2:
            a, b = list(best.values())[:2]
            fit_pair(search, a, b)


def _alternatives(search: Search, chosen: CandidateFit) -> tuple[str, ...]:
    """Other cause sets of the chosen one's size that count and are within the AIC margin; for a
    material single, also a pair of geometry errors (module docstring)."""
    material_single = len(chosen.causes) == 1 and kind_of(chosen.causes[0]) == "material"
    out: dict[tuple[str, ...], CandidateFit] = {}
    for c in search.all():
        if c.causes == chosen.causes or set(chosen.causes) <= set(c.causes):
            continue
        same_size = len(c.causes) == len(chosen.causes)
        geometry_pair = material_single and len(c.causes) == 2 and all(kind_of(x) == "geometry" for x in c.causes)
        if not (same_size or geometry_pair):
            continue
        if not search.counts(c) or c.aic > chosen.aic + ALTERNATIVE_DELTA_AIC:
            continue
        if len(c.causes) == 2 and not beats_parts(search, c):
            continue
        out.setdefault(c.causes, c)
    return tuple("+".join(k) for k in out)


def _kind_notes(chosen: CandidateFit, alternatives: Sequence[str]) -> list[str]:
    kinds = {kind_of(x) for x in chosen.causes}
    alt_kinds = {kind_of(x) for a in alternatives for x in a.split("+")}
    if ("geometry" in kinds and "material" in alt_kinds) or ("material" in kinds and "geometry" in alt_kinds):
        return ["a geometry error of the drawing and a material property explain the data equally well "
                f"({'+'.join(chosen.causes)} vs {', '.join(alternatives)}): the data do not choose between them"]
    return []
