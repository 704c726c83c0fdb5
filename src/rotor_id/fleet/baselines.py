"""Baselines beside the hierarchical calibration: what simpler predictions of a held-out rotor score.

Each baseline predicts every rotor leave-one-rotor-out from the others, on the same nominal geometry
as the hierarchical calibration (``GeometryPrior.rotor``), as a predictive distribution of ``log f``
scored by :mod:`.scores`:

- ``bare_shaft_mode_bias``: the bare shaft (``shaft`` model: no core, no rings) plus a bias per mode
  learned from the other rotors;
- ``fixed_value_mode_bias``: the core model at a fixed parameter value plus the same learned bias
  per mode; the value is the paper's Table 5 average over the *other* rotors when every rotor is a
  paper rotor (the printed average includes the held-out rotor), else the printed Table 5 average
  (the model's default, external to a user's product line);
- ``lsq_shared_value``: one shared value by weighted least squares of ``log f`` over the other
  rotors (their measured relative uncertainties), no bias.

Predictive distribution of a baseline (normal residuals of unknown mean and variance, flat prior):
with ``r_i`` the other rotors' residuals ``log f_measured - log f_model`` of one mode (``n`` of
them; mean ``rbar``, sd ``s``), the held-out rotor's ``log f`` is ``log f_model + rbar + s sqrt(1 +
1/n) t_(n-1)`` (Student t). For ``lsq_shared_value`` one ``rbar = 0`` and one ``s`` pooled over all
the other rotors' frequencies at the fitted value (``n - 1`` degrees of freedom, one parameter
fitted). A mode measured on fewer than :data:`MIN_PER_MODE` other rotors takes the sd pooled over
the modes (and, measured on none of them, no bias). Draws of it are scored like the hierarchical model's.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import scipy.optimize

from ..core_models import core_model_of_parameter
from ..modal import solve_modes
from ..models import build_model
from .likelihood import RotorData
from .scores import FrequencyScores, score_draws

__all__ = ["BASELINES", "bare_shaft_log_frequencies", "table5_fold_values", "baseline_folds", "N_BASELINE_DRAWS", "MIN_PER_MODE"]

BASELINES = ("bare_shaft_mode_bias", "fixed_value_mode_bias", "lsq_shared_value")
#: Draws per predictive distribution (the scores' Monte Carlo error: CRPS within 1 % of the closed form at 4000, tests).
N_BASELINE_DRAWS = 4000
#: Fewest other rotors with a mode for that mode's own residual sd.
MIN_PER_MODE = 3
#: lsq grid step in z before the bounded refinement (the table's Hermite interpolant is smooth between nodes).
LSQ_GRID_STEP = 0.01


def bare_shaft_log_frequencies(rotor, n_modes: int, *, element_length_m: float | None = None) -> np.ndarray:
    """log of the bare shaft's first ``n_modes`` free-free frequencies (Hz), shape (n_modes,)."""
    model = build_model(rotor, "shaft", element_length_m=element_length_m)
    return np.log(np.asarray(solve_modes(model, [], n_modes=n_modes).frequencies_hz, dtype=float))


def table5_fold_values(parameter: str, names: Sequence[str]) -> tuple[np.ndarray, str]:
    """Per held-out rotor, the fixed value of ``parameter`` (SI units) and where it comes from."""
    from ..paper.tables import table5

    t5 = table5()
    field = core_model_of_parameter(parameter).paper_value_field
    if all(n in t5 and n != "Average" for n in names):
        own = np.array([getattr(t5[n], field) for n in names])
        return np.array([np.mean(np.delete(own, k)) for k in range(len(names))]), "paper Table 5, mean over the other rotors"
    return np.full(len(names), getattr(t5["Average"], field)), "paper Table 5 average (external to these rotors)"


