"""Internal consistency of the paper's Table 2: each ratio recomputed from the others.

Table 2 prints seven ratios to two decimals, so a ratio implied by others is
only known to an interval; :func:`implied_interval` propagates the +-0.005
rounding of each input (the functions are monotone in each input, so the
corners of the box bound the value). A printed value is *consistent* when it
lies within that interval widened by its own +-0.005.

Findings (see ``measurements/README.md``):

- ``H_CO/R_E = phi_CO/phi_E - 1`` holds for all nine rotors.
- The column printed as ``L_CH/phi_CO`` is not ``(L_CH/phi_CH)(phi_CH/phi_E)/(phi_CO/phi_E)``
  for any rotor, but it equals ``L_CH/H_CH`` with ``H_CH = (phi_CH - phi_E)/2``
  (the radial height of the plates, bore to outer diameter) within rounding
  for all eight rotors that print ``L_CH/phi_CH``: a mislabelled column.
- With a uniform shaft of diameter ``phi_E`` the printed ``M_T/M_SHAFT``
  would need a core (plus rings) denser than solid steel for six rotors:
  the shafts must be thinner outside the core.

>>> rows = {r.name: r for r in l_ch_over_phi_co_check()}
>>> round(rows["225IIP"].implied_as_labelled, 2), rows["225IIP"].stated
(1.42, 2.82)
>>> round(rows["225IIP"].implied_as_plate_height, 2), rows["225IIP"].consistent_as_plate_height
(2.81, True)
"""

from __future__ import annotations

import itertools
import statistics
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from .tables import GeometricRatios, table2

__all__ = [
    "ROUNDING",
    "implied_interval",
    "HcoCheck",
    "h_co_check",
    "LchPhiCoCheck",
    "l_ch_over_phi_co_check",
    "l_ch_over_phi_co_candidates",
    "l_ch_over_phi_ch_from_plate_height_column",
    "UniformShaftCheck",
    "uniform_shaft_check",
    "median_l_ch_over_phi_ch",
]

#: Half a unit of the last printed digit of Table 2.
ROUNDING = 0.005


def implied_interval(func: Callable[..., float], values: Sequence[float], half_width: float = ROUNDING) -> tuple[float, float]:
    """(min, max) of ``func(*values)`` over the box ``values +- half_width`` (func monotone in each argument)."""
    corners = [func(*(v + s * half_width for v, s in zip(values, signs))) for signs in itertools.product((-1.0, 1.0), repeat=len(values))]
    return min(corners), max(corners)


def _within(stated: float, interval: tuple[float, float]) -> bool:
    return interval[0] - ROUNDING - 1e-12 <= stated <= interval[1] + ROUNDING + 1e-12


# ------------------------------------------------------------------ H_CO / R_E
@dataclass(frozen=True)
class HcoCheck:
    """``H_CO/R_E`` as printed vs ``phi_CO/phi_E - 1``."""

    name: str
    stated: float
    implied: float
    consistent: bool


def h_co_check(ratios: dict[str, GeometricRatios] | None = None) -> tuple[HcoCheck, ...]:
    """H_CO = (phi_CO - phi_E)/2 and R_E = phi_E/2, so H_CO/R_E must be phi_CO/phi_E - 1."""
    ratios = table2() if ratios is None else ratios
    out = []
    for r in ratios.values():
        interval = implied_interval(lambda co: co - 1.0, [r.phi_co_over_phi_e])
        out.append(HcoCheck(r.name, r.h_co_over_r_e, r.phi_co_over_phi_e - 1.0, _within(r.h_co_over_r_e, interval)))
    return tuple(out)


# ------------------------------------------------------------------ L_CH / phi_CO
def _as_labelled(a: float, ch: float, co: float) -> float:
    return a * ch / co


def _as_plate_height(a: float, ch: float) -> float:
    # L_CH / ((phi_CH - phi_E)/2) = 2 (L_CH/phi_CH)(phi_CH/phi_E) / (phi_CH/phi_E - 1)
    return 2.0 * a * ch / (ch - 1.0)


@dataclass(frozen=True)
class LchPhiCoCheck:
    """The column printed ``L_CH/phi_CO`` vs two readings of it (NaN where ``L_CH/phi_CH`` is not given)."""

    name: str
    stated: float
    implied_as_labelled: float
    """(L_CH/phi_CH)(phi_CH/phi_E)/(phi_CO/phi_E)."""
    consistent_as_labelled: bool
    implied_as_plate_height: float
    """L_CH/H_CH with H_CH = (phi_CH - phi_E)/2, i.e. 2 (L_CH/phi_CH)(phi_CH/phi_E)/(phi_CH/phi_E - 1)."""
    consistent_as_plate_height: bool


