"""Proper scores of predictive distributions, coverages, and their intervals from a bootstrap over rotors.

Definitions (every score on the relative scale: per cent of the measured frequency ``y``):

- **interval score** of a central ``(1 - alpha)`` interval ``[l, u]`` (Gneiting & Raftery 2007,
  J. Am. Stat. Assoc. 102, eq. 43): ``IS = (u - l) + (2 / alpha) (l - y) 1{y < l} + (2 / alpha) (y - u) 1{y > u}``;
  the width plus a penalty for a miss; smaller is better; here ``alpha = 0.05``;
- **CRPS** ``= E|X - y| - E|X - X'| / 2`` (ibid., eq. 21) for ``X, X'`` independent draws of the
  predictive. Of a normal ``N(mu, sigma^2)`` in closed form (ibid., eq. 5):
  ``sigma [z (2 Phi(z) - 1) + 2 phi(z) - 1 / sqrt(pi)]``, ``z = (y - mu) / sigma``
  (:func:`crps_normal`); of predictive draws, the CRPS of their empirical distribution
  (:func:`crps_draws`, exact for it, ``O(S log S)`` by sorting);
- **coverage**: the share of measured frequencies inside the central 50 % / 95 % predictive band.

The frequencies of one rotor are not independent (one geometry, one core), so a coverage's interval
comes from resampling whole rotors with replacement (:func:`bootstrap_interval`, percentile
interval); with nine rotors it is a rough interval (its own coverage on toys is in the tests).
:func:`clopper_pearson` is the exact binomial interval that treats every frequency as independent.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np
from scipy.special import betaincinv, ndtr

__all__ = ["interval_score", "crps_normal", "crps_draws", "FrequencyScores", "score_draws", "bootstrap_interval",
           "clopper_pearson", "summarise_scores", "paired_difference", "N_BOOTSTRAP", "ALPHA"]  # fmt: skip

#: Resamples of the bootstrap over rotors (percentile ends move by < 0.01 between seeds at 2000, measured on toys).
N_BOOTSTRAP = 2000
#: The interval score's level: the central 95 % band.
ALPHA = 0.05


def interval_score(lower, upper, y, alpha: float = ALPHA) -> np.ndarray:
    """Interval score of ``[lower, upper]`` at level ``1 - alpha`` for observations ``y`` (same unit; arrays broadcast)."""
    lo, hi, y = (np.asarray(v, dtype=float) for v in (lower, upper, y))
    return (hi - lo) + (2.0 / alpha) * np.maximum(lo - y, 0.0) + (2.0 / alpha) * np.maximum(y - hi, 0.0)


def crps_normal(mu, sigma, y) -> np.ndarray:
    """CRPS of ``N(mu, sigma^2)`` at ``y`` (closed form; same unit as ``y``; arrays broadcast)."""
    mu, sigma, y = (np.asarray(v, dtype=float) for v in (mu, sigma, y))
    z = (y - mu) / sigma
    pdf = np.exp(-0.5 * z**2) / np.sqrt(2.0 * np.pi)
    return sigma * (z * (2.0 * ndtr(z) - 1.0) + 2.0 * pdf - 1.0 / np.sqrt(np.pi))


def crps_draws(draws, y) -> np.ndarray:
    """CRPS of the empirical distribution of ``draws`` (S, m) at ``y`` (m,), shape (m,)."""
    x = np.sort(np.asarray(draws, dtype=float), axis=0)
    y = np.asarray(y, dtype=float)
    s = x.shape[0]
    first = np.mean(np.abs(x - y[None, :]), axis=0)
    weights = (2.0 * np.arange(1, s + 1) - s - 1.0) / s**2  # E|X - X'| = 2 sum_i (2i - S - 1) x_(i) / S^2
    return first - weights @ x


@dataclass(frozen=True)
class FrequencyScores:
    """One rotor's held-out prediction scored, per measured frequency, shape (m,) each.

    Attributes
    ----------
    median_hz, band50_hz, band95_hz: predictive median and central bands (lower, upper), Hz.
    measured_hz: the measured frequencies, Hz.
    error_pct: (median - measured) / measured x 100.
    inside_50, inside_95: measured inside the band.
    interval_score_pct: the 95 % interval score, per cent of the measured frequency.
    crps_pct: the CRPS, per cent of the measured frequency.
    """

    median_hz: np.ndarray
    band50_hz: tuple[np.ndarray, np.ndarray]
    band95_hz: tuple[np.ndarray, np.ndarray]
    measured_hz: np.ndarray
    error_pct: np.ndarray
    inside_50: np.ndarray
    inside_95: np.ndarray
    interval_score_pct: np.ndarray
    crps_pct: np.ndarray

    def to_dict(self) -> dict:
        pairs = lambda b: [list(x) for x in zip(b[0].tolist(), b[1].tolist())]  # noqa: E731
        return {
            "predicted_hz": self.median_hz.tolist(), "band50_hz": pairs(self.band50_hz), "band95_hz": pairs(self.band95_hz),
            "measured_hz": self.measured_hz.tolist(), "error_pct": self.error_pct.tolist(),
            "inside_50": self.inside_50.tolist(), "inside_95": self.inside_95.tolist(),
            "interval_score_95_pct": self.interval_score_pct.tolist(), "crps_pct": self.crps_pct.tolist(),
        }  # fmt: skip


def score_draws(log_draws, measured_hz) -> FrequencyScores:
    """Score predictive draws of log f (S, m) against the measured frequencies (m,) Hz."""
    f = np.asarray(measured_hz, dtype=float)
    rel = np.exp(np.asarray(log_draws, dtype=float)) / f[None, :] * 100.0  # per cent of the measured frequency
    q = np.quantile(rel, (0.025, 0.25, 0.5, 0.75, 0.975), axis=0)
    hz = q * f[None, :] / 100.0
    inside = lambda lo, hi: (f >= lo) & (f <= hi)  # noqa: E731
    return FrequencyScores(
        median_hz=hz[2], band50_hz=(hz[1], hz[3]), band95_hz=(hz[0], hz[4]), measured_hz=f, error_pct=q[2] - 100.0,
        inside_50=inside(hz[1], hz[3]), inside_95=inside(hz[0], hz[4]),
        interval_score_pct=interval_score(q[0], q[4], 100.0), crps_pct=crps_draws(rel, np.full(f.size, 100.0)),
    )  # fmt: skip


def bootstrap_interval(groups: Sequence[np.ndarray], *, level: float = 0.95, n_boot: int = N_BOOTSTRAP, seed: int = 0) -> tuple[float, float]:
    """Percentile interval of the pooled mean of ``groups`` (one array per rotor) over resamples of whole rotors."""
    groups = [np.asarray(g, dtype=float).ravel() for g in groups]
    sums = np.array([g.sum() for g in groups])
    counts = np.array([g.size for g in groups], dtype=float)
    pick = np.random.default_rng(seed).integers(0, len(groups), size=(n_boot, len(groups)))
    stat = sums[pick].sum(axis=1) / counts[pick].sum(axis=1)
    lo, hi = np.quantile(stat, [(1.0 - level) / 2.0, (1.0 + level) / 2.0])
    return float(lo), float(hi)


def clopper_pearson(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """Exact binomial interval of ``k`` successes in ``n`` independent trials.

    The beta quantiles by ``scipy.special.betaincinv``, the function ``scipy.stats.beta.ppf`` evaluates (equal
    bit for bit on every k < n < 200 at six levels, checked) without importing ``scipy.stats`` (about 0.4-1 s).
    """
    a = 1.0 - level
    lo = 0.0 if k == 0 else float(betaincinv(k, n - k + 1, a / 2.0))
    hi = 1.0 if k == n else float(betaincinv(k + 1, n - k, 1.0 - a / 2.0))
    return lo, hi


def summarise_scores(per_rotor: Mapping[str, FrequencyScores], *, n_boot: int = N_BOOTSTRAP, seed: int = 0) -> dict:
    """Leave-one-rotor-out summary: mean |error| (mean over rotors of each rotor's mean), interval score and CRPS
    (mean over frequencies), coverages with bootstrap-over-rotors and Clopper-Pearson 95 % intervals."""
    rows = list(per_rotor.values())
    in50 = [r.inside_50 for r in rows]
    in95 = [r.inside_95 for r in rows]
    n = int(sum(x.size for x in in95))
    k95 = int(sum(x.sum() for x in in95))
    return {
        "mean_abs_error_pct": float(np.mean([np.mean(np.abs(r.error_pct)) for r in rows])),
        "interval_score_95_pct": float(np.mean(np.concatenate([r.interval_score_pct for r in rows]))),
        "crps_pct": float(np.mean(np.concatenate([r.crps_pct for r in rows]))),
        "coverage_50": float(np.mean(np.concatenate(in50))),
        "coverage_95": k95 / n,
        "coverage_50_bootstrap_95": list(bootstrap_interval(in50, n_boot=n_boot, seed=seed)),
        "coverage_95_bootstrap_95": list(bootstrap_interval(in95, n_boot=n_boot, seed=seed)),
        "coverage_95_clopper_pearson": list(clopper_pearson(k95, n)),
        "mean_band95_width_pct": float(np.mean(np.concatenate([(r.band95_hz[1] - r.band95_hz[0]) / r.measured_hz * 100.0 for r in rows]))),
        "n_frequencies": n,
        "n_rotors": len(rows),
    }


def paired_difference(a: Mapping[str, FrequencyScores], b: Mapping[str, FrequencyScores], *, n_boot: int = N_BOOTSTRAP, seed: int = 0) -> dict:
    """``a`` minus ``b`` on the same rotors: the mean |error| and the interval score, each with its bootstrap-over-rotors 95 % interval."""
    names = list(b)
    err = [np.abs(a[n].error_pct) - np.abs(b[n].error_pct) for n in names]
    score = [a[n].interval_score_pct - b[n].interval_score_pct for n in names]
    crps = [a[n].crps_pct - b[n].crps_pct for n in names]
    out = {}
    for key, groups in (("abs_error_pct", err), ("interval_score_95_pct", score), ("crps_pct", crps)):
        out[key] = {"mean": float(np.mean(np.concatenate(groups))), "bootstrap_95": list(bootstrap_interval(groups, n_boot=n_boot, seed=seed))}
    return out
