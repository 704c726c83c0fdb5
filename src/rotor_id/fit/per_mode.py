"""The values of a single parameter that reproduce each measured mode alone (``FitResult.per_mode_values``).

Each is a root of ``f_i(u) - f_measured_i`` over the fit variable ``u``, bracketed by the points the
fit's search evaluated and refined by Newton steps with the exact slope (bisection where a step
leaves the bracket).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .engine import FitProblem

__all__ = ["values_per_mode"]

#: Tolerance on a per-mode value, as a fraction of the fit-variable range.
_PER_MODE_XTOL = 1e-10
#: Newton steps at most for one per-mode root (bisection guarantees progress; never reached in tests).
_PER_MODE_MAX_STEPS = 100


def values_per_mode(problem: FitProblem, grid: np.ndarray, u_fit: np.ndarray) -> tuple[tuple[tuple[float, ...], ...], int]:
    """Values of a single parameter reproducing each mode alone: roots of f_i(u) - f_meas_i.

    Roots are bracketed by sign changes between the points the fit's search evaluated (both
    bounds among them; cached, so free) and refined by :func:`_bracketed_root`. The modes are
    paired as at the fit's optimum ``u_fit`` throughout (with shapes the fit re-pairs by MAC at
    every point; a root follows one model mode, so its curve is smooth and its bracket tight).
    """
    block = problem.blocks[0]
    if block.pairer is not None:
        block = dataclasses.replace(block, model_modes=tuple(int(k) for k in block.index(u_fit)), pairer=None)
    before = problem.evaluations
    lo, hi = float(problem.lower[0]), float(problem.upper[0])
    f = np.array([block.model_hz(np.array([g])) for g in grid])
    spec = problem.specs[0]
    out = []
    for i, target in enumerate(block.measured_hz):
        g = f[:, i] - target
        roots = []
        for k in range(grid.size - 1):
            if g[k] == 0.0:
                roots.append(grid[k])
            elif g[k] * g[k + 1] < 0:
                roots.append(_bracketed_root(block, i, target, (grid[k], g[k]), (grid[k + 1], g[k + 1]),
                                             xtol=_PER_MODE_XTOL * (hi - lo)))
        if g[-1] == 0.0:
            roots.append(grid[-1])
        out.append(tuple(spec.from_internal(r) for r in roots))
    return tuple(out), problem.evaluations - before


def _bracketed_root(block, i: int, target: float, left: tuple[float, float], right: tuple[float, float], *,
                    xtol: float) -> float:
    """The root of ``f_i(u) - target`` in a sign-changing bracket: Newton with the exact slope (one
    eigen-solve per step gives both), a step leaving the bracket replaced by bisection; stops when
    a step or the bracket is below ``xtol`` (fewer solves than brentq: quadratic convergence)."""
    (a, ga), (b, gb) = left, right
    x = a - ga * (b - a) / (gb - ga)
    for _ in range(_PER_MODE_MAX_STEPS):
        u = np.array([x])
        g = float(block.model_hz(u)[i] - target)
        if g == 0.0:
            return x
        if g * ga < 0:
            b, gb = x, g
        else:
            a, ga = x, g
        slope = float(block.jacobian(u)[i, 0] * block.sigma_hz[i])
        x_new = x - g / slope if slope != 0.0 else math.nan
        if not (a < x_new < b):
            x_new = 0.5 * (a + b)
        if abs(x_new - x) < xtol or b - a < xtol:
            return x_new
        x = x_new
    return x
