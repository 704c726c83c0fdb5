"""The search of a one-variable range for every local minimum of a sum of squares.

Used by :mod:`rotor_id.fit.engine` for fits of one parameter (its docstring states the
method); plain functions over plain arrays: ``fun(u) -> (residuals, d residuals / du)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

__all__ = ["search_1d", "XTOL", "MAX_SEARCH_EVALUATIONS", "COMPETING_DELTA_CHI2", "SAFEGUARD", "MIN_HIDDEN_WIDTH",
           "FTOL", "OVERSHOOT", "TRUST_FRACTION"]

#: A one-variable minimum has converged when the surrogate's minimum lies within this fraction
#: of the range of an evaluated point (1e-9 of 9 decades of Kc: 2e-9 relative in the value).
XTOL = 1e-9
#: Exact evaluations the one-variable search may spend before it reports "not converged".
MAX_SEARCH_EVALUATIONS = 60
#: A second local minimum competes when its chi-square exceeds the best by less than
#: this (the 95 % quantile of chi-square with 1 degree of freedom), times the
#: reduced chi-square when the uncertainty basis is "residual".
COMPETING_DELTA_CHI2 = 3.841
#: Two local minima closer than this fraction of the range are one.
_DISTINCT = 1e-5


def _hermite(t: np.ndarray, h: float, ra, rb, ja, jb) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cubic Hermite values, first and second u-derivatives at ``t`` in [0, 1]: each (len(t), n)."""
    t = t[:, None]
    t2, t3 = t * t, t * t * t
    val = (2 * t3 - 3 * t2 + 1) * ra + (t3 - 2 * t2 + t) * h * ja + (-2 * t3 + 3 * t2) * rb + (t3 - t2) * h * jb
    d1 = ((6 * t2 - 6 * t) * ra + (3 * t2 - 4 * t + 1) * h * ja + (-6 * t2 + 6 * t) * rb + (3 * t2 - 2 * t) * h * jb) / h
    d2 = ((12 * t - 6) * ra + (6 * t - 4) * h * ja + (-12 * t + 6) * rb + (6 * t - 2) * h * jb) / (h * h)
    return val, d1, d2


_T_SAMPLES = np.linspace(0.0, 1.0, 65)
#: The Hermite cubic's coefficients (ascending powers of t) from (r_a, h r'_a, r_b, h r'_b).
_HERMITE = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [-3.0, -2.0, 3.0, -1.0], [2.0, 1.0, -2.0, 1.0]])
#: Powers 0..5 of the sample points: the surrogate's slope there is one product with its coefficients.
_SAMPLE_POWERS = _T_SAMPLES[:, None] ** np.arange(6)
_POWER_SUM = (np.arange(4)[:, None] + np.arange(4)[None, :]).ravel()  # power of t of each product coef[i] coef[j]
_D1 = np.arange(1, 7, dtype=float)
_D2 = np.arange(1, 6, dtype=float)


def _horner(c, x):
    """sum c[k] x^k by Horner's rule (the operations of ``numpy.polynomial.polynomial.polyval``); ``x`` a float or an array."""
    v = c[-1] + x * 0.0
    for a in c[-2::-1]:
        v = a + v * x
    return v


def _hermite_value(x: float, h: float, ra, rb, ja, jb) -> np.ndarray:
    """The cubic Hermite values at one ``x`` in [0, 1] (the first output of :func:`_hermite`), shape (n,)."""
    t2, t3 = x * x, x * x * x
    return (2 * t3 - 3 * t2 + 1) * ra + (t3 - 2 * t2 + x) * h * ja + (-2 * t3 + 3 * t2) * rb + (t3 - t2) * h * jb


