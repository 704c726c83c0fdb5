"""The one fit engine: stacked weighted residuals, the search of the range, the local refinement.

Every fit in the package (one rotor: :func:`~rotor_id.fit.fit_rotor`; several
rotors: :func:`~rotor_id.fit.calibrate`; the diagnosis's candidate refits; the
paper's joint extended study) is a :class:`FitProblem`: residual blocks
(:mod:`rotor_id.fit.blocks`) stacked over shared fit variables ``u`` within
bounds, minimised by :func:`minimise`, summarised by :func:`summarise`.

**One fit variable** (:func:`rotor_id.fit.search.search_1d`). The cost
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
on them) are not searched, nor are intervals outside every mode's own root (each residual
monotone and of one sign there, all pulling the same way: the slope of the chi-square keeps
one sign); see :func:`rotor_id.fit.search.search_1d` for the rules.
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
import scipy.optimize
import scipy.special

from ..errors import RotorIdError, SolverError
from ..parameter import ParameterSpec
from .blocks import ResidualBlock
from .search import _DISTINCT, COMPETING_DELTA_CHI2, MAX_SEARCH_EVALUATIONS, XTOL, search_1d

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

#: The coarser tolerance at which the search hands a minimum to another refiner (IPOPT), as a
#: fraction of the range. IPOPT with its finite-difference Hessian was measured to converge
#: badly from starts already near the optimum (250IVP, equivalent model: "Solved_To_Acceptable_Level"
#: after 430 to 725 evaluations from 5 % and 1 % of the range, "Solve_Succeeded" after 73 from
#: 15 %), so it starts from a bracket about as coarse as the former 7-point grid's.
BRACKET_TOL = 0.15
#: An optimum within this fraction of the fit-variable range from a bound sits on it.
BOUND_TOLERANCE = 1e-6
#: xtol, ftol and gtol of scipy's least_squares for several fit variables.
TRF_TOLERANCE = 1e-6


# =================================================================== the problem
@dataclass(frozen=True, eq=False)
class FitProblem:
    """Residual blocks stacked over shared fit variables.

    ``specs``: the varied parameters (:class:`~rotor_id.parameter.ParameterSpec`), in the
    order of ``u``; ``lower``, ``upper``: bounds of the fit variables, shape (k,).
    """

    blocks: tuple[ResidualBlock, ...]
    specs: tuple[ParameterSpec, ...]
    lower: np.ndarray
    upper: np.ndarray

    @property
    def bounded_specs(self) -> tuple[ParameterSpec, ...]:
        """``specs`` with the bounds this fit used (a user's ``Parameters`` bounds, within the model's), SI units."""
        import dataclasses

        return tuple(dataclasses.replace(s, lower=s.from_internal(float(lo)), upper=s.from_internal(float(hi)))
                     for s, lo, hi in zip(self.specs, self.lower, self.upper))

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.specs)

    @property
    def size(self) -> int:
        return sum(b.size for b in self.blocks)

    @property
    def nuisance(self) -> int:
        """Quantities the blocks fit internally (a shape block's scale per mode), off the degrees of freedom."""
        return sum(int(getattr(b, "nuisance", 0)) for b in self.blocks)

    @property
    def evaluations(self) -> int:
        """Eigen-solves so far, each evaluator (model) counted once however many blocks share it."""
        seen = {id(b.evaluator): b.evaluator for b in self.blocks}
        return sum(ev.evaluations for ev in seen.values())

    def residual(self, u: np.ndarray) -> np.ndarray:
        """Stacked weighted residuals, shape (size,)."""
        if len(self.blocks) == 1:
            return self.blocks[0].residual(u)
        return np.concatenate([b.residual(u) for b in self.blocks])

    def jacobian(self, u: np.ndarray) -> np.ndarray:
        """Stacked Jacobian, shape (size, k)."""
        if len(self.blocks) == 1:
            return self.blocks[0].jacobian(u)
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
        return np.array([s.from_internal(float(x)) for s, x in zip(self.specs, u)])

    def to_u(self, values: Sequence[float]) -> np.ndarray:
        return np.array([s.to_internal(float(v)) for s, v in zip(self.specs, values)])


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


# =================================================================== several variables
def refine_trf(problem: FitProblem, u0: np.ndarray, max_iterations: int | None = None, *,
               tolerance: float = TRF_TOLERANCE) -> tuple[np.ndarray, bool, str]:
    """scipy's trust-region reflective least squares from ``u0`` within the problem's bounds
    (``tolerance``: its xtol, ftol and gtol)."""
    res = scipy.optimize.least_squares(
        problem.residual, u0, jac=problem.jacobian, bounds=(problem.lower, problem.upper), method="trf",
        xtol=tolerance, ftol=tolerance, gtol=tolerance, x_scale="jac", max_nfev=max_iterations,
    )
    return res.x, bool(res.status > 0), f"least_squares: {res.message}"


def minimise(problem: FitProblem, starts: Sequence[np.ndarray], *, refiner: Refiner | None = None,
             max_iterations: int | None = None, basis: str = "data", tolerance: float | None = None) -> Outcome:
    """All local minima of the problem's chi-square the engine finds, best first.

    One fit variable: :func:`search_1d` from the bounds and ``starts[0]`` (then ``refiner``, if given,
    from each minimum); several: ``refiner`` (default :func:`refine_trf`) from every start. A start
    whose evaluation fails (:class:`~rotor_id.errors.RotorIdError`) is skipped; if all fail, the
    last error is raised. ``max_iterations`` caps each local refinement (the search's refinement
    evaluations for one variable); a minimum stopped by it is not converged. ``basis`` (as
    :func:`summarise`'s) sets how far above the best a minimum must be looked for. ``tolerance``:
    the default refiner's (:data:`TRF_TOLERANCE` if ``None``).
    """
    lo, hi = problem.lower, problem.upper
    before = problem.evaluations
    if lo.size == 1:
        return _minimise_1d(problem, starts, refiner, max_iterations, before, basis)
    found, error = [], None
    for u0 in starts:
        try:
            u0c = np.clip(np.asarray(u0, float), lo, hi)
            if refiner is None:
                u, ok, status = refine_trf(problem, u0c, max_iterations, tolerance=tolerance or TRF_TOLERANCE)
            else:
                u, ok, status = refiner(problem, u0c, max_iterations)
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
                                 margin=_competing_margin(problem.size - 1 - problem.nuisance, basis))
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
    lo = spec.to_internal(spec.lower if lower is None else lower)
    hi = spec.to_internal(spec.upper if upper is None else upper)
    if not math.isfinite(value) or (spec.log_scale and value <= 0):
        return "lower" if (spec.log_scale and value <= 0) else None
    u = spec.to_internal(value)
    tol = BOUND_TOLERANCE * (hi - lo)
    return "lower" if u - lo <= tol else "upper" if hi - u <= tol else None


