"""The diagnosis's tests: the noise test and likelihood-ratio tests with the chi-bar-square law.

With Gaussian errors of the stated standard deviations the weighted residual sum ``chi2`` of a
correct model with ``dof`` degrees of freedom follows a chi-square law (the **noise test**).
Adding ``k`` parameters to a model whose neutral values lie inside their ranges lowers ``chi2``
by a chi-square(k) amount under the smaller model (Wilks). When the neutral value of some of
them lies **on a bound** (an end mass of 0 kg cannot be negative), the statistic follows a
**chi-bar-square** law instead (Chernoff 1954; Self & Liang 1987): a mixture
``sum_j w_j chi2(k_i + j)`` over ``j = 0..k_b`` bounded parameters, with ``k_i`` interior ones.

- ``k_b = 1``: ``w = (1/2, 1/2)``;
- ``k_b = 2``: ``w = (1/4 - a, 1/2, 1/4 + a)``, ``a = asin(rho) / (2 pi)``, ``rho`` the
  correlation of the two bounded estimates (Kudo 1963; Shapiro 1985);
- ``k_b > 2``: the plain chi-square law of all ``k_i + k_b`` parameters is used, which is
  conservative (its tail is heavier than the chi-bar-square's), and the result says so.

A parameter identified only when another is off its neutral value (the centre of a lost-contact
zone of zero length) is not covered by either law (Davies 1977); it is counted as an interior
parameter, which makes the test conservative for it.

>>> round(lrt_p_value(2.706, n_interior=0, n_bounded=1), 3)   # half the chi-square(1) tail
0.05
>>> round(lrt_p_value(3.841, n_interior=1, n_bounded=0), 3)
0.05

**Power and the detection limit.** A mechanism of strength ``s`` missing from the base model
moves the data by ``d(s)`` (frequencies and, with shapes, amplitudes). With the base refitted, the
noise test's statistic on noisy data then follows a *noncentral* chi-square law with the same
``dof`` and noncentrality ``lambda(s) = |(I - P) d(s) / sigma|^2``: the weighted residual sum of
the base fit to the **noise-free** data (``P`` the fit's projection; linearised; ``sigma`` the
standard deviations the test is told, by default the error budget's totals). The test's power is
``P(chi2'(dof, lambda) > chi2.isf(ALPHA, dof))`` (:func:`noise_test_power`). The **detection
limit** is the strength at which that power is :data:`DETECTION_POWER` (one half):
``lambda(s) = detection_noncentrality(dof)`` (:func:`detection_noncentrality`, found by
:func:`detection_strength`). Setting ``lambda`` to the quantile ``chi2.isf(ALPHA, dof)`` itself
(the definition used before) gives a far higher power, 0.99 at ``dof = 35`` (where the 50 % point is 15.6, against the quantile 49.8):

>>> round(detection_noncentrality(35), 2), round(noise_test_power(chi2_quantile(35), 35), 3)
(15.63, 0.992)
"""

from __future__ import annotations

import math

import scipy.special

from ..errors import InputError

__all__ = ["ALPHA", "DETECTION_POWER", "noise_test", "chibar_weights", "lrt_p_value", "chi2_quantile",
           "noise_test_power", "detection_noncentrality", "detection_strength", "strength_for_noncentrality"]

#: Significance level of the noise test and of the likelihood-ratio tests.
ALPHA = 0.05
#: Power of the noise test at the detection limit (module docstring).
DETECTION_POWER = 0.5


def noise_test(chi2: float, dof: int) -> float:
    """Upper-tail probability of ``chi2`` under a chi-square law with ``dof`` degrees of freedom (NaN if dof < 1)."""
    if dof < 1:
        return float("nan")
    return _chi2_sf(chi2, dof)


def _chi2_sf(x: float, dof: int) -> float:
    """``scipy.stats.chi2.sf(x, dof)`` for ``dof >= 1`` (the same function, ``chdtrc``, without
    importing ``scipy.stats``: about 0.4 s of every command's start): 1 at and below 0, NaN for NaN."""
    return 1.0 if x <= 0.0 else float(scipy.special.chdtrc(dof, x))


def chibar_weights(n_bounded: int, rho: float = 0.0) -> tuple[float, ...] | None:
    """Mixture weights ``w_0..w_kb`` of the chi-bar-square law (module docstring); ``None`` beyond two."""
    if n_bounded == 0:
        return (1.0,)
    if n_bounded == 1:
        return (0.5, 0.5)
    if n_bounded == 2:
        a = math.asin(max(-1.0, min(1.0, float(rho)))) / (2.0 * math.pi)
        return (0.25 - a, 0.5, 0.25 + a)
    return None


def lrt_p_value(delta_chi2: float, *, n_interior: int, n_bounded: int, rho: float = 0.0) -> float:
    """Upper-tail probability of a chi-square drop ``delta_chi2`` under the smaller model.

    ``n_interior``, ``n_bounded``: the added parameters whose neutral value is inside, on a bound;
    ``rho``: the correlation of two bounded ones. NaN when nothing was added.
    """
    k = n_interior + n_bounded
    if k < 1:
        return float("nan")
    if delta_chi2 <= 0.0:
        return 1.0
    weights = chibar_weights(n_bounded, rho)
    if weights is None:
        return _chi2_sf(delta_chi2, k)
    total = 0.0
    for j, w in enumerate(weights):
        dof = n_interior + j
        total += w * (_chi2_sf(delta_chi2, dof) if dof > 0 else 0.0)
    return total


