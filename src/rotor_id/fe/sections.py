"""Circular-section properties and Timoshenko shear coefficients.

Written with plain arithmetic only, so every function accepts floats or CasADi
symbols alike (the equivalent-diameter model differentiates through them).

Two shear-coefficient formulas for a hollow circular section, with
``m = inner/outer`` diameter ratio and Poisson ratio ``nu``:

* Cowper (1966), J. Appl. Mech. 33:335::

      kappa = 6 (1+nu) (1+m^2)^2 / ((7+6 nu)(1+m^2)^2 + (20+12 nu) m^2)

* Hutchinson (2001), J. Appl. Mech. 68:87::

      kappa = 6 (1+nu)^2 (1+m^2)^2 / ((7+12 nu+4 nu^2)(1+m^2)^2 + 4 m^2 (5+6 nu+2 nu^2))

For a solid section (m = 0) these reduce to 6(1+nu)/(7+6nu) and
6(1+nu)^2/(7+12nu+4nu^2):

>>> round(shear_coefficient(0.0, 0.3, "cowper"), 6), round(shear_coefficient(0.0, 0.3, "hutchinson"), 6)
(0.886364, 0.925182)
>>> round(shear_coefficient(0.999, 0.3, "cowper"), 4)   # thin tube tends to 2(1+nu)/(4+3nu)
0.5306
"""

from __future__ import annotations

import math
from typing import Any, Literal

ShearFormula = Literal["hutchinson", "cowper"]
SHEAR_FORMULAS: tuple[str, ...] = ("hutchinson", "cowper")

__all__ = [
    "ShearFormula",
    "SHEAR_FORMULAS",
    "shear_coefficient",
    "area_m2",
    "second_moment_m4",
]


def shear_coefficient(diameter_ratio: Any, poisson_ratio: float, formula: ShearFormula) -> Any:
    """Timoshenko shear coefficient of a hollow circular section (dimensionless).

    ``diameter_ratio`` is inner/outer diameter (0 for solid), a float or a CasADi expression.
    """
    m2 = diameter_ratio * diameter_ratio
    c = (1.0 + m2) ** 2
    nu = poisson_ratio
    if formula == "cowper":
        return 6.0 * (1.0 + nu) * c / ((7.0 + 6.0 * nu) * c + (20.0 + 12.0 * nu) * m2)
    if formula == "hutchinson":
        return 6.0 * (1.0 + nu) ** 2 * c / ((7.0 + 12.0 * nu + 4.0 * nu**2) * c + 4.0 * m2 * (5.0 + 6.0 * nu + 2.0 * nu**2))
    raise ValueError(f"unknown shear formula {formula!r}; expected one of {SHEAR_FORMULAS}")


def area_m2(outer_diameter_m: Any, inner_diameter_m: Any = 0.0) -> Any:
    """Annulus area, m^2 (floats or CasADi expressions)."""
    return math.pi / 4.0 * (outer_diameter_m**2 - inner_diameter_m**2)


def second_moment_m4(outer_diameter_m: Any, inner_diameter_m: Any = 0.0) -> Any:
    """Annulus second moment of area about a diameter, m^4 (floats or CasADi expressions)."""
    return math.pi / 64.0 * (outer_diameter_m**4 - inner_diameter_m**4)