@functools.lru_cache(maxsize=256)
def _quantile(basis: str, dof: int) -> float:
    if basis == "residual":
        # scipy.stats.t.ppf and norm.ppf are these functions; scipy.stats costs about 0.4 s to import
        return float(scipy.special.stdtrit(dof, 0.975)) if dof > 0 else float("nan")
    return float(scipy.special.ndtri(0.975))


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
    dof = r.size - k - problem.nuisance
    reduced = chi2 / dof if dof > 0 else float("nan")
    warnings: list[str] = []
    cov_u = _covariance_u(jac, basis=basis, dof=dof, reduced=reduced, intervals=intervals, warnings=warnings)
    values = problem.values(u)
    dpdu = np.array([s.value_gradient(v) for s, v in zip(problem.specs, values)])
    cov = cov_u * np.outer(dpdu, dpdu)
    with np.errstate(all="ignore"):
        se_u = np.sqrt(np.diag(cov_u))
        corr = cov_u / np.outer(se_u, se_u)
    corr[np.diag_indices(k)] = np.where(np.isfinite(se_u) & (se_u > 0), 1.0, np.nan)
    stderr = np.abs(dpdu) * se_u
    ci = _intervals(problem, u, se_u, quantile=_quantile(basis, dof), warnings=warnings)
    lo_v, hi_v = problem.values(problem.lower), problem.values(problem.upper)
    at_bound = tuple(bound_side(s, v, a, b) for s, v, a, b in zip(problem.specs, values, lo_v, hi_v))
    for s, side in zip(problem.specs, at_bound):
        if side is not None:
            warnings.append(f"{s.name} sits on its {side} bound: the data do not bound it; its interval is not meaningful")
    minima = outcome.minima
    competing = _competing(problem, minima, scale=reduced if basis == "residual" and dof > 0 else 1.0,
                           warnings=warnings)
    return Estimate(u=u, values=values, stderr=stderr, ci95=ci, covariance=cov, correlation=corr, covariance_u=cov_u,
                    residual=r, jacobian=jac, chi2=chi2, dof=dof, reduced_chi2=reduced, at_bound=at_bound,
                    minima=minima, competing=bool(competing), warnings=tuple(warnings))


def _covariance_u(jac: np.ndarray, *, basis: str, dof: int, reduced: float, intervals: bool,
                  warnings: list[str]) -> np.ndarray:
    """The fit variables' covariance, (k, k): (J^T J)^-1, times the reduced chi-square on the
    ``"residual"`` basis; NaN where it cannot be estimated (the reason appended to ``warnings``)."""
    k = jac.shape[1]
    with np.errstate(all="ignore"):
        try:
            cov_u = np.linalg.inv(jac.T @ jac)
        except np.linalg.LinAlgError:
            cov_u = np.full((k, k), np.nan)
    if not intervals:
        return np.full((k, k), np.nan)
    if basis == "residual":
        if dof > 0:
            return cov_u * reduced
        warnings.append("no residual degrees of freedom: with default uncertainties the interval cannot be estimated")
        return np.full((k, k), np.nan)
    return cov_u


def _intervals(problem: FitProblem, u: np.ndarray, se_u: np.ndarray, *, quantile: float,
               warnings: list[str]) -> np.ndarray:
    """95 % intervals of the values, (k, 2), from the fit variables' standard errors; an interval
    reaching past a bound is cut at it, and said so in ``warnings``."""
    lo_v, hi_v = problem.values(problem.lower), problem.values(problem.upper)
    ci = np.array([[s.from_internal(x - quantile * e), s.from_internal(x + quantile * e)]
                   for s, x, e in zip(problem.specs, u, se_u)])
    for i, s in enumerate(problem.specs):
        if np.isfinite(ci[i]).all() and (ci[i, 0] < lo_v[i] or ci[i, 1] > hi_v[i]):
            warnings.append(
                f"the 95 % interval of {s.name} reaches past its bounds and is cut at them: the data barely constrain it"
            )
        ci[i] = np.clip(ci[i], lo_v[i], hi_v[i])
    return ci


def _competing(problem: FitProblem, minima, *, scale: float, warnings: list[str]) -> bool:
    """Whether the second minimum is statistically as good as the best (said so in ``warnings``)."""
    competing = len(minima) > 1 and (minima[1].chi2 - minima[0].chi2) < COMPETING_DELTA_CHI2 * scale
    if competing:
        first, second = (tuple(float(x) for x in problem.values(m.u)) for m in minima[:2])
        warnings.append(f"{len(minima)} local minima; the second ({second}) is statistically as good as the best ({first})")
    return bool(competing)