# ------------------------------------------------------------ power, detection limit
def chi2_quantile(dof: int, alpha: float = ALPHA) -> float:
    """The noise test's critical value: ``chi2.isf(alpha, dof)`` (the chi-square the test fires above)."""
    _check_dof_alpha(dof, alpha)
    return float(scipy.special.chdtri(dof, alpha))


def noise_test_power(noncentrality: float, dof: int, alpha: float = ALPHA) -> float:
    """Probability that the noise test at level ``alpha`` fires when the statistic follows a noncentral
    chi-square law with ``dof`` degrees of freedom and ``noncentrality`` (``alpha`` itself at 0)."""
    if not math.isfinite(noncentrality) or noncentrality < 0.0:
        raise InputError(f"noncentrality must be finite and >= 0, got {noncentrality!r}", field="noncentrality")
    q = chi2_quantile(dof, alpha)
    if noncentrality == 0.0:
        return alpha
    return float(1.0 - scipy.special.chndtr(q, dof, noncentrality))


def detection_noncentrality(dof: int, power: float = DETECTION_POWER, alpha: float = ALPHA) -> float:
    """The noncentrality at which the noise test (``dof``, level ``alpha``) has ``power`` (alpha < power < 1).

    Solved by bracketing (Brent) on :func:`noise_test_power`, which rises monotonically in the
    noncentrality; to 1e-10 relative.
    """
    _check_dof_alpha(dof, alpha)
    if not alpha < power < 1.0:
        raise InputError(f"power must lie strictly between alpha = {alpha} and 1, got {power!r}", field="power")
    import scipy.optimize  # the optimiser only here (every command imports this module)

    hi = 1.0
    while noise_test_power(hi, dof, alpha) < power:
        hi *= 2.0
    return float(scipy.optimize.brentq(lambda lam: noise_test_power(lam, dof, alpha) - power, 0.0, hi,
                                       xtol=1e-12, rtol=1e-10))


def detection_strength(noncentrality_of, dof: int, *, start: float, max_strength: float,
                       power: float = DETECTION_POWER, alpha: float = ALPHA, rtol: float = 0.03,
                       max_evaluations: int = 25) -> tuple[float, float, bool]:
    """The strength ``s`` at which the noise test has ``power``: ``noncentrality_of(s) = detection_noncentrality(dof)``.

    ``noncentrality_of(s)``: the base fit's chi-square on the noise-free data with the mechanism
    at strength ``s`` (> 0; about ``s^2`` for small effects). Returns ``(s, lambda(s), reached)``
    as :func:`strength_for_noncentrality`.
    """
    return strength_for_noncentrality(noncentrality_of, detection_noncentrality(dof, power, alpha), start=start,
                                      max_strength=max_strength, rtol=rtol, max_evaluations=max_evaluations)


def strength_for_noncentrality(noncentrality_of, target: float, *, start: float, max_strength: float,
                               rtol: float = 0.03, max_evaluations: int = 25,
                               points: list[tuple[float, float]] | None = None) -> tuple[float, float, bool]:
    """The strength ``s`` with ``noncentrality_of(s)`` within ``rtol`` of ``target`` (> 0).

    Secant steps in ``log s`` vs ``log lambda`` from ``start`` (``lambda ~ s^2`` for small effects),
    bracketed once a point on each side is known. ``points``: ``(s, lambda)`` already evaluated,
    extended in place (so searches for several targets share their evaluations). Returns
    ``(s, lambda(s), reached)``: ``reached`` is False when ``lambda(max_strength)`` stays below the
    target (then ``s = max_strength``) or the search did not converge (then the closest point).
    """
    if not 0.0 < start <= max_strength:
        raise InputError(f"need 0 < start <= max_strength, got start={start!r}, max_strength={max_strength!r}", field="start")
    if not (math.isfinite(target) and target > 0.0):
        raise InputError(f"target noncentrality must be finite and > 0, got {target!r}", field="target")
    points = [] if points is None else points
    s = start
    for _ in range(max_evaluations):
        near = [p for p in points if abs(p[1] / target - 1.0) < rtol]
        if near:
            return near[0][0], near[0][1], True
        below = [p for p in points if p[1] < target]
        above = [p for p in points if p[1] > target]
        if below and above:
            (s0, c0), (s1, c1) = max(below), min(above)
            c0 = max(c0, 1e-12 * target)
            w = (math.log(target) - math.log(c0)) / (math.log(c1) - math.log(c0))
            s = math.exp(math.log(s0) + w * (math.log(s1) - math.log(s0)))
        elif points:
            s_last, c_last = max(points) if below else min(points)
            s = s_last * math.sqrt(target / max(c_last, 1e-12 * target))
            if s >= max_strength:
                if any(p[0] >= max_strength for p in points):
                    return max_strength, max(points)[1], False
                s = max_strength
        points.append((s, float(noncentrality_of(s))))
    best = min(points, key=lambda p: abs(math.log(max(p[1], 1e-300) / target)))
    return best[0], best[1], False


def _check_dof_alpha(dof: int, alpha: float) -> None:
    if int(dof) != dof or dof < 1:
        raise InputError(f"dof must be a positive integer, got {dof!r}", field="dof")
    if not 0.0 < alpha < 1.0:
        raise InputError(f"alpha must lie in (0, 1), got {alpha!r}", field="alpha")
