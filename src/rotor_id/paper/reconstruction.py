"""Reconstruct the nine rotor geometries of the paper from Table 1 (mass) and Table 2 (ratios).

The paper gives no drawings. Every length scales with the shaft diameter
under the core, phi_E: phi_CH and phi_CO follow from their ratios to phi_E,
L_CH = (L_CH/phi_CH) phi_CH, L_SHAFT = L_CH/(L_CH/L_SHAFT). The core mass
comes from a layered density model (yoke annulus phi_E..phi_CO of laminations;
tooth annulus phi_CO..phi_CH of laminations and cage bars), the two shorting
rings from a geometric rule, so M_T = M_CH + 2 M_AC is k phi_E^3 and
phi_E = (M_T/k)^(1/3) exactly, with M_SHAFT = mass/(1 + M_T/M_SHAFT) and
M_T = mass - M_SHAFT. The shaft is a seat of diameter phi_E under the core
and, outside it, a layout (:attr:`Assumptions.shaft_layout`) whose diameters
are solved so the shaft mass is M_SHAFT exactly. Every assumption is a named
field of :class:`Assumptions`. Lengths m, masses kg, densities kg/m^3.

>>> rotor = reconstruct("225IIP")
>>> round(rotor.total_mass_kg, 9)
70.0
>>> round(rotor.core_bore_m * 1e3, 1), round(rotor.core.length_m, 3)   # phi_E in mm, L_CH in m
(86.6, 0.192)
>>> [round(s.outer_diameter_m * 1e3, 1) for s in rotor.segments]     # d_out, phi_E, d_out in mm
[75.3, 86.6, 75.3]
>>> len(reconstruct("225IIP", Assumptions(shaft_layout="stepped")).segments)
5

Regenerate the committed files with
``python -m rotor_id.paper.reconstruction_files --out measurements/rotors --overwrite``
(:mod:`.reconstruction_files`: the files, the summary tables and the checks against other facts).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Literal

from ..errors import InputError, ModelError
from ..geometry import Core, Material, Ring, Rotor, ShaftSegment, annulus_area_m2
from .tables import GeometricRatios, RotorDescription, paper_rotor_names, table1, table2

__all__ = [
    "ShaftLayout",
    "Assumptions",
    "Reconstruction",
    "reconstruct",
    "reconstruct_details",
    "reconstruct_all",
    "layout_variants",
    "l_ch_over_phi_ch_for_core_diameter",
]

ShaftLayout = Literal["two_step", "stepped", "uniform"]
_LAYOUTS = ("two_step", "stepped", "uniform")


@dataclass(frozen=True)
class Assumptions:
    """Everything the reconstruction assumes beyond Tables 1 and 2; each field is one assumption.

    ``Assumptions()`` is the nominal set; change one field with
    ``dataclasses.replace`` (or :func:`layout_variants`) to see its effect.
    """

    steel_youngs_modulus_pa: float = 2.05e11
    """Young's modulus of the shaft steel, Pa (typical carbon steel; affects stiffness only)."""
    steel_poisson_ratio: float = 0.29
    """Poisson ratio of the shaft steel (shear correction only)."""
    steel_density_kg_m3: float = 7850.0
    """Density of the shaft steel and of the lamination sheet, kg/m^3 (sets M_SHAFT -> shaft diameters)."""
    stacking_factor: float = 0.96
    """Lamination stacking factor: steel volume / stack volume (sheet insulation and gaps)."""
    slot_fraction: float = 0.45
    """Fraction of the tooth annulus phi_CO..phi_CH cross-section that is rotor slots."""
    slot_fill_factor: float = 0.9
    """Fraction of the slot area filled with bar metal (die-cast aluminium or copper bars)."""
    aluminium_density_kg_m3: float = 2700.0
    """Density of aluminium bars and rings (Table 1 'aluminium bars'), kg/m^3."""
    copper_density_kg_m3: float = 8900.0
    """Density of copper bars and rings (Table 1 'copper bars'), kg/m^3."""
    axial_channel_yoke_fraction: float = 0.10
    """Fraction of the yoke (phi_E..phi_CO) mass removed by axial ventilation channels (rotors with axial channels)."""
    radial_duct_length_fraction: float = 0.0
    """Fraction of L_CH taken by radial ducts in spaced cores (560IIP only); 0: ducts not modelled, mass spread over L_CH."""
    ring_outer_over_phi_ch: float = 0.95
    """Shorting-ring rule: phi_AC = 0.95 phi_CH."""
    ring_inner_over_phi_co: float = 1.0
    """Shorting-ring rule: ring bore = 1.0 phi_CO (the ring covers the bar ends down to the yoke)."""
    ring_length_over_phi_ch: float = 0.10
    """Shorting-ring rule: L_AC = 0.10 phi_CH; rings are solid bar metal."""
    ring_cg_offset_over_length: float = 0.5
    """Shorting-ring rule: CG offset d = 0.5 L_AC from the end plate (ring flush against the stack)."""
    shaft_layout: ShaftLayout = "two_step"
    """Shaft outside the core: 'two_step' (one d_out each side), 'stepped' (journal + thinner end), 'uniform' (one diameter overall)."""
    drive_end_fraction: float = 0.5
    """Share of the outer shaft length L_SHAFT - L_CH on the left (x = 0, drive) end: 0.5 = core centred; 0.6 = 'asymmetric'."""
    stepped_journal_fraction: float = 0.4
    """'stepped' layout: journal (next to the core) length as a fraction of each outer part."""
    stepped_end_diameter_ratio: float = 0.85
    """'stepped' layout: shaft-end diameter / journal diameter."""
    l_ch_over_phi_ch_315iip: float = 1.69
    """L_CH/phi_CH of 315IIP (printed 0.00): the printed 'L_CH/phi_CO' column read as L_CH/((phi_CH - phi_E)/2), 6.17 x 1.21/4.42."""

    def __post_init__(self) -> None:
        def bad(name: str, why: str) -> InputError:
            return InputError(f"{why}, got {getattr(self, name)!r}", field=f"Assumptions.{name}")

        positive = (
            "steel_youngs_modulus_pa",
            "steel_density_kg_m3",
            "aluminium_density_kg_m3",
            "copper_density_kg_m3",
            "ring_outer_over_phi_ch",
            "ring_inner_over_phi_co",
            "ring_length_over_phi_ch",
            "stepped_end_diameter_ratio",
            "l_ch_over_phi_ch_315iip",
        )
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name == "shaft_layout":
                if value not in _LAYOUTS:
                    raise bad(f.name, f"must be one of {', '.join(_LAYOUTS)}")
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise bad(f.name, "must be a finite number")
            if f.name in positive and value <= 0.0:
                raise bad(f.name, "must be positive")
        if not 0.0 < self.steel_poisson_ratio < 0.5:
            raise bad("steel_poisson_ratio", "must lie strictly between 0 and 0.5")
        for name in ("stacking_factor", "slot_fraction", "slot_fill_factor", "ring_cg_offset_over_length"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise bad(name, "must lie between 0 and 1")
        for name in ("axial_channel_yoke_fraction", "radial_duct_length_fraction"):
            if not 0.0 <= getattr(self, name) < 1.0:
                raise bad(name, "must lie in [0, 1)")
        for name in ("drive_end_fraction", "stepped_journal_fraction"):
            if not 0.0 < getattr(self, name) < 1.0:
                raise bad(name, "must lie strictly between 0 and 1")

    def bar_density_kg_m3(self, bars: str) -> float:
        """Density of the bar and ring metal named in Table 1 ('aluminium' or 'copper'), kg/m^3."""
        return {"aluminium": self.aluminium_density_kg_m3, "copper": self.copper_density_kg_m3}[bars]

    def describe(self, name: str | None = None) -> str:
        """One line listing the assumptions (used as the TOML ``note``); ``name`` adds rotor-specific ones."""
        parts = [
            f"steel E={self.steel_youngs_modulus_pa:g} Pa nu={self.steel_poisson_ratio:g} rho={self.steel_density_kg_m3:g} kg/m3",
            f"stacking factor {self.stacking_factor:g}",
            f"slots {self.slot_fraction:g} of the tooth annulus phi_CO..phi_CH filled {self.slot_fill_factor:g} with bar metal",
            f"bars and rings aluminium {self.aluminium_density_kg_m3:g} / copper {self.copper_density_kg_m3:g} kg/m3 per Table 1",
            f"axial channels (where Table 1 lists them) remove {self.axial_channel_yoke_fraction:.0%} of the yoke (phi_E..phi_CO) mass",
            f"radial ducts (spaced cores) {self.radial_duct_length_fraction:.0%} of L_CH",
            f"rings phi_AC={self.ring_outer_over_phi_ch:g} phi_CH, bore {self.ring_inner_over_phi_co:g} phi_CO, "
            f"L_AC={self.ring_length_over_phi_ch:g} phi_CH, cg offset {self.ring_cg_offset_over_length:g} L_AC",
            f"shaft layout {self.shaft_layout}"
            + (
                f" (journal {self.stepped_journal_fraction:g} of each outer part, end diameter {self.stepped_end_diameter_ratio:g} x journal)"
                if self.shaft_layout == "stepped"
                else ""
            ),
            "core centred" if self.drive_end_fraction == 0.5 else f"left (drive-end) share of the outer length {self.drive_end_fraction:g}",
        ]
        if name is not None:
            desc = table1()[name]
            parts[3] = f"bars and rings {desc.bars} {self.bar_density_kg_m3(desc.bars):g} kg/m3 (Table 1)"
            parts[4] = (
                f"axial ventilation channels remove {self.axial_channel_yoke_fraction:.0%} of the yoke (phi_E..phi_CO) mass"
                if desc.has_axial_channels
                else "no axial ventilation channels (Table 1)"
            )
            if desc.has_radial_channels:
                parts[5] = f"radial ducts of the spaced core {self.radial_duct_length_fraction:.0%} of L_CH (0: mass spread over L_CH)"
            else:
                del parts[5]
        if name is not None and table2()[name].l_ch_over_phi_ch == 0.0:
            parts.append(f"L_CH/phi_CH={self.l_ch_over_phi_ch_315iip:g} assumed (Table 2 prints 0.00; see the README)")
        return "; ".join(parts)


def layout_variants(base: Assumptions | None = None) -> dict[str, Assumptions]:
    """The shaft-layout variants used for uncertainty bands: two_step (nominal), stepped, uniform, asymmetric."""
    base = Assumptions() if base is None else base
    return {
        "two_step": dataclasses.replace(base, shaft_layout="two_step"),
        "stepped": dataclasses.replace(base, shaft_layout="stepped"),
        "uniform": dataclasses.replace(base, shaft_layout="uniform"),
        "asymmetric": dataclasses.replace(base, shaft_layout="two_step", drive_end_fraction=0.6),
    }


@dataclass(frozen=True)
class Reconstruction:
    """A reconstructed rotor and the intermediate numbers (m, kg, kg/m^3)."""

    name: str
    assumptions: Assumptions
    rotor: Rotor
    phi_e_m: float
    phi_ch_m: float
    phi_co_m: float
    l_ch_m: float
    l_shaft_m: float
    l_ch_over_phi_ch: float
    """The value used (Table 2, or the 315IIP assumption)."""
    m_shaft_kg: float
    m_t_kg: float
    m_ch_kg: float
    m_ac_kg: float
    """Mass of one shorting ring."""
    phi_ac_m: float
    l_ac_m: float
    outer_diameters_m: tuple[float, ...]
    """two_step: (d_out,); stepped: (journal, end); uniform: (d_uniform,), which is then also the core bore."""

    @property
    def core_effective_density_kg_m3(self) -> float:
        """M_CH over the core annulus phi_E..phi_CH times L_CH, kg/m^3."""
        return self.m_ch_kg / (annulus_area_m2(self.phi_ch_m, self.phi_e_m) * self.l_ch_m)


# ------------------------------------------------------------------ mass model
def _unit_masses(desc: RotorDescription, r: GeometricRatios, a: Assumptions) -> tuple[float, float]:
    """(core mass per metre per phi_E^2, one ring's mass per phi_E^3) for phi_E = 1 m (kg/m^3 both)."""
    rho_s = a.steel_density_kg_m3 * a.stacking_factor
    rho_bar = a.bar_density_kg_m3(desc.bars)
    rho_yoke = rho_s * (1.0 - (a.axial_channel_yoke_fraction if desc.has_axial_channels else 0.0))
    rho_tooth = (1.0 - a.slot_fraction) * rho_s + a.slot_fraction * a.slot_fill_factor * rho_bar
    radial = a.radial_duct_length_fraction if desc.has_radial_channels else 0.0
    ch, co = r.phi_ch_over_phi_e, r.phi_co_over_phi_e
    core_per_length = (1.0 - radial) * (rho_yoke * annulus_area_m2(co, 1.0) + rho_tooth * annulus_area_m2(ch, co))
    ring_outer, ring_inner = a.ring_outer_over_phi_ch * ch, a.ring_inner_over_phi_co * co
    if ring_inner >= ring_outer:
        raise ModelError(
            f"{desc.name}: the ring rule gives a bore {ring_inner:.3g} phi_E not below its outer diameter "
            f"{ring_outer:.3g} phi_E (Assumptions.ring_outer_over_phi_ch / ring_inner_over_phi_co)"
        )
    ring = rho_bar * annulus_area_m2(ring_outer, ring_inner) * a.ring_length_over_phi_ch * ch
    return core_per_length, ring


def _lookup(name: str) -> tuple[RotorDescription, GeometricRatios]:
    if name not in table1():
        raise InputError(f"unknown rotor {name!r}; the paper's rotors are {', '.join(paper_rotor_names())}", field="name")
    return table1()[name], table2()[name]


def _l_ch_over_phi_ch(name: str, r: GeometricRatios, a: Assumptions) -> float:
    if r.l_ch_over_phi_ch != 0.0:
        return r.l_ch_over_phi_ch
    if name == "315IIP":
        return a.l_ch_over_phi_ch_315iip
    raise ModelError(f"{name}: Table 2 gives no L_CH/phi_CH and no assumption covers it")


def _masses(desc: RotorDescription, r: GeometricRatios) -> tuple[float, float]:
    """(M_SHAFT, M_T) from Table 1's mass and Table 2's M_T/M_SHAFT, kg."""
    m_shaft = desc.mass_kg / (1.0 + r.m_t_over_m_shaft)
    return m_shaft, desc.mass_kg - m_shaft


def _shaft_segments(
    a: Assumptions, where: str, *, m_shaft_kg: float, l_shaft_m: float, l_ch_m: float, phi_e_m: float, phi_co_m: float
) -> tuple[tuple[ShaftSegment, ...], float, tuple[float, ...]]:
    """The shaft of ``a.shaft_layout`` carrying ``m_shaft_kg`` (kg; lengths and diameters in m).

    Returns the segments from the left end, the core's bore diameter (m) and the diameters
    outside the core (m). :class:`~rotor_id.errors.ModelError` (prefixed by ``where``)
    when the layout cannot carry that mass.
    """
    rho = a.steel_density_kg_m3
    l_out = l_shaft_m - l_ch_m
    l_left, l_right = a.drive_end_fraction * l_out, (1.0 - a.drive_end_fraction) * l_out
    if a.shaft_layout == "uniform":
        d_u = math.sqrt(m_shaft_kg / (rho * math.pi / 4.0 * l_shaft_m))
        if d_u >= phi_co_m:
            raise ModelError(f"{where}: the uniform diameter {d_u:.4g} m would reach the yoke diameter phi_CO = {phi_co_m:.4g} m")
        return (ShaftSegment(l_shaft_m, d_u),), d_u, (d_u,)
    rest = m_shaft_kg - rho * annulus_area_m2(phi_e_m) * l_ch_m
    if rest <= 0.0:
        raise ModelError(
            f"{where}: the core seat alone (phi_E = {phi_e_m:.4g} m over L_CH = {l_ch_m:.4g} m) weighs more than "
            f"M_SHAFT = {m_shaft_kg:.4g} kg; no shaft outside the core can hold the printed M_T/M_SHAFT"
        )
    if a.shaft_layout == "two_step":
        d_out = math.sqrt(rest / (rho * math.pi / 4.0 * l_out))
        check, label = d_out, "the outer diameter d_out"
        left = (ShaftSegment(l_left, d_out),)
        right = (ShaftSegment(l_right, d_out),)
        outer = (d_out,)
    else:  # stepped
        j, e = a.stepped_journal_fraction, a.stepped_end_diameter_ratio
        d_j = math.sqrt(rest / (rho * math.pi / 4.0 * l_out * (j + (1.0 - j) * e**2)))
        d_end = e * d_j
        check, label = max(d_j, d_end), "the journal/end diameter"
        left = (ShaftSegment((1.0 - j) * l_left, d_end), ShaftSegment(j * l_left, d_j))
        right = (ShaftSegment(j * l_right, d_j), ShaftSegment((1.0 - j) * l_right, d_end))
        outer = (d_j, d_end)
    if check > phi_e_m:
        raise ModelError(
            f"{where}: {label} {check:.4g} m would exceed phi_E = {phi_e_m:.4g} m (shaft outside the core "
            "thicker than under it): the assumptions do not fit this rotor's M_T/M_SHAFT"
        )
    return left + (ShaftSegment(l_ch_m, phi_e_m),) + right, phi_e_m, outer


def reconstruct_details(name: str, assumptions: Assumptions | None = None) -> Reconstruction:
    """Reconstruct rotor ``name`` (a paper name, e.g. ``"355IIP(A)"``) and return it with the intermediate numbers.

    Raises :class:`~rotor_id.errors.ModelError` naming the rotor and the
    assumption when a solve has no valid answer (a seat heavier than the
    shaft, an outer diameter above phi_E, a uniform shaft wider than the yoke).
    """
    a = Assumptions() if assumptions is None else assumptions
    desc, r = _lookup(name)
    ratio = _l_ch_over_phi_ch(name, r, a)
    m_shaft, m_t = _masses(desc, r)
    core_unit, ring_unit = _unit_masses(desc, r, a)
    k = core_unit * ratio * r.phi_ch_over_phi_e + 2.0 * ring_unit  # M_T = k phi_E^3
    phi_e = (m_t / k) ** (1.0 / 3.0)
    phi_ch, phi_co = r.phi_ch_over_phi_e * phi_e, r.phi_co_over_phi_e * phi_e
    l_ch = ratio * phi_ch
    l_shaft = l_ch / r.l_ch_over_l_shaft
    m_ch, m_ac = core_unit * ratio * r.phi_ch_over_phi_e * phi_e**3, ring_unit * phi_e**3
    phi_ac, l_ac = a.ring_outer_over_phi_ch * phi_ch, a.ring_length_over_phi_ch * phi_ch
    ring_bore = a.ring_inner_over_phi_co * phi_co

    where = f"{name}: shaft_layout={a.shaft_layout!r}"
    segments, bore, outer = _shaft_segments(a, where, m_shaft_kg=m_shaft, l_shaft_m=l_shaft, l_ch_m=l_ch,
                                            phi_e_m=phi_e, phi_co_m=phi_co)
    l_left = a.drive_end_fraction * (l_shaft - l_ch)

    rings = tuple(
        Ring(side=side, length_m=l_ac, outer_diameter_m=phi_ac, mass_kg=m_ac,
             cg_offset_m=a.ring_cg_offset_over_length * l_ac, inner_diameter_m=ring_bore)
        for side in ("left", "right")
    )  # fmt: skip
    note = (
        f"Reconstruction, not a drawing: {name} rebuilt from the paper's Table 1 (mass {desc.mass_kg:g} kg) and "
        "Table 2 (ratios) by rotor_id.paper.reconstruction (see measurements/README.md). Assumptions: "
        + a.describe(name)
        + "."
    )
    try:
        rotor = Rotor(
            name=name,
            material=Material(a.steel_youngs_modulus_pa, a.steel_poisson_ratio, a.steel_density_kg_m3),
            segments=segments,
            core=Core(start_m=l_left, length_m=l_ch, outer_diameter_m=phi_ch, mass_kg=m_ch,
                      inner_diameter_m=bore, yoke_diameter_m=phi_co),
            rings=rings,
            note=note,
        )  # fmt: skip
    except InputError as err:
        raise ModelError(f"{where}: the reconstructed rotor is invalid: {err}") from None
    return Reconstruction(
        name=name, assumptions=a, rotor=rotor, phi_e_m=phi_e, phi_ch_m=phi_ch, phi_co_m=phi_co, l_ch_m=l_ch,
        l_shaft_m=l_shaft, l_ch_over_phi_ch=ratio, m_shaft_kg=m_shaft, m_t_kg=m_t, m_ch_kg=m_ch, m_ac_kg=m_ac,
        phi_ac_m=phi_ac, l_ac_m=l_ac, outer_diameters_m=outer,
    )  # fmt: skip


def reconstruct(name: str, assumptions: Assumptions | None = None) -> Rotor:
    """The reconstructed :class:`~rotor_id.geometry.Rotor` for paper rotor ``name`` (SI units)."""
    return reconstruct_details(name, assumptions).rotor


def reconstruct_all(assumptions: Assumptions | None = None) -> tuple[Rotor, ...]:
    """All nine reconstructed rotors in the paper's order."""
    return tuple(reconstruct(name, assumptions) for name in paper_rotor_names())


# ------------------------------------------------------------------ 315IIP
def l_ch_over_phi_ch_for_core_diameter(name: str, phi_ch_m: float, assumptions: Assumptions | None = None) -> float:
    """The L_CH/phi_CH that makes M_CH + 2 M_AC = M_T when phi_CH is fixed at ``phi_ch_m`` (m).

    With phi_E = phi_CH/(phi_CH/phi_E) the ring masses are known and the core
    mass is linear in L_CH. Used for the 315IIP frame-size alternative.
    """
    a = Assumptions() if assumptions is None else assumptions
    desc, r = _lookup(name)
    _, m_t = _masses(desc, r)
    core_unit, ring_unit = _unit_masses(desc, r, a)
    phi_e = phi_ch_m / r.phi_ch_over_phi_e
    l_ch = (m_t - 2.0 * ring_unit * phi_e**3) / (core_unit * phi_e**2)
    if l_ch <= 0.0:
        raise ModelError(f"{name}: with phi_CH = {phi_ch_m!r} m the rings alone outweigh M_T")
    return l_ch / phi_ch_m
