"""Lack of fit said aloud: the noise test of a fit under its error budget, and the Birge interval.

Under the budget every frequency's sigma is stated, so the chi-square of a right model follows
chi-square(dof) (independent Gaussian errors, the model linear over the interval). The base
model fails the noise test when ``P(chi2_dof >= chi2) < NOISE_TEST_LEVEL`` (1 %). Then the
formal 95 % interval (covariance ``(J^T W J)^-1``, normal quantile) is too narrow for the data's
scatter, and the interval is given twice: the formal one and the one scaled by the Birge ratio
``sqrt(chi2 / dof)`` (Student-t quantile with ``dof``: the package's ``"residual"`` basis). Which
to quote: the Birge-scaled one, which supposes the misfit is unstated noise in every mode alike;
if a missing mechanism causes it (``rotor-id diagnose``), neither covers the truth.

A one-parameter fit whose formal 95 % interval excludes every per-mode value (each mode alone
reproduced by a value outside it) is flagged too, whatever the chi-square says.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import scipy.special  # chdtrc and stdtrit are scipy.stats.chi2.sf and t.ppf: scipy.stats costs about 0.4 s CPU to import

__all__ = ["NOISE_TEST_LEVEL", "NoiseTest", "noise_test", "with_noise_test"]

#: The noise test's level: lack of fit when the chi-square's upper tail probability is below it.
NOISE_TEST_LEVEL = 0.01


@dataclass(frozen=True, eq=False)
class NoiseTest:
    """The noise test of one fit under its budget.

    ``chi2``, ``dof`` as the fit's; ``p_value`` the upper tail of chi-square(dof) at ``chi2``
    (NaN without dof); ``failed``: ``p_value < NOISE_TEST_LEVEL``; ``excludes_per_mode``: the
    formal interval excludes every per-mode value (one parameter); ``birge_ratio``
    ``sqrt(chi2/dof)``; ``ci95_birge`` (k, 2) SI units, the formal interval widened by the Birge
    ratio when it exceeds 1 (Student-t quantile), cut at the bounds; ``quote``: ``"birge"`` when
    the test failed or the interval excludes every per-mode value, else ``"formal"``.
    """

    chi2: float
    dof: int
    p_value: float
    failed: bool
    excludes_per_mode: bool
    birge_ratio: float
    ci95_birge: np.ndarray
    quote: str

    @property
    def lack_of_fit(self) -> bool:
        return self.failed or self.excludes_per_mode

    def to_dict(self) -> dict:
        num = _num
        return {"chi2": num(self.chi2), "dof": self.dof, "p_value": num(self.p_value), "level": NOISE_TEST_LEVEL,
                "failed": self.failed, "excludes_per_mode_values": self.excludes_per_mode,
                "birge_ratio": num(self.birge_ratio), "ci95_birge": [[num(a), num(b)] for a, b in self.ci95_birge],
                "quote": self.quote}


def _num(v: float) -> float | None:
    return float(v) if v is not None and math.isfinite(v) else None


def _birge_interval(result, ratio: float) -> np.ndarray:
    """The formal interval widened by ``ratio`` in the fit variable, Student-t quantile, cut at the bounds."""
    scale = max(ratio, 1.0) if math.isfinite(ratio) else math.nan
    quantile = float(scipy.special.stdtrit(result.dof, 0.975)) if result.dof > 0 else math.nan
    out = []
    for spec, value, se in zip(result.specs, result.values, result.stderr):
        u = spec.to_internal(float(value))
        slope = spec.value_gradient(value)
        half = quantile * scale * float(se) / abs(slope) if slope != 0 else math.nan
        lo, hi = spec.internal_bounds
        out.append((spec.from_internal(max(u - half, lo)), spec.from_internal(min(u + half, hi))))
    return np.array(out, float).reshape(len(out), 2)


def _excludes_every_per_mode_value(result) -> bool:
    if len(result.parameters) != 1:
        return False
    every = [float(v) for vals in result.per_mode_values for v in vals if v is not None and math.isfinite(v)]
    if not every:
        return False
    lo, hi = (float(x) for x in result.ci95[0])
    return all(v < lo or v > hi for v in every)


def noise_test(result) -> NoiseTest:
    """The noise test of a :class:`~rotor_id.fit.result.FitResult` whose sigma is stated."""
    chi2, dof = float(result.chi2), int(result.dof)
    p = float(scipy.special.chdtrc(dof, chi2)) if dof > 0 else math.nan
    failed = bool(dof > 0 and p < NOISE_TEST_LEVEL)
    ratio = math.sqrt(chi2 / dof) if dof > 0 else math.nan
    excludes = _excludes_every_per_mode_value(result)
    return NoiseTest(chi2, dof, p, failed, excludes, ratio, _birge_interval(result, ratio),
                     "birge" if failed or excludes else "formal")


def _sentences(test: NoiseTest, result) -> list[str]:
    out = []
    if test.failed:
        out.append(f"lack of fit: chi-square {test.chi2:.4g} on {test.dof} dof under the error budget "
                   f"(p = {test.p_value:.2g} < {NOISE_TEST_LEVEL:g}): the base model does not explain the data within "
                   f"the budget; quote the Birge-scaled interval (x{max(test.birge_ratio, 1.0):.3g}), and ask "
                   "rotor-id diagnose what is missing")
    if test.excludes_per_mode:
        out.append("lack of fit: the formal 95 % interval excludes every per-mode value (no mode alone is reproduced "
                   "by a value inside it): quote the Birge-scaled interval")
    if test.dof <= 0:
        out.append("no residual degrees of freedom: the noise test cannot be made")
    return out


def with_noise_test(result, budget, shape_budget=None):
    """``result`` with its budget (and its shapes' budget, ``None`` without), noise model ``"budget"``,
    noise test, ``lack_of_fit`` flag and sentences."""
    from .result import FLAGS

    test = noise_test(result)
    flags = set(result.flags) | ({"lack_of_fit"} if test.lack_of_fit else set())
    warnings = tuple(dict.fromkeys(list(result.warnings) + _sentences(test, result)))
    return dataclasses.replace(result, noise_model="budget", error_budget=budget, shape_error_budget=shape_budget,
                               shape_sigma_basis="budget" if shape_budget is not None else result.shape_sigma_basis,
                               noise_test=test,
                               flags=tuple(f for f in FLAGS if f in flags), warnings=warnings)