def _surrogate_minima(a: float, b: float, pa, pb) -> list[float]:
    """Local minima of the Hermite surrogate chi-square strictly inside (a, b), lowest first.

    Each residual's Hermite cubic in t = (u - a)/h has coefficients (c0, c1, c2, c3); the
    surrogate chi-square is then the degree-6 polynomial sum_i (c_i(t))^2, whose minima are
    the sign changes (- to +) of its derivative, found on :data:`_T_SAMPLES` and refined by
    Newton (a dip narrower than 1/64 of the interval is not resolved).
    """
    (ra, ja), (rb, jb) = pa, pb
    h = b - a
    coef = _HERMITE @ np.array([ra, h * ja, rb, h * jb])  # (4, n)
    chi = np.bincount(_POWER_SUM, weights=(coef @ coef.T).ravel(), minlength=7)  # ascending powers of t
    d1 = chi[1:] * _D1
    d2 = d1[1:] * _D2
    g = _SAMPLE_POWERS @ d1
    found = np.flatnonzero((g[:-1] < 0.0) & (g[1:] >= 0.0))  # slope - to +: a minimum in between
    if not found.size:
        return []
    chi_c, d1_c, d2_c = chi.tolist(), d1.tolist(), d2.tolist()
    out = []
    for i in found.tolist():
        lo_t, hi_t = float(_T_SAMPLES[i]), float(_T_SAMPLES[i + 1])
        x = lo_t - float(g[i]) * (hi_t - lo_t) / float(g[i + 1] - g[i])
        for _ in range(4):  # Newton on the derivative, kept in the sample interval
            x = min(max(x - _horner(d1_c, x) / max(_horner(d2_c, x), 1e-300), lo_t), hi_t)
        if 0.0 < x < 1.0:
            out.append((_horner(chi_c, x), a + x * h))
    return [u for _, u in sorted(out)]


def search_1d(fun: Callable[[float], tuple[np.ndarray, np.ndarray]], lo: float, hi: float, start: float | None, *,
              xtol: float = XTOL, max_evaluations: int = MAX_SEARCH_EVALUATIONS,
              margin: Callable[[float], float] = lambda best: COMPETING_DELTA_CHI2,
              ) -> tuple[list[tuple[float, bool]], dict[float, tuple[np.ndarray, np.ndarray]]]:
    """Every local minimum of ``sum fun(u)[0]**2`` on [lo, hi] (see the module docstring).

    ``fun(u)`` returns the residuals (n,) and their u-derivatives (n,) at ``u``. Returns the
    minima as ``(u, converged)`` (evaluated points, best first) and every evaluated point's
    ``(r, dr/du)``. ``xtol`` is absolute (in u). A minimum not converged within
    ``max_evaluations`` is returned as its best evaluated point with ``converged`` False.

    Each interval between neighbouring evaluated points is examined: first the lower bound
    of the chi-square on it from the residuals that are monotone there (their slopes at both
    ends share a sign, so each stays between its end values; one changing sign contributes 0);
    if that bound exceeds the best chi-square so far plus ``margin(best)``, no minimum that could
    compete with the best lies inside and the interval is settled; so is an interval on which
    every residual is monotone, keeps its sign and pulls the same way (:func:`_one_signed_slope`:
    outside every mode's own root the chi-square's slope keeps one sign). Otherwise the exact slopes
    of the chi-square at its ends bracket a minimum when they point inwards; else the Hermite
    surrogate says whether a minimum hides inside; where it sees none and has not proven
    itself on the interval (:data:`TRUST_FRACTION`), the interval is split at its middle,
    down to :data:`MIN_HIDDEN_WIDTH` of the range. The next point is the surrogate's minimum,
    kept at least :data:`SAFEGUARD` of the interval away from its worse end (so a poor surrogate
    cannot creep along one end: where it still sees a dip next to such a probe, outside a
    bracket, the dip is taken for the plateau it is and the interval settled); intervals shorter
    than :data:`MIN_HIDDEN_WIDTH` of the range are not searched for hidden minima.
    """
    state = _SearchState(fun=fun, lo=lo, hi=hi)
    for u in (lo, hi) if start is None else (lo, start, hi):
        state.evaluate(u)
    min_hidden = MIN_HIDDEN_WIDTH * (hi - lo)
    points = state.points
    while True:
        us = sorted(points)
        best = min(_chi2(p) for p in points.values())
        minima, wanted = _scan_intervals(state, us, xtol=xtol, min_hidden=min_hidden, threshold=best + margin(best))
        wanted = _bracketed_first(wanted, points)
        if not wanted:
            return _distinct(minima + _settled_minima(us, points, state.settled, xtol), points, hi - lo), points
        if len(points) + len(wanted) > max_evaluations:
            unconverged = [(min(points, key=lambda p: abs(p - m)), False) for m, _ in wanted]
            found = minima + _settled_minima(us, points, state.settled, xtol) + unconverged
            return _distinct(found, points, hi - lo), points
        for m, parent in wanted:
            state.evaluate(m, parent=parent, tolerance=TRUST_FRACTION * margin(best))


