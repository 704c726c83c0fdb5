"""The core parameter's unconstrained coordinate ``z``: where the population is normal.

``E_core`` and ``Kc`` span decades: ``z = log10(value)`` (a log-normal
population). ``pt`` is a fraction: ``z = logit(pt)`` (a logit-normal
population). Beyond a model's bounds the value is clamped: the frequencies
there are those at the bound (a saturated parameter, e.g. ``Kc`` past 1e15 N/m
is bonded).

>>> t = core_transform("Kc")
>>> t.to_z(1e10), round(t.to_value(10.0))
(10.0, 10000000000)
>>> p = core_transform("pt")
>>> round(p.to_value(p.to_z(0.3)), 12)
0.3
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core_models import core_model_of_parameter

__all__ = ["CoreTransform", "core_transform"]

#: Lowest pt of the logit coordinate (pt = 0 is z = -inf); 0.001 moves no frequency visibly.
PT_FLOOR = 1e-3


@dataclass(frozen=True)
class CoreTransform:
    """Map between a core parameter (SI units) and its coordinate ``z``.

    Attributes
    ----------
    parameter: ``"Kc"``, ``"E_core"`` or ``"pt"``.
    kind: ``"log10"`` or ``"logit"``.
    """

    parameter: str
    kind: str

    def to_z(self, value):
        """Parameter value(s) -> z (array or float)."""
        v = np.asarray(value, dtype=float)
        if self.kind == "log10":
            out = np.log10(v)
        else:
            v = np.clip(v, PT_FLOOR, 1.0 - PT_FLOOR)
            out = np.log(v / (1.0 - v))
        return float(out) if out.ndim == 0 else out

    def to_value(self, z):
        """z -> parameter value(s), SI units."""
        z = np.asarray(z, dtype=float)
        out = 10.0**z if self.kind == "log10" else 1.0 / (1.0 + np.exp(-z))
        return float(out) if out.ndim == 0 else out

    def dvalue_dz(self, z):
        """d value / d z at z."""
        v = self.to_value(z)
        return v * math.log(10.0) if self.kind == "log10" else v * (1.0 - v)

    def z_bounds(self, lower: float, upper: float) -> tuple[float, float]:
        """The model's parameter bounds in z (pt's 0 bound at :data:`PT_FLOOR`)."""
        return float(self.to_z(max(lower, PT_FLOOR) if self.kind == "logit" else lower)), float(self.to_z(upper))


def core_transform(parameter: str) -> CoreTransform:
    """The transform of a core parameter; an unknown one is a :class:`ModelError` listing the valid names."""
    return CoreTransform(parameter, core_model_of_parameter(parameter).population_transform)