def l_ch_over_phi_co_check(ratios: dict[str, GeometricRatios] | None = None) -> tuple[LchPhiCoCheck, ...]:
    """The ``L_CH/phi_CO`` column against its definition and against ``L_CH/H_CH``; rotors without L_CH/phi_CH skipped."""
    ratios = table2() if ratios is None else ratios
    out = []
    for r in ratios.values():
        if r.l_ch_over_phi_ch == 0.0:
            continue
        lab = implied_interval(_as_labelled, [r.l_ch_over_phi_ch, r.phi_ch_over_phi_e, r.phi_co_over_phi_e])
        ph = implied_interval(_as_plate_height, [r.l_ch_over_phi_ch, r.phi_ch_over_phi_e])
        out.append(
            LchPhiCoCheck(
                r.name,
                r.l_ch_over_phi_co,
                _as_labelled(r.l_ch_over_phi_ch, r.phi_ch_over_phi_e, r.phi_co_over_phi_e),
                _within(r.l_ch_over_phi_co, lab),
                _as_plate_height(r.l_ch_over_phi_ch, r.phi_ch_over_phi_e),
                _within(r.l_ch_over_phi_co, ph),
            )
        )
    return tuple(out)


def l_ch_over_phi_co_candidates(ratios: dict[str, GeometricRatios] | None = None) -> dict[str, tuple[float, float]]:
    """Candidate meanings of the printed ``L_CH/phi_CO`` column: ``{label: (min, max) of printed/candidate}``.

    Over the eight rotors with ``L_CH/phi_CH``; a true meaning gives a ratio of 1 for all.
    """
    ratios = table2() if ratios is None else ratios
    cands: dict[str, Callable[[GeometricRatios], float]] = {
        "L_CH/phi_CO (as labelled)": lambda r: r.l_ch_over_phi_ch * r.phi_ch_over_phi_e / r.phi_co_over_phi_e,
        "L_SHAFT/phi_CH": lambda r: r.l_ch_over_phi_ch / r.l_ch_over_l_shaft,
        "L_SHAFT/phi_CO": lambda r: r.l_ch_over_phi_ch * r.phi_ch_over_phi_e / r.phi_co_over_phi_e / r.l_ch_over_l_shaft,
        "L_CH/phi_E": lambda r: r.l_ch_over_phi_ch * r.phi_ch_over_phi_e,
        "L_CH/R_CO = 2 L_CH/phi_CO": lambda r: 2.0 * r.l_ch_over_phi_ch * r.phi_ch_over_phi_e / r.phi_co_over_phi_e,
        "L_CH/H_CO": lambda r: 2.0 * r.l_ch_over_phi_ch * r.phi_ch_over_phi_e / (r.phi_co_over_phi_e - 1.0),
        "L_CH/H_CH, H_CH = (phi_CH - phi_E)/2": lambda r: _as_plate_height(r.l_ch_over_phi_ch, r.phi_ch_over_phi_e),
    }
    rows = [r for r in ratios.values() if r.l_ch_over_phi_ch != 0.0]
    out = {}
    for label, func in cands.items():
        q = [r.l_ch_over_phi_co / func(r) for r in rows]
        out[label] = (min(q), max(q))
    return out


def l_ch_over_phi_ch_from_plate_height_column(r: GeometricRatios) -> float:
    """``L_CH/phi_CH`` recovered from the printed ``L_CH/phi_CO`` column read as ``L_CH/H_CH``.

    ``L_CH/phi_CH = (L_CH/H_CH)(phi_CH/phi_E - 1)/(2 phi_CH/phi_E)``; for 315IIP
    6.17 x 1.21 / 4.42 = 1.689.
    """
    ch = r.phi_ch_over_phi_e
    return r.l_ch_over_phi_co * (ch - 1.0) / (2.0 * ch)


# ------------------------------------------------------------------ uniform shaft
@dataclass(frozen=True)
class UniformShaftCheck:
    """M_T/M_SHAFT as printed vs what a uniform phi_E shaft with a solid-steel core annulus would give."""

    name: str
    stated: float
    solid_steel_bound: float
    """((phi_CH/phi_E)^2 - 1) L_CH/L_SHAFT: core + rings as solid steel over phi_E..phi_CH, shaft uniform phi_E."""
    density_over_steel: float
    """stated / bound: the effective density of core + rings over the core annulus, relative to the shaft steel."""

    @property
    def exceeds_solid_steel(self) -> bool:
        return self.density_over_steel > 1.0


def uniform_shaft_check(ratios: dict[str, GeometricRatios] | None = None) -> tuple[UniformShaftCheck, ...]:
    """If the shaft were one cylinder of diameter phi_E, M_T/M_SHAFT = (rho_core/rho_steel)((phi_CH/phi_E)^2 - 1) L_CH/L_SHAFT.

    A laminated core with bars (stacking factor < 1, aluminium or copper in the
    slots, ventilation channels) is lighter than solid steel, so
    ``density_over_steel > 1`` means the uniform-shaft reading is impossible.
    """
    ratios = table2() if ratios is None else ratios
    out = []
    for r in ratios.values():
        bound = (r.phi_ch_over_phi_e**2 - 1.0) * r.l_ch_over_l_shaft
        out.append(UniformShaftCheck(r.name, r.m_t_over_m_shaft, bound, r.m_t_over_m_shaft / bound))
    return tuple(out)


def median_l_ch_over_phi_ch(ratios: dict[str, GeometricRatios] | None = None) -> float:
    """Median of the printed L_CH/phi_CH over the rotors that give it (1.29)."""
    ratios = table2() if ratios is None else ratios
    return statistics.median(r.l_ch_over_phi_ch for r in ratios.values() if r.l_ch_over_phi_ch != 0.0)