@dataclass
class _SearchState:
    """What one search has learnt: the evaluated points and what is known of the intervals between them."""

    fun: Callable[[float], tuple[np.ndarray, np.ndarray]]
    lo: float
    hi: float
    #: every evaluated point: u -> (residuals, d residuals / du)
    points: dict[float, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)
    #: intervals known to hold no unconverged minimum
    settled: set[tuple[float, float]] = field(default_factory=set)
    #: intervals whose parent's surrogate predicted their new end well
    trusted: set[tuple[float, float]] = field(default_factory=set)
    #: points placed a safeguard's distance from an interval's worse end
    probed: set[float] = field(default_factory=set)
    #: the surrogate's minima on each examined interval (a, b): its end points never change within a search
    surrogates: dict[tuple[float, float], list[float]] = field(default_factory=dict)

    def evaluate(self, u: float, *, parent: tuple[float, float] | None = None, tolerance: float = 0.0) -> None:
        """Evaluate ``fun`` at ``u`` (clipped to the range; once per point); with the ``parent`` interval
        it was placed in, trust both halves when the parent's surrogate predicted its chi-square within
        ``tolerance``."""
        u = float(min(max(u, self.lo), self.hi))
        if u in self.points:
            return
        self.points[u] = _Point(*self.fun(u))
        if parent is not None:
            a, b = parent
            (ra, ja), (rb, jb) = self.points[a], self.points[b]
            pred = _hermite_value((u - a) / (b - a), b - a, ra, rb, ja, jb)
            if abs(float(pred @ pred) - _chi2(self.points[u])) <= tolerance:
                self.trusted.update({(a, u), (u, b)})


def _end_minima(us: list[float], points) -> list[tuple[float, bool]]:
    """The bounds where the exact slope of the chi-square points into the range: minima there."""
    out = []
    if _slope(points[us[0]]) >= 0.0:
        out.append((us[0], True))
    if _slope(points[us[-1]]) <= 0.0:
        out.append((us[-1], True))
    return out


def _scan_intervals(state: _SearchState, us: list[float], *, xtol: float, min_hidden: float, threshold: float
                    ) -> tuple[list[tuple[float, bool]], list[tuple[float, tuple[float, float]]]]:
    """One pass over the unsettled intervals between the sorted evaluated points ``us``.

    Returns the converged minima found (the bounds' included) and the points wanted next, each with
    the interval it lies in; settles (in ``state``) the intervals that need no further point.
    """
    points = state.points
    minima = _end_minima(us, points)
    wanted: list[tuple[float, tuple[float, float]]] = []
    for k, (a, b) in enumerate(zip(us[:-1], us[1:])):
        if (a, b) in state.settled:
            continue
        outer = {a: us[k - 1] if k > 0 else None, b: us[k + 2] if k + 2 < len(us) else None}
        found, x = _examine(a, b, points=points, xtol=xtol, min_hidden=min_hidden, threshold=threshold,
                            trusted=(a, b) in state.trusted, outer=outer, probed=state.probed,
                            surrogates=state.surrogates)
        if found is not None:
            minima.append((found, True))
        if x is None:
            state.settled.add((a, b))
        else:
            wanted.append((x, (a, b)))
    return minima, wanted


def _bracketed_first(wanted, points):
    """Only the wanted points inside brackets (slopes pointing inwards) when there are any, else all.

    Bracketed minima first: once they have converged the best chi-square is lowest, and the
    lower bound settles most of the intervals that might hide another one.
    """
    bracketed = [w for w in wanted if _slope(points[w[1][0]]) < 0.0 < _slope(points[w[1][1]])]
    return bracketed or wanted


