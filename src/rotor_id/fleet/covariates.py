"""Covariates of the population: Table 2's ratios, computed from a rotor's geometry.

The same numbers the paper prints in Table 2, but taken from the rotor itself,
so a user's rotor (and the next, untested one) has them too. Masses kg, lengths m.

>>> from rotor_id.io import load_rotor
>>> from rotor_id.paper.tables import rotors_dir
>>> round(rotor_ratios(load_rotor(rotors_dir() / "225IIP.toml"))["phi_ch_over_phi_e"], 2)   # Table 2: 2.58
2.58
"""

from __future__ import annotations

from ..errors import InputError
from ..geometry import Rotor

__all__ = ["COVARIATES", "rotor_ratios", "covariate_values"]

#: Names of the available covariates (Table 2's columns, as :class:`rotor_id.paper.tables.GeometricRatios` names them).
COVARIATES = ("phi_ch_over_phi_e", "phi_co_over_phi_e", "l_ch_over_phi_ch", "l_ch_over_l_shaft", "m_t_over_m_shaft")


def rotor_ratios(rotor: Rotor) -> dict[str, float]:
    """Table 2's ratios of ``rotor`` (with a core): phi_CH/phi_E, phi_CO/phi_E, L_CH/phi_CH, L_CH/L_SHAFT, M_T/M_SHAFT."""
    core = rotor.core
    bore = rotor.core_bore_m
    m_t = rotor.total_mass_kg - rotor.shaft_mass_kg
    return {
        "phi_ch_over_phi_e": core.outer_diameter_m / bore,
        "phi_co_over_phi_e": (core.yoke_diameter_m or core.outer_diameter_m) / bore,
        "l_ch_over_phi_ch": core.length_m / core.outer_diameter_m,
        "l_ch_over_l_shaft": core.length_m / rotor.shaft_length_m,
        "m_t_over_m_shaft": m_t / rotor.shaft_mass_kg,
    }


def covariate_values(rotor: Rotor, names) -> tuple[float, ...]:
    """The named covariates of ``rotor``; an unknown name is an :class:`InputError` listing the valid ones."""
    bad = [n for n in names if n not in COVARIATES]
    if bad:
        raise InputError(f"unknown covariate(s) {bad}; valid: {', '.join(COVARIATES)}", field="covariates")
    if rotor.core is None:
        raise InputError("a covariate needs the rotor's [core]", file=rotor.source, field="core")
    ratios = rotor_ratios(rotor)
    return tuple(ratios[n] for n in names)
