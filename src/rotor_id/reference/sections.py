"""Shear coefficients of a hollow circular section, re-implemented from the papers.

This is a deliberate, independent implementation of what ``rotor_id.fe.sections``
also computes: the exact reference solver must share no code with the finite
elements it checks, so a slip in one formula cannot hide in both. The forms
below are the ones printed in the papers (in the radii ``a`` outer and ``b``
inner), not the diameter-ratio forms of the FE module; the tests check them
against the published closed-form limits (solid section, thin tube).

* Cowper (1966), J. Appl. Mech. 33:335, Table 1, hollow circle, ``m = b/a``::

      k = 6 (1+nu) (1+m^2)^2 / ((7+6nu)(1+m^2)^2 + (20+12nu) m^2)

* Hutchinson (2001), J. Appl. Mech. 68:87, Eq. (50), hollow circle::

      k = 6 (a^2+b^2)^2 (1+nu)^2 / (7a^4 + 34a^2b^2 + 7b^4
            + nu (12a^4 + 48a^2b^2 + 12b^4) + nu^2 (4a^4 + 16a^2b^2 + 4b^4))

>>> round(cowper_hollow_circle(1.0, 0.0, 0.3), 6)        # 6(1+nu)/(7+6nu)
0.886364
>>> round(hutchinson_hollow_circle(1.0, 0.0, 0.3), 6)    # 6(1+nu)^2/(7+12nu+4nu^2)
0.925182
"""

from __future__ import annotations

from ..errors import ModelError

__all__ = ["cowper_hollow_circle", "hutchinson_hollow_circle", "shear_coefficient", "SHEAR_FORMULAS"]

SHEAR_FORMULAS = ("hutchinson", "cowper")


def cowper_hollow_circle(outer_radius_m: float, inner_radius_m: float, poisson_ratio: float) -> float:
    """Cowper's (1966) shear coefficient of a hollow circle, dimensionless."""
    m2 = (inner_radius_m / outer_radius_m) ** 2
    nu = poisson_ratio
    return 6.0 * (1.0 + nu) * (1.0 + m2) ** 2 / ((7.0 + 6.0 * nu) * (1.0 + m2) ** 2 + (20.0 + 12.0 * nu) * m2)


def hutchinson_hollow_circle(outer_radius_m: float, inner_radius_m: float, poisson_ratio: float) -> float:
    """Hutchinson's (2001) shear coefficient of a hollow circle, dimensionless (radii form as published)."""
    a2, b2, nu = outer_radius_m**2, inner_radius_m**2, poisson_ratio
    poly = a2 * a2 + 4.0 * a2 * b2 + b2 * b2
    den = 7.0 * a2 * a2 + 34.0 * a2 * b2 + 7.0 * b2 * b2 + nu * 12.0 * poly + nu * nu * 4.0 * poly
    return 6.0 * (a2 + b2) ** 2 * (1.0 + nu) ** 2 / den


def shear_coefficient(outer_diameter_m: float, inner_diameter_m: float, poisson_ratio: float, formula: str) -> float:
    """The named formula's coefficient for an annulus given by its diameters, dimensionless."""
    if formula == "hutchinson":
        return hutchinson_hollow_circle(0.5 * outer_diameter_m, 0.5 * inner_diameter_m, poisson_ratio)
    if formula == "cowper":
        return cowper_hollow_circle(0.5 * outer_diameter_m, 0.5 * inner_diameter_m, poisson_ratio)
    raise ModelError(f"unknown shear formula {formula!r}; expected one of {', '.join(SHEAR_FORMULAS)}")