#: A new point keeps at least this fraction of its interval from the interval's worse end.
SAFEGUARD = 0.1
#: Intervals shorter than this fraction of the range are not searched for hidden minima.
MIN_HIDDEN_WIDTH = 1e-3
#: A minimum has converged when the surrogate promises less than this relative decrease of the
#: chi-square (as the former least_squares ftol): the value is then known to about
#: sqrt(2 FTOL (1 + chi2)) standard errors, 1e-5 of one for chi2 near 1, far inside its interval.
FTOL = 1e-10
#: A step from the best end of an interval goes this fraction past the surrogate's minimum.
OVERSHOOT = 0.2
#: A surrogate has proven itself on an interval when it predicted the chi-square at the point
#: added inside it to within this fraction of the competing margin; the two new intervals are
#: then trusted (no hidden minimum where their surrogate shows none).
TRUST_FRACTION = 0.25


class _Point(tuple):
    """An evaluated point's ``(residuals, d residuals / du)``, with ``chi2`` and ``slope`` (= chi2' / 2) computed once."""

    chi2: float
    slope: float

    def __new__(cls, r: np.ndarray, j: np.ndarray) -> "_Point":
        point = super().__new__(cls, (r, j))
        point.chi2, point.slope = float(r @ r), float(j @ r)
        return point


def _slope(p: _Point) -> float:
    return p.slope


def _chi2(p: _Point) -> float:
    return p.chi2


def _lower_bound(pa, pb) -> float:
    """A lower bound of the chi-square on [a, b] from the residuals monotone there (the others count 0)."""
    (ra, ja), (rb, jb) = pa, pb
    monotone = (ja * jb > 0) & (ra * rb > 0)
    return float(np.minimum(ra * ra, rb * rb) @ monotone)


def _one_signed_slope(pa, pb) -> bool:
    """Whether the chi-square's slope keeps one sign on [a, b], so that no minimum lies inside.

    So when every residual is monotone there (its slopes at both ends share a sign: the
    premise of :func:`_lower_bound`), keeps its sign (no mode's own root inside) and pulls
    the same way as all the others (every r_i r_i' of one sign): then each r_i r_i' keeps
    that sign on the whole interval, and so does chi2' = 2 sum r_i r_i'. Intervals outside
    all per-mode roots are settled so; between two modes' roots, where a second minimum can
    hide, the residuals pull apart and the test does not apply.
    """
    (ra, ja), (rb, jb) = pa, pb
    if not np.minimum(ja * jb, ra * rb).min() > 0.0:  # (NaN: not shown monotone)
        return False
    pull = ra * ja
    return bool(pull.min() > 0.0 or pull.max() < 0.0)


def _negligible_gain(a: float, b: float, pa, pb, p: float, x: float) -> bool:
    """Whether the surrogate on [a, b] predicts at ``x`` a chi-square below that at ``p`` by at most FTOL x (1 + chi2)."""
    (ra, ja), (rb, jb) = pa, pb
    v = _hermite_value((x - a) / (b - a), b - a, ra, rb, ja, jb)
    c_p = _chi2(pa if p == a else pb)
    return c_p - float(v @ v) <= FTOL * (1.0 + c_p)


def _local_minimum(p: float, q: float, points) -> float | None:
    """The minimum nearest ``p`` of the Hermite surrogate through the close points ``p`` and ``q``, extrapolated past ``p``."""
    a, b = (p, q) if p < q else (q, p)
    (ra, ja), (rb, jb) = points[a], points[b]
    h = b - a
    x = (p - a) / h
    for _ in range(12):  # Newton on the surrogate chi-square
        v, d1, d2 = _hermite(np.array([x]), h, ra, rb, ja, jb)
        g = float(v[0] @ d1[0])
        hess = float(d1[0] @ d1[0] + v[0] @ d2[0])
        if not hess > 0:
            return None
        step = -g / hess / h
        x += step
        if abs(step) < 1e-15:
            break
    return a + x * h


