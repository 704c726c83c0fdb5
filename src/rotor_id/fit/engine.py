"""The one fit engine: stacked weighted residuals, the search of the range, the local refinement.

Every fit in the package (one rotor: :func:`~rotor_id.fit.fit_rotor`; several
rotors: :func:`~rotor_id.fit.calibrate`; the diagnosis's candidate refits; the
paper's joint extended study) is a :class:`FitProblem`: residual blocks
(:mod:`rotor_id.fit.blocks`) stacked over shared fit variables ``u`` within
bounds, minimised by :func:`minimise`, summarised by :func:`summarise`.

**One fit variable** (:func:`search_1d`). The cost
``chi2(u) = sum r(u)^2`` can have several local minima, so the whole range is
searched, with exact values *and slopes* of every residual at every point
(one eigen-solve per point gives both). The residuals between evaluated
points are interpolated by cubic Hermite polynomials (each residual its own,
from its values and slopes at both ends: error O(h^4) in the spacing h) and
every local minimum of that surrogate chi-square is evaluated exactly; the
points so added refine the surrogate where minima are. A minimum has
converged when the surrogate's minimum lies within :data:`XTOL` (of the
range) of an evaluated point, or promises a decrease below :data:`FTOL` of
its chi-square; that point's exact residuals and Jacobian are reported. The search starts from both bounds (and a start value when the
caller gives one), so a minimum on a bound is found as one (exact slope
pointing out of the range). Intervals that cannot hold a minimum competing
with the best (a lower bound of the chi-square from the residuals monotone
on them) are not searched; see :func:`search_1d` for the rules.
The surrogate interpolates the residuals, not the chi-square, which keeps a
second minimum visible where two residuals pull apart (two modes wanting
different values: :data:`rotor_id.fit.result.FLAGS` ``multimodal``).
With monotone residuals (each frequency rises or falls with the
parameter, as stiffness and mass parameters make it) every stationary point
lies between the smallest and the largest per-mode root, which the end
points bracket.

**Several fit variables**: ``scipy.optimize.least_squares`` (trust-region
reflective, exact Jacobian) from each start.

A refiner other than the default can be given (the IPOPT path of
:func:`~rotor_id.fit.fit_rotor`): the one-variable search then stops at
:data:`BRACKET_TOL` and hands each minimum to it.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np
import numpy.polynomial.polynomial as P
import scipy.optimize
import scipy.stats

from ..errors import RotorIdError, SolverError
from ..models.base import Parameter as ParameterSpec
from .blocks import ResidualBlock
from .evaluation import from_fit_variable, to_fit_variable

__all__ = [
    "FitProblem",
    "Minimum",
    "Outcome",
    "Estimate",
    "minimise",
    "summarise",
    "search_1d",
    "bound_side",
    "XTOL",
    "BRACKET_TOL",
    "MAX_SEARCH_EVALUATIONS",
    "BOUND_TOLERANCE",
    "COMPETING_DELTA_CHI2",
    "TRF_TOLERANCE",
]

#: A one-variable minimum has converged when the surrogate's minimum lies within this fraction
#: of the range of an evaluated point (1e-9 of 9 decades of Kc: 2e-9 relative in the value).
XTOL = 1e-9
#: The coarser tolerance at which the search hands a minimum to another refiner (IPOPT), as a
#: fraction of the range. IPOPT with its finite-difference Hessian was measured to converge
#: badly from starts already near the optimum (250IVP, equivalent model: "Solved_To_Acceptable_Level"
#: after 430 to 725 evaluations from 5 % and 1 % of the range, "Solve_Succeeded" after 73 from
#: 15 %), so it starts from a bracket about as coarse as the former 7-point grid's.
BRACKET_TOL = 0.15
#: Exact evaluations the one-variable search may spend before it reports "not converged".
MAX_SEARCH_EVALUATIONS = 60
#: An optimum within this fraction of the fit-variable range from a bound sits on it.
BOUND_TOLERANCE = 1e-6
#: A second local minimum competes when its chi-square exceeds the best by less than
#: this (the 95 % quantile of chi-square with 1 degree of freedom), times the
#: reduced chi-square when the uncertainty basis is "residual".
COMPETING_DELTA_CHI2 = 3.841
#: xtol, ftol and gtol of scipy's least_squares for several fit variables.
TRF_TOLERANCE = 1e-10
#: Two local minima closer than this fraction of the range are one.
_DISTINCT = 1e-5


# =================================================================== the problem
@dataclass(frozen=True, eq=False)
class FitProblem:
    """Residual blocks stacked over shared fit variables.

    ``specs``: the varied parameters (model :class:`~rotor_id.models.base.Parameter`), in the
    order of ``u``; ``lower``, ``upper``: bounds of the fit variables, shape (k,).
    """

    blocks: tuple[ResidualBlock, ...]
    specs: tuple[ParameterSpec, ...]
    lower: np.ndarray
    upper: np.ndarray

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.specs)

    @property
    def size(self) -> int:
        return sum(b.size for b in self.blocks)

    @property
    def evaluations(self) -> int:
        """Eigen-solves so far, each evaluator (model) counted once however many blocks share it."""
        seen = {id(b.evaluator): b.evaluator for b in self.blocks}
        return sum(ev.evaluations for ev in seen.values())

    def residual(self, u: np.ndarray) -> np.ndarray:
        """Stacked weighted residuals, shape (size,)."""
        return np.concatenate([b.residual(u) for b in self.blocks])

    def jacobian(self, u: np.ndarray) -> np.ndarray:
        """Stacked Jacobian, shape (size, k)."""
        return np.vstack([b.jacobian(u) for b in self.blocks])

    def chi2(self, u: np.ndarray) -> float:
        r = self.residual(u)
        return float(r @ r)

    def chi2_by_block(self, u: np.ndarray) -> dict[str, float]:
        return {b.name: float(np.sum(b.residual(u) ** 2)) for b in self.blocks}

    def mean_abs_error_pct(self, u: np.ndarray) -> float:
        """The paper's criterion over every frequency block's modes, percent."""
        errs = [b.relative_errors(u) for b in self.blocks if hasattr(b, "relative_errors")]
        return float(np.mean(np.abs(np.concatenate(errs))) * 100.0) if errs else float("nan")

    def values(self, u: np.ndarray) -> np.ndarray:
        """Parameter values (SI) of the varied parameters at ``u``."""
        return np.array([from_fit_variable(s, float(x)) for s, x in zip(self.specs, u)])

    def to_u(self, values: Sequence[float]) -> np.ndarray:
        return np.array([to_fit_variable(s, float(v)) for s, v in zip(self.specs, values)])


@dataclass(frozen=True)
class Minimum:
    """A local minimum found: fit variables ``u`` (k,), its chi-square, and whether it converged."""

    u: np.ndarray
    chi2: float
    converged: bool
    status: str


@dataclass(frozen=True)
class Outcome:
    """What :func:`minimise` found: the best minimum, all distinct ones (best first), eigen-solves spent,
    and (one variable) every evaluated point ``scanned_u`` (ascending) with its chi-square ``scanned_chi2``."""

    best: Minimum
    minima: tuple[Minimum, ...]
    scanned_chi2: np.ndarray | None
    evaluations: int
    scanned_u: np.ndarray | None = None


Refiner = Callable[[FitProblem, np.ndarray, "int | None"], tuple[np.ndarray, bool, str]]


# =================================================================== one variable
def _hermite(t: np.ndarray, h: float, ra, rb, ja, jb) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cubic Hermite values, first and second u-derivatives at ``t`` in [0, 1]: each (len(t), n)."""
    t = t[:, None]
    t2, t3 = t * t, t * t * t
    val = (2 * t3 - 3 * t2 + 1) * ra + (t3 - 2 * t2 + t) * h * ja + (-2 * t3 + 3 * t2) * rb + (t3 - t2) * h * jb
    d1 = ((6 * t2 - 6 * t) * ra + (3 * t2 - 4 * t + 1) * h * ja + (-6 * t2 + 6 * t) * rb + (3 * t2 - 2 * t) * h * jb) / h
    d2 = ((12 * t - 6) * ra + (6 * t - 4) * h * ja + (-12 * t + 6) * rb + (6 * t - 2) * h * jb) / (h * h)
    return val, d1, d2


