"""Profile-likelihood intervals of one rotor's core parameter, open where the parameter saturates.

For one rotor, ``D(z) = -2 [l(z) - max l]`` with ``l(z) = log p(y | z, sigma_model)``
(geometry integrated, :mod:`.likelihood`; ``sigma_model`` fixed at the
calibration's estimate, i.e. profiled). The 95 % interval is ``D <= 3.841``
(chi-square, 1 dof). When that set reaches an end of the parameter's range
(``Kc`` running to its bound: the frequencies no longer change) the interval is
open on that side: ``open_upper`` / ``open_lower`` and the bound as its end.
A least-squares interval from the curvature at the optimum says nothing there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .likelihood import RotorData, log_likelihood_grid

__all__ = ["ProfileInterval", "profile_interval", "single_rotor_profile", "CHI2_95_1DOF"]

CHI2_95_1DOF = 3.841


@dataclass(frozen=True)
class ProfileInterval:
    """A 95 % profile-likelihood interval, in the parameter's SI units.

    Attributes
    ----------
    best: the maximum-likelihood value.
    lower, upper: the interval's ends (a bound of the range where open).
    open_lower, open_upper: the data bound the parameter on that side not at all (saturated).
    disjoint: the set ``D <= 3.841`` has more than one piece (reported as its hull).
    """

    best: float
    lower: float
    upper: float
    open_lower: bool
    open_upper: bool
    disjoint: bool

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in ("best", "lower", "upper", "open_lower", "open_upper", "disjoint")}


def profile_interval(data: RotorData, sigma_model: float, bias=None) -> ProfileInterval:
    """The 95 % profile interval of ``data``'s core parameter at ``sigma_model`` (and a mode-wise ``bias`` (m,), default none)."""
    ll = log_likelihood_grid(data, [sigma_model], None if bias is None else np.asarray(bias, float)[None])[0]
    dev = -2.0 * (ll - ll.max())
    inside = np.flatnonzero(dev <= CHI2_95_1DOF)
    z, t = data.zq, data.table.transform
    return ProfileInterval(
        best=float(t.to_value(z[int(np.argmax(ll))])),
        lower=float(t.to_value(z[inside[0]])),
        upper=float(t.to_value(z[inside[-1]])),
        open_lower=bool(inside[0] == 0),
        open_upper=bool(inside[-1] == z.size - 1),
        disjoint=bool(np.any(np.diff(inside) > 1)),
    )


def single_rotor_profile(geometry, measured, model: str, *, sigma_model: float = 0.0, element_length_m: float | None = None) -> ProfileInterval:
    """Profile interval of one rotor's own fit: its surrogate, its measured modes (pairing by order), geometry integrated.

    ``sigma_model`` 0 (default): the measurement uncertainty alone, as a least-squares fit would use.
    """
    from ..fit.noise import standard_uncertainty_hz
    from .likelihood import rotor_data
    from .table import build_table

    f = np.asarray(measured.frequencies_hz, dtype=float)
    table = build_table(geometry, model, f.size, element_length_m=element_length_m)
    return profile_interval(rotor_data(table, f, standard_uncertainty_hz(f, measured.std_hz) / f), sigma_model)