def _examine(a: float, b: float, *, points, xtol: float, min_hidden: float, threshold: float, trusted: bool,
             outer: dict, probed: set, surrogates: dict) -> tuple[float | None, float | None]:
    """``(converged minimum at a or b or None, next point to evaluate or None)`` for the interval (a, b).

    ``outer[a]``, ``outer[b]``: the evaluated point beyond each end (or None). ``surrogates``: the
    search's surrogate minima by interval (:attr:`_SearchState.surrogates`), filled here.
    """
    pa, pb = points[a], points[b]
    if _lower_bound(pa, pb) > threshold or _one_signed_slope(pa, pb):
        return None, None
    ga, gb = _slope(pa), _slope(pb)
    bracket = ga < 0.0 < gb
    if not bracket and b - a < min_hidden:
        return None, None
    if (a, b) not in surrogates:
        surrogates[(a, b)] = _surrogate_minima(a, b, pa, pb)
    cands = surrogates[(a, b)]
    if not cands:
        if not bracket:
            # the surrogate sees nothing: believed if it has proven itself here, else looked at
            return None, (None if trusted else 0.5 * (a + b))
        cands = [a if _chi2(pa) <= _chi2(pb) else b]
    best_end, worse_end = (a, b) if _chi2(pa) <= _chi2(pb) else (b, a)
    # the lowest surrogate minimum is refined; further ones come back once it has been evaluated
    x = cands[0]
    near = a if x - a <= b - x else b
    if abs(x - near) <= xtol or _negligible_gain(a, b, pa, pb, near, x):
        return near, None
    h = b - a
    inward = 1.0 if best_end == a else -1.0
    if abs(x - worse_end) < SAFEGUARD * h:
        if worse_end in probed and not bracket:
            return None, None  # the surrogate keeps seeing a dip at an end already probed: a plateau, not a minimum
        x = worse_end - inward * SAFEGUARD * h
        probed.add(x)
    elif abs(x - best_end) < SAFEGUARD * h and h > min_hidden:
        q = outer[best_end]
        if q is not None and abs(q - best_end) < SAFEGUARD * h:
            # the best end has a close neighbour outside: the surrogate through those two is far more accurate
            local = _local_minimum(best_end, q, points)
            if local is not None and 0.0 < (local - best_end) * inward < SAFEGUARD * h:
                lo_q, hi_q = min(best_end, q), max(best_end, q)
                done = abs(local - best_end) <= xtol or _negligible_gain(lo_q, hi_q, points[lo_q], points[hi_q],
                                                                          best_end, local)
                return (best_end, None) if done else (None, local)
        # close to the best end: trusted only where the Gauss-Newton step from it agrees
        r, j = pa if best_end == a else pb
        jj = float(j @ j)
        gn = -float(j @ r) / jj if jj > 0 else math.inf
        d = (x - best_end) * inward
        if not (gn * inward > 0 and 1.0 / 3.0 <= d / (gn * inward) <= 3.0):
            x = best_end + inward * SAFEGUARD * h
        else:  # step a little past the estimate, so that the next interval brackets the minimum tightly
            x = best_end + inward * min((1.0 + OVERSHOOT) * d, SAFEGUARD * h)
    return None, x


def _settled_minima(us, points, settled, xtol) -> list[tuple[float, bool]]:
    """Interior evaluated points where the chi-square is lower than at both neighbours and both intervals settled."""
    out = []
    for k in range(1, len(us) - 1):
        a, p, b = us[k - 1], us[k], us[k + 1]
        if (a, p) in settled and (p, b) in settled and _chi2(points[p]) <= min(_chi2(points[a]), _chi2(points[b])):
            out.append((p, True))
    return out


def _distinct(minima, points, span) -> list[tuple[float, bool]]:
    out: list[tuple[float, bool]] = []
    for u, ok in sorted(minima, key=lambda m: float(points[m[0]][0] @ points[m[0]][0])):
        if all(abs(u - v) > _DISTINCT * span for v, _ in out):
            out.append((u, ok))
    return out