_T_SAMPLES = np.linspace(0.0, 1.0, 65)


def _surrogate_minima(a: float, b: float, pa, pb) -> list[float]:
    """Local minima of the Hermite surrogate chi-square strictly inside (a, b), lowest first.

    Each residual's Hermite cubic in t = (u - a)/h has coefficients (c0, c1, c2, c3); the
    surrogate chi-square is then the degree-6 polynomial sum_i (c_i(t))^2, whose minima are
    the sign changes (- to +) of its derivative, found on :data:`_T_SAMPLES` and refined by
    Newton (a dip narrower than 1/64 of the interval is not resolved).
    """
    (ra, ja), (rb, jb) = pa, pb
    h = b - a
    coef = np.stack([ra, h * ja, -3 * ra - 2 * h * ja + 3 * rb - h * jb, 2 * ra + h * ja - 2 * rb + h * jb])  # (4, n)
    chi = np.zeros(7)  # ascending powers of t
    for i in range(4):
        for j in range(4):
            chi[i + j] += float(coef[i] @ coef[j])
    d1 = chi[1:] * np.arange(1, 7)
    d2 = d1[1:] * np.arange(1, 6)
    g = P.polyval(_T_SAMPLES, d1)
    out = []
    for i in np.flatnonzero((g[:-1] < 0.0) & (g[1:] >= 0.0)):  # slope - to +: a minimum in between
        lo_t, hi_t = _T_SAMPLES[i], _T_SAMPLES[i + 1]
        x = lo_t - g[i] * (hi_t - lo_t) / (g[i + 1] - g[i])
        for _ in range(4):  # Newton on the derivative, kept in the sample interval
            x = min(max(x - P.polyval(x, d1) / max(P.polyval(x, d2), 1e-300), lo_t), hi_t)
        if 0.0 < x < 1.0:
            out.append((float(P.polyval(x, chi)), a + float(x) * h))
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
    compete with the best lies inside and the interval is settled. Otherwise the exact slopes
    of the chi-square at its ends bracket a minimum when they point inwards; else the Hermite
    surrogate says whether a minimum hides inside; where it sees none and has not proven
    itself on the interval (:data:`TRUST_FRACTION`), the interval is split at its middle,
    down to :data:`MIN_HIDDEN_WIDTH` of the range. The next point is the surrogate's minimum,
    kept at least :data:`SAFEGUARD` of the interval away from its worse end (so a poor surrogate
    cannot creep along one end: where it still sees a dip next to such a probe, outside a
    bracket, the dip is taken for the plateau it is and the interval settled); intervals shorter
    than :data:`MIN_HIDDEN_WIDTH` of the range are not searched for hidden minima.
    """
    points: dict[float, tuple[np.ndarray, np.ndarray]] = {}
    settled: set[tuple[float, float]] = set()  # intervals known to hold no unconverged minimum
    trusted: set[tuple[float, float]] = set()  # intervals whose parent's surrogate predicted their new end well
    probed: set[float] = set()  # points placed a safeguard's distance from an interval's worse end

    def evaluate(u: float, parent: tuple[float, float] | None = None, tolerance: float = 0.0) -> None:
        u = float(min(max(u, lo), hi))
        if u in points:
            return
        points[u] = fun(u)
        if parent is not None:
            a, b = parent
            (ra, ja), (rb, jb) = points[a], points[b]
            pred, _, _ = _hermite(np.array([(u - a) / (b - a)]), b - a, ra, rb, ja, jb)
            if abs(float(pred[0] @ pred[0]) - _chi2(points[u])) <= tolerance:
                trusted.update({(a, u), (u, b)})

    for u in (lo, hi) if start is None else (lo, start, hi):
        evaluate(u)
    min_hidden = MIN_HIDDEN_WIDTH * (hi - lo)
    while True:
        us = sorted(points)
        minima: list[tuple[float, bool]] = []
        wanted: list[float] = []
        r_lo, j_lo = points[us[0]]
        if float(j_lo @ r_lo) >= 0.0:  # the exact slope at the lower bound points into the range: a minimum there
            minima.append((us[0], True))
        r_hi, j_hi = points[us[-1]]
        if float(j_hi @ r_hi) <= 0.0:
            minima.append((us[-1], True))
        best = min(_chi2(p) for p in points.values())
        threshold = best + margin(best)
        for k, (a, b) in enumerate(zip(us[:-1], us[1:])):
            if (a, b) in settled:
                continue
            outer = {a: us[k - 1] if k > 0 else None, b: us[k + 2] if k + 2 < len(us) else None}
            found, x = _examine(a, b, points, xtol, min_hidden, threshold, (a, b) in trusted, outer, probed)
            if found is not None:
                minima.append((found, True))
            if x is None:
                settled.add((a, b))
            else:
                wanted.append((x, (a, b)))
        # bracketed minima first: once they have converged the best chi-square is lowest, and the
        # lower bound settles most of the intervals that might hide another one
        bracketed = [w for w in wanted if _slope(points[w[1][0]]) < 0.0 < _slope(points[w[1][1]])]
        if bracketed:
            wanted = bracketed
        if not wanted:
            return _distinct(minima + _settled_minima(us, points, settled, xtol), points, hi - lo), points
        if len(points) + len(wanted) > max_evaluations:
            unconverged = [(min(points, key=lambda p: abs(p - m)), False) for m, _ in wanted]
            return _distinct(minima + _settled_minima(us, points, settled, xtol) + unconverged, points, hi - lo), points
        for m, parent in wanted:
            evaluate(m, parent, TRUST_FRACTION * margin(best))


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


def _slope(p) -> float:
    r, j = p
    return float(j @ r)


def _chi2(p) -> float:
    return float(p[0] @ p[0])


def _lower_bound(pa, pb) -> float:
    """A lower bound of the chi-square on [a, b] from the residuals monotone there (the others count 0)."""
    (ra, ja), (rb, jb) = pa, pb
    monotone = (ja * jb > 0) & (ra * rb > 0)
    return float(np.sum(np.minimum(ra * ra, rb * rb)[monotone]))


def _negligible_gain(a: float, b: float, pa, pb, p: float, x: float) -> bool:
    """Whether the surrogate on [a, b] predicts at ``x`` a chi-square below that at ``p`` by at most FTOL x (1 + chi2)."""
    (ra, ja), (rb, jb) = pa, pb
    v, _, _ = _hermite(np.array([(x - a) / (b - a)]), b - a, ra, rb, ja, jb)
    c_p = _chi2(points_value(p, a, pa, pb))
    return c_p - float(v[0] @ v[0]) <= FTOL * (1.0 + c_p)


def points_value(p: float, a: float, pa, pb):
    return pa if p == a else pb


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


_SURROGATE_CACHE: dict = {}


def _cached_surrogate_minima(a: float, b: float, pa, pb) -> list[float]:
    """:func:`_surrogate_minima`, remembered for the last search's intervals (keyed by the end points' data)."""
    key = (a, b, id(pa), id(pb))
    hit = _SURROGATE_CACHE.get(key)
    if hit is None or hit[0] is not pa or hit[1] is not pb:
        if len(_SURROGATE_CACHE) > 256:
            _SURROGATE_CACHE.clear()
        hit = (pa, pb, _surrogate_minima(a, b, pa, pb))
        _SURROGATE_CACHE[key] = hit
    return hit[2]


def _examine(a: float, b: float, points, xtol: float, min_hidden: float, threshold: float, trusted: bool,
             outer: dict, probed: set) -> tuple[float | None, float | None]:
    """``(converged minimum at a or b or None, next point to evaluate or None)`` for the interval (a, b).

    ``outer[a]``, ``outer[b]``: the evaluated point beyond each end (or None).
    """
    pa, pb = points[a], points[b]
    if _lower_bound(pa, pb) > threshold:
        return None, None
    ga, gb = _slope(pa), _slope(pb)
    bracket = ga < 0.0 < gb
    if not bracket and b - a < min_hidden:
        return None, None
    cands = _cached_surrogate_minima(a, b, pa, pb)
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


# =================================================================== several variables
def refine_trf(problem: FitProblem, u0: np.ndarray, max_iterations: int | None = None) -> tuple[np.ndarray, bool, str]:
    """scipy's trust-region reflective least squares from ``u0`` within the problem's bounds."""
    res = scipy.optimize.least_squares(
        problem.residual, u0, jac=problem.jacobian, bounds=(problem.lower, problem.upper), method="trf",
        xtol=TRF_TOLERANCE, ftol=TRF_TOLERANCE, gtol=TRF_TOLERANCE, x_scale="jac", max_nfev=max_iterations,
    )
    return res.x, bool(res.status > 0), f"least_squares: {res.message}"


def minimise(problem: FitProblem, starts: Sequence[np.ndarray], *, refiner: Refiner | None = None,
             max_iterations: int | None = None, basis: str = "data") -> Outcome:
    """All local minima of the problem's chi-square the engine finds, best first.

    One fit variable: :func:`search_1d` from the bounds and ``starts[0]`` (then ``refiner``, if given,
    from each minimum); several: ``refiner`` (default :func:`refine_trf`) from every start. A start
    whose evaluation fails (:class:`~rotor_id.errors.RotorIdError`) is skipped; if all fail, the
    last error is raised. ``max_iterations`` caps each local refinement (the search's refinement
    evaluations for one variable); a minimum stopped by it is not converged. ``basis`` (as
    :func:`summarise`'s) sets how far above the best a minimum must be looked for.
    """
    lo, hi = problem.lower, problem.upper
    before = problem.evaluations
    if lo.size == 1:
        return _minimise_1d(problem, starts, refiner, max_iterations, before, basis)
    found, error = [], None
    for u0 in starts:
        try:
            u, ok, status = (refiner or refine_trf)(problem, np.clip(np.asarray(u0, float), lo, hi), max_iterations)
            found.append(Minimum(np.asarray(u, float), problem.chi2(u), ok, status))
        except RotorIdError as err:
            error = err
    if not found:
        raise error if error is not None else SolverError("no start to refine from")
    minima = _distinct_minima(found, hi - lo)
    return Outcome(minima[0], tuple(minima), None, problem.evaluations - before)


def _competing_margin(dof: int, basis: str) -> Callable[[float], float]:
    """How far above the best chi-square a minimum still competes (see :func:`summarise`)."""
    if basis == "residual" and dof > 0:
        return lambda best: COMPETING_DELTA_CHI2 * max(best / dof, 1e-300)
    return lambda best: COMPETING_DELTA_CHI2


def _minimise_1d(problem: FitProblem, starts, refiner, max_iterations, before, basis) -> Outcome:
    lo, hi = float(problem.lower[0]), float(problem.upper[0])

    def fun(u: float) -> tuple[np.ndarray, np.ndarray]:
        x = np.array([u])
        return problem.residual(x), problem.jacobian(x)[:, 0]

    start = None if not len(starts) else float(np.clip(np.asarray(starts[0], float)[0], lo, hi))
    xtol = (BRACKET_TOL if refiner is not None else XTOL) * (hi - lo)
    budget = MAX_SEARCH_EVALUATIONS if max_iterations is None else 3 + int(max_iterations)
    found_1d, points = search_1d(fun, lo, hi, start, xtol=xtol, max_evaluations=budget,
                                 margin=_competing_margin(problem.size - 1, basis))
    found = []
    for u, ok in found_1d:
        x = np.array([u])
        if refiner is not None:
            x, ok, status = refiner(problem, x, max_iterations)
        else:
            status = "hermite search: converged" if ok else f"hermite search: stopped after {len(points)} evaluations"
        found.append(Minimum(np.asarray(x, float), problem.chi2(x), ok, status))
    us = np.array(sorted(points))
    scanned = np.array([float(points[u][0] @ points[u][0]) for u in us])
    minima = _distinct_minima(found, problem.upper - problem.lower)
    return Outcome(minima[0], tuple(minima), scanned, problem.evaluations - before, us)


def _distinct_minima(found: Sequence[Minimum], span: np.ndarray) -> list[Minimum]:
    span = np.maximum(span, 1e-300)
    out: list[Minimum] = []
    for m in sorted(found, key=lambda m: m.chi2):
        if not any(np.all(np.abs(m.u - o.u) / span < _DISTINCT) for o in out):
            out.append(m)
    return out


# =================================================================== the estimate
def bound_side(spec: ParameterSpec, value: float, lower: float | None = None, upper: float | None = None) -> str | None:
    """``"lower"``, ``"upper"`` or ``None``: whether ``value`` sits on a bound of ``spec``.

    The package's one at-bound test: within :data:`BOUND_TOLERANCE` of the range of the fit
    variable (log10 for log-scale parameters). ``lower``/``upper`` (SI) narrow the spec's bounds.

    >>> spec = ParameterSpec("Kc", "N/m", 5e10, 1e6, 1e15, log_scale=True)
    >>> bound_side(spec, 1e15), bound_side(spec, 0.9999e15), bound_side(spec, 5e10)
    ('upper', None, None)
    """
    lo = to_fit_variable(spec, spec.lower if lower is None else lower)
    hi = to_fit_variable(spec, spec.upper if upper is None else upper)
    if not math.isfinite(value) or (spec.log_scale and value <= 0):
        return "lower" if (spec.log_scale and value <= 0) else None
    u = to_fit_variable(spec, value)
    tol = BOUND_TOLERANCE * (hi - lo)
    return "lower" if u - lo <= tol else "upper" if hi - u <= tol else None


@functools.lru_cache(maxsize=256)
def _quantile(basis: str, dof: int) -> float:
    if basis == "residual":
        return float(scipy.stats.t.ppf(0.975, dof)) if dof > 0 else float("nan")
    return float(scipy.stats.norm.ppf(0.975))


@dataclass(frozen=True, eq=False)
class Estimate:
    """The summary of a fit at its best minimum (SI units unless said).

    ``u``: fit variables (k,); ``values``, ``stderr`` (k,); ``ci95`` (k, 2), exact transforms of
    the symmetric interval in the fit variable, cut at the bounds; ``covariance`` (k, k) of the
    values (delta method), ``correlation`` (k, k); ``covariance_u`` of the fit variables;
    ``residual`` (n,), ``jacobian`` (n, k) at ``u``; ``chi2``, ``dof``, ``reduced_chi2``;
    ``at_bound`` per parameter; ``minima`` every distinct local minimum (best first);
    ``competing``: a second minimum statistically as good; ``warnings`` sentences so far.
    """

    u: np.ndarray
    values: np.ndarray
    stderr: np.ndarray
    ci95: np.ndarray
    covariance: np.ndarray
    correlation: np.ndarray
    covariance_u: np.ndarray
    residual: np.ndarray
    jacobian: np.ndarray
    chi2: float
    dof: int
    reduced_chi2: float
    at_bound: tuple[str | None, ...]
    minima: tuple[Minimum, ...]
    competing: bool
    warnings: tuple[str, ...] = field(default=())


def summarise(problem: FitProblem, outcome: Outcome, basis: str, *, intervals: bool = True) -> Estimate:
    """Covariance, intervals, bounds and competing minima at the best minimum.

    ``basis``: ``"data"`` (covariance (J^T J)^-1 of the weighted residuals, normal quantile) or
    ``"residual"`` (that times the reduced chi-square, Student-t quantile with ``dof``).
    ``intervals=False`` (an optimum of another criterion than the chi-square, e.g. minimax):
    covariance, stderr and intervals are NaN.
    """
    u = outcome.best.u
    r, jac = problem.residual(u), problem.jacobian(u)
    chi2 = float(r @ r)
    k = u.size
    dof = r.size - k
    reduced = chi2 / dof if dof > 0 else float("nan")
    warnings: list[str] = []
    with np.errstate(all="ignore"):
        try:
            cov_u = np.linalg.inv(jac.T @ jac)
        except np.linalg.LinAlgError:
            cov_u = np.full((k, k), np.nan)
    if not intervals:
        cov_u = np.full((k, k), np.nan)
    elif basis == "residual":
        if dof > 0:
            cov_u = cov_u * reduced
        else:
            cov_u = np.full((k, k), np.nan)
            warnings.append("no residual degrees of freedom: with default uncertainties the interval cannot be estimated")
    quantile = _quantile(basis, dof)
    values = problem.values(u)
    dpdu = np.array([math.log(10.0) * v if s.log_scale else 1.0 for s, v in zip(problem.specs, values)])
    cov = cov_u * np.outer(dpdu, dpdu)
    with np.errstate(all="ignore"):
        se_u = np.sqrt(np.diag(cov_u))
        corr = cov_u / np.outer(se_u, se_u)
    corr[np.diag_indices(k)] = np.where(np.isfinite(se_u) & (se_u > 0), 1.0, np.nan)
    stderr = np.abs(dpdu) * se_u
    lo_v, hi_v = problem.values(problem.lower), problem.values(problem.upper)
    ci = np.array([[from_fit_variable(s, x - quantile * e), from_fit_variable(s, x + quantile * e)]
                   for s, x, e in zip(problem.specs, u, se_u)])
    for i, s in enumerate(problem.specs):  # an interval reaching past a bound is cut at it, and said so
        if np.isfinite(ci[i]).all() and (ci[i, 0] < lo_v[i] or ci[i, 1] > hi_v[i]):
            warnings.append(
                f"the 95 % interval of {s.name} reaches past its bounds and is cut at them: the data barely constrain it"
            )
        ci[i] = np.clip(ci[i], lo_v[i], hi_v[i])
    at_bound = tuple(bound_side(s, v, a, b) for s, v, a, b in zip(problem.specs, values, lo_v, hi_v))
    for s, side in zip(problem.specs, at_bound):
        if side is not None:
            warnings.append(f"{s.name} sits on its {side} bound: the data do not bound it; its interval is not meaningful")
    minima = outcome.minima
    scale = reduced if basis == "residual" and dof > 0 else 1.0
    competing = len(minima) > 1 and (minima[1].chi2 - minima[0].chi2) < COMPETING_DELTA_CHI2 * scale
    if competing:
        first, second = (tuple(float(x) for x in problem.values(m.u)) for m in minima[:2])
        warnings.append(f"{len(minima)} local minima; the second ({second}) is statistically as good as the best ({first})")
    return Estimate(u=u, values=values, stderr=stderr, ci95=ci, covariance=cov, correlation=corr, covariance_u=cov_u,
                    residual=r, jacobian=jac, chi2=chi2, dof=dof, reduced_chi2=reduced, at_bound=at_bound,
                    minima=minima, competing=bool(competing), warnings=tuple(warnings))
