"""The paper reconstructions' free choices as geometry nuisances with normal priors.

A paper rotor's uncertain geometry is what its reconstruction had to choose
(:class:`rotor_id.paper.reconstruction.Assumptions` fields, :data:`PAPER_PRIORS`), on the
``stepped`` shaft layout. Every rebuilt rotor is a full reconstruction, so it holds Table 1's
mass and Table 2's ratios exactly (to 1e-9, well within their printed rounding) at any value of
the nuisances. The prior is a :class:`~rotor_id.geometry_prior.GeometryPrior` (the fleet
calibration's and the band's input) whose rebuild is the reconstruction's.

>>> g = paper_geometry("225IIP")
>>> [p.name for p in g.priors][:3]
['stepped_journal_fraction', 'journal_diameter_share', 'ring_length_over_phi_ch']
>>> round(g.rebuild([0.0] * len(g.priors)).total_mass_kg, 9)
70.0
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Mapping

import numpy as np

from ..errors import InputError, ModelError
from ..geometry import Rotor
from ..geometry_prior import GeometryPrior, NuisancePrior
from .reconstruction import Assumptions, reconstruct, reconstruct_details
from .tables import table1, table2

__all__ = ["PAPER_PRIORS", "PAPER_LAYOUT", "NOT_NUISANCES", "JOURNAL_SHARE", "AXIAL_CHANNEL_PRIOR", "L_CH_315IIP_PRIOR",
           "PaperGeometryPrior", "paper_geometry"]

#: Not an Assumptions field: the journal diameter d_j = d_out + s (phi_E - d_out), with d_out the
#: two_step diameter at the same assumptions; the end diameter then follows from the shaft mass,
#: so every value in [0, 1] is a valid shaft (journal never above phi_E, end never above journal).
JOURNAL_SHARE = "journal_diameter_share"
#: Prior mean of :data:`JOURNAL_SHARE` (0.5: halfway between a plain two_step shaft and a journal as thick as the seat).
JOURNAL_SHARE_MEAN = 0.5

#: Shaft layout on which the paper priors act: 'stepped' holds 'two_step' as end ratio 1.
PAPER_LAYOUT = "stepped"

#: (Assumptions field, prior sd, why). Means are the nominal assumptions. Every choice keeps
#: Tables 1-2 exactly; sds chosen so that +-3 sd stays physically admissible.
PAPER_PRIORS: tuple[tuple[str, float, str], ...] = (
    ("stepped_journal_fraction", 0.07, "journal share of each outer shaft part: no drawing; 0.19-0.61 at +-3 sd"),
    (JOURNAL_SHARE, 0.15, "journal diameter between the two_step d_out (0) and phi_E (1); 0.05-0.95 at +-3 sd"),
    ("ring_length_over_phi_ch", 0.025, "shorting-ring length / phi_CH: cast rings 0.025-0.175 at +-3 sd"),
    ("ring_outer_over_phi_ch", 0.015, "shorting-ring outer diameter / phi_CH: 0.905-0.995 at +-3 sd"),
    ("stacking_factor", 0.01, "lamination stacking factor: 0.93-0.99 at +-3 sd"),
    ("slot_fraction", 0.06, "slot share of the tooth annulus: 0.27-0.63 at +-3 sd"),
    ("slot_fill_factor", 0.04, "bar metal share of a slot: 0.78-1.0 at +-3 sd (cut at 1 by the reconstruction)"),
    ("steel_youngs_modulus_pa", 4.0e9, "shaft steel modulus 205 GPa +-12 GPa at 3 sd (carbon and alloy steels)"),
)
#: Not a nuisance: the core position (``drive_end_fraction``). The reconstructed rotors are
#: mirror-symmetric, so every frequency is an even function of the core's offset from the centre:
#: its derivative at the centred nominal is zero and a linearisation sees nothing, while a 0.1
#: offset moves 225IIP's fourth frequency by 33 % (a veering symmetric/antisymmetric pair); the
#: measured linearisation error at +-2 sd (0.05) was 25 % (225IIP) and 20 % (400IIP). It stays at
#: the centred value; the ``asymmetric`` layout variant of the reconstruction is the way to see it.
NOT_NUISANCES = ("drive_end_fraction",)
#: Only where Table 1 lists axial channels.
AXIAL_CHANNEL_PRIOR = ("axial_channel_yoke_fraction", 0.03, "yoke mass removed by axial channels: 0-0.19 at +-3 sd")
#: Only 315IIP (Table 2 prints 0.00): the alternatives of the reconstruction span 1.29-2.24.
#: The one nuisance the linear surrogate carries badly: +-2 sd move 315IIP's frequencies by up to 52 % (modes
#: reorder as the core lengthens) and the linearisation misses by 17 % at +-2 sd, 14 % at joint prior draws
#: (measured; in log the miss was 20 %). Kept, because the reconstruction's alternatives span it; its
#: posterior is the least reliable figure of the study.
L_CH_315IIP_PRIOR = ("l_ch_over_phi_ch_315iip", 0.2, "315IIP's missing L_CH/phi_CH: 1.69 +-0.6 at 3 sd spans the README's alternatives 1.29-2.24")


@dataclass(frozen=True, eq=False)
class PaperGeometryPrior(GeometryPrior):
    """A paper rotor's prior (``source="paper"``): rebuilt by reconstructing it at the nuisances' values."""

    def rebuilt(self, values: Mapping[str, float]) -> Rotor:
        try:
            return reconstruct(self.paper_name, _paper_assumptions(self.paper_name, self.assumptions, dict(values)))
        except InputError as err:
            raise ModelError(f"{self.paper_name}: geometry nuisances {dict(values)} invalid: {err}") from None


def _paper_assumptions(name: str, base: Assumptions, values: dict[str, float]) -> Assumptions:
    """Assumptions at nuisance ``values``: the journal share turned into the stepped end-diameter ratio."""
    values = dict(values)
    share = values.pop(JOURNAL_SHARE, None)
    a = dataclasses.replace(base, **values)
    if share is None:
        return a
    plain = reconstruct_details(name, dataclasses.replace(a, shaft_layout="two_step"))
    d_out, phi_e, j = plain.outer_diameters_m[0], plain.phi_e_m, a.stepped_journal_fraction
    if not 0.0 <= share < 1.0:
        raise ModelError(f"{name}: {JOURNAL_SHARE} = {share!r} outside [0, 1): no shaft holds the printed M_T/M_SHAFT")
    d_j = d_out + share * (phi_e - d_out)
    ratio_sq = ((d_out / d_j) ** 2 - j) / (1.0 - j)
    if ratio_sq <= 0.0:
        raise ModelError(f"{name}: journal {d_j:.4g} m over a {j:.3g} share of the outer length leaves no mass for the shaft ends")
    return dataclasses.replace(a, stepped_end_diameter_ratio=float(np.sqrt(ratio_sq)))


def paper_geometry(name: str, assumptions: Assumptions | None = None) -> PaperGeometryPrior:
    """Nuisances of paper rotor ``name``: the reconstruction's free choices (:data:`PAPER_PRIORS`), stepped layout."""
    base = dataclasses.replace(Assumptions() if assumptions is None else assumptions, shaft_layout=PAPER_LAYOUT)
    rows = list(PAPER_PRIORS)
    if table1()[name].has_axial_channels:
        rows.append(AXIAL_CHANNEL_PRIOR)
    if table2()[name].l_ch_over_phi_ch == 0.0:
        rows.append(L_CH_315IIP_PRIOR)
    priors = tuple(
        NuisancePrior(field, JOURNAL_SHARE_MEAN if field == JOURNAL_SHARE else float(getattr(base, field)), sd, why)
        for field, sd, why in rows
    )
    nominal = _paper_assumptions(name, base, {p.name: p.mean for p in priors})
    return PaperGeometryPrior(reconstruct(name, nominal), priors, "paper", paper_name=name, assumptions=base)