def _t_draws(loc: np.ndarray, scale: np.ndarray, dof: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    return loc[None, :] + scale[None, :] * rng.standard_t(dof[None, :], size=(N_BASELINE_DRAWS, loc.size))


def _mode_bias_draws(residuals: list[np.ndarray], k: int, model_logf: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Held-out rotor ``k``: model + per-mode mean residual of the others, Student-t spread."""
    m = model_logf.size
    others = [r for i, r in enumerate(residuals) if i != k]
    loc, scale, dof = np.zeros(m), np.zeros(m), np.zeros(m)
    centred = []
    for j in range(m):
        col = np.array([o[j] for o in others if o.size > j])
        loc[j] = col.mean() if col.size else 0.0  # a mode no other rotor has: no bias to learn, the pooled sd below
        centred.append(col - loc[j])
    pooled = np.concatenate(centred)
    pooled_sd = np.sqrt(np.sum(pooled**2) / max(pooled.size - m, 1))
    for j, c in enumerate(centred):
        n = c.size
        own = n >= MIN_PER_MODE
        sd = np.sqrt(np.sum(c**2) / (n - 1)) if own else pooled_sd
        scale[j] = sd * np.sqrt(1.0 + 1.0 / max(n, 1))
        dof[j] = n - 1 if own else max(pooled.size - m, 1)
    return _t_draws(model_logf + loc, scale, dof, rng)


def _lsq_draws(rotors: Sequence[RotorData], k: int, rng: np.random.Generator) -> tuple[np.ndarray, float]:
    """Held-out rotor ``k`` at the least-squares shared z of the others: draws and that z."""
    others = [r for i, r in enumerate(rotors) if i != k]
    t0 = others[0].table
    grid = np.arange(t0.z[0], t0.z[-1] + 0.5 * LSQ_GRID_STEP, LSQ_GRID_STEP)

    def chi2(z):
        z = np.atleast_1d(z)
        return sum(np.sum(((r.y[None, :] - r.table.log_frequencies(z)[:, : r.y.size]) / r.s[None, :]) ** 2, axis=1) for r in others)

    best = grid[int(np.argmin(chi2(grid)))]
    lo, hi = max(grid[0], best - LSQ_GRID_STEP), min(grid[-1], best + LSQ_GRID_STEP)
    z = float(scipy.optimize.minimize_scalar(lambda v: float(chi2(v)[0]), bounds=(lo, hi), method="bounded").x) if hi > lo else float(best)
    res = np.concatenate([r.y - r.table.log_frequencies(np.array([z]))[0, : r.y.size] for r in others])
    n = res.size
    sd = np.sqrt(np.sum(res**2) / (n - 1))
    target = rotors[k]
    m = target.y.size
    loc = target.table.log_frequencies(np.array([z]))[0, :m]
    return _t_draws(loc, np.full(m, sd * np.sqrt(1.0 + 1.0 / n)), np.full(m, n - 1.0), rng), z


def baseline_folds(rotors: Sequence[RotorData], bare_logf: Sequence[np.ndarray], fixed_z: Sequence[float], *, seed: int = 0) -> dict[str, dict[str, FrequencyScores]]:
    """Per baseline, per rotor name, the leave-one-rotor-out prediction scored.

    ``rotors``: the calibration's rotors (their tables at the nominal geometry and measured data);
    ``bare_logf[i]``: rotor ``i``'s bare-shaft log frequencies (at least its measured modes);
    ``fixed_z[k]``: the fixed core coordinate used when rotor ``k`` is held out.
    """
    rng = np.random.default_rng(seed)
    bare = [np.asarray(b, float)[: r.y.size] for b, r in zip(bare_logf, rotors)]
    out: dict[str, dict[str, FrequencyScores]] = {name: {} for name in BASELINES}
    bare_res = [r.y - b for r, b in zip(rotors, bare)]
    for k, r in enumerate(rotors):
        m = r.y.size
        fixed = [x.table.log_frequencies(np.array([fixed_z[k]]))[0, : x.y.size] for x in rotors]
        fixed_res = [x.y - f for x, f in zip(rotors, fixed)]
        out["bare_shaft_mode_bias"][r.name] = score_draws(_mode_bias_draws(bare_res, k, bare[k], rng), r.frequencies_hz)
        out["fixed_value_mode_bias"][r.name] = score_draws(_mode_bias_draws(fixed_res, k, fixed[k][:m], rng), r.frequencies_hz)
        out["lsq_shared_value"][r.name] = score_draws(_lsq_draws(rotors, k, rng)[0], r.frequencies_hz)
    return out
