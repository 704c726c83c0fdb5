"""Geometry nuisance parameters with normal priors, and the rotor rebuilt at given values.

A calibration treats a rotor's uncertain geometry as nuisance parameters
``g_k ~ Normal(mean_k, sd_k)``, written in standardised form
``delta_k = (g_k - mean_k) / sd_k ~ Normal(0, 1)``. Here the prior itself and the source every
rotor file has: :func:`uncertainty_geometry`, a rotor file's ``[uncertainty]`` table
(``docs/formats.md`` section 4), each dotted path a nuisance centred on the file's value (zero
uncertainties are left fixed). The paper reconstructions' free choices are a prior of their
own, in the paper's layer (:func:`rotor_id.paper.priors.paper_geometry`): a subclass that
rebuilds the reconstruction instead of replacing values (:meth:`GeometryPrior.rebuilt`).

>>> from rotor_id.geometry import Material, Rotor, ShaftSegment
>>> bar = Rotor("bar", Material(2.1e11, 0.3, 7800.0), (ShaftSegment(1.0, 0.05),))
>>> g = no_geometry(bar)
>>> g.n, g.source, g.rebuild([]) is bar
(0, 'none', True)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from .errors import ModelError
from .geometry import Rotor
from .value_paths import get_value, replace_value

__all__ = ["NuisancePrior", "GeometryPrior", "no_geometry", "uncertainty_geometry"]


@dataclass(frozen=True)
class NuisancePrior:
    """One geometry nuisance: ``Normal(mean, sd)`` in the value's own unit.

    Attributes
    ----------
    name: a dotted value path (user rotors) or an ``Assumptions`` field (paper rotors).
    mean: prior mean (the file's value or the nominal assumption).
    sd: prior standard deviation, same unit (> 0).
    why: where the prior comes from.
    """

    name: str
    mean: float
    sd: float
    why: str = ""


@dataclass(frozen=True, eq=False)
class GeometryPrior:
    """A rotor with its geometry nuisances.

    Attributes
    ----------
    rotor: the rotor at the prior means.
    priors: the nuisances, in the order of ``delta``.
    source: ``"uncertainty"`` (value paths), ``"paper"`` (reconstruction assumptions) or ``"none"``.
    paper_name: the paper rotor's name (``source="paper"``), else ``None``.
    assumptions: the reconstruction's base assumptions (``source="paper"``), else ``None``.
    """

    rotor: Rotor
    priors: tuple[NuisancePrior, ...]
    source: str
    paper_name: str | None = None
    assumptions: object | None = None

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.priors)

    @property
    def n(self) -> int:
        return len(self.priors)

    def values(self, delta: Sequence[float]) -> dict[str, float]:
        """Nuisance values (own units) at standardised deviations ``delta`` (n,)."""
        d = np.asarray(delta, dtype=float).ravel()
        if d.size != self.n:
            raise ModelError(f"{self.rotor.name}: {self.n} geometry nuisances, got {d.size} deviations")
        return {p.name: p.mean + p.sd * float(x) for p, x in zip(self.priors, d)}

    def rebuild(self, delta: Sequence[float]) -> Rotor:
        """The rotor at standardised deviations ``delta``: a ModelError/InputError names the rotor if invalid."""
        return self.rebuilt(self.values(delta))

    def rebuilt(self, values: Mapping[str, float]) -> Rotor:
        """The rotor at nuisance ``values`` (own units): each a value path of :attr:`rotor` replaced."""
        if self.source == "paper":
            raise ModelError(f"{self.rotor.name}: a paper prior rebuilds its reconstruction: make it with rotor_id.paper.priors.paper_geometry")
        rotor = self.rotor
        for path, value in values.items():
            rotor = replace_value(rotor, path, value)
        return rotor


def no_geometry(rotor: Rotor) -> GeometryPrior:
    """A rotor whose geometry is taken as exact."""
    return GeometryPrior(rotor, (), "none")


def uncertainty_geometry(rotor: Rotor) -> GeometryPrior:
    """Nuisances from the rotor's ``[uncertainty]`` table: ``Normal(file value, stated sd)`` per path (sd 0: fixed)."""
    priors = tuple(
        NuisancePrior(path, get_value(rotor, path), sd, "rotor file [uncertainty]")
        for path, sd in rotor.uncertainty_map.items()
        if sd > 0.0
    )
    return GeometryPrior(rotor, priors, "uncertainty" if priors else "none")
