"""The reconstruction band of a rotor: its uncertain geometry sampled within stated bounds.

A band is a box: each uncertain quantity of a :class:`~rotor_id.geometry_prior.GeometryPrior`
within :data:`BAND_SD` of its prior standard deviation around its nominal value. Two sources,
as for the fleet calibration:

- a user's rotor file with an ``[uncertainty]`` table (``docs/formats.md`` section 4):
  each dotted value path, ``file value +- BAND_SD sd``
  (:func:`~rotor_id.geometry_prior.uncertainty_geometry`);
- a paper rotor: the committed files in ``measurements/rotors`` carry **no** ``[uncertainty]``
  table (the paper gives no tolerances), so the band is the reconstruction's free choices,
  the :class:`~rotor_id.paper.reconstruction.Assumptions` fields of
  :data:`~rotor_id.paper.priors.PAPER_PRIORS` (plus the axial-channel and 315IIP rows where
  they apply; :func:`~rotor_id.paper.priors.paper_geometry`), each ``nominal +- BAND_SD sd``.
  One exception: the journal diameter share is one-sided, ``[0, BAND_SD sd]``, because the
  nominal ``two_step`` shaft is share 0 (a journal as thick as the rest of the shaft end).
  Every member holds Table 1's mass and Table 2's ratios exactly. The core position
  (``drive_end_fraction``) is no band field (see
  :data:`~rotor_id.paper.priors.NOT_NUISANCES`); the ``asymmetric`` layout variant of
  :func:`~rotor_id.paper.reconstruction.layout_variants` covers it.

:func:`sample_band` draws ``n`` members by a Latin hypercube with a fixed seed (every field's
range cut into ``n`` strata, one member in each), so the same call gives the same rotors.

>>> fields = band_fields(paper_geometry("225IIP"))
>>> [(f.name, round(f.low, 3), round(f.high, 3)) for f in fields][:2]
[('stepped_journal_fraction', 0.26, 0.54), ('journal_diameter_share', 0.0, 0.3)]
>>> band = sample_band(paper_geometry("225IIP"), 2)
>>> [m.label for m in band], round(band[0].rotor.total_mass_kg, 9)
(['sample_1', 'sample_2'], 70.0)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np
from scipy.stats import qmc

from ..errors import InputError, ModelError
from ..geometry import Rotor
from ..geometry_prior import GeometryPrior
from .priors import JOURNAL_SHARE, paper_geometry

__all__ = ["BAND_SD", "BAND_SEED", "BandField", "BandMember", "band_fields", "sample_band", "paper_band"]

#: Half-width of the band in prior standard deviations (the paper priors stay admissible to 3 sd).
BAND_SD = 2.0
#: Seed of the Latin hypercube (fixed: the band is part of a reproducible study).
BAND_SEED = 0


@dataclass(frozen=True)
class BandField:
    """One uncertain quantity of the band: its range ``[low, high]`` and nominal value (the value's unit).

    ``name``: a dotted value path (rotor file) or an ``Assumptions`` field (paper rotor); ``why``: the prior's reason.
    """

    name: str
    low: float
    high: float
    nominal: float
    why: str = ""


@dataclass(frozen=True)
class BandMember:
    """One reconstruction of the band: ``label``, ``kind`` (``"sample"``), the field values (own units), the rotor."""

    label: str
    kind: str
    values: tuple[tuple[str, float], ...]
    rotor: Rotor

    @property
    def values_map(self) -> dict[str, float]:
        return dict(self.values)


def band_fields(geometry: GeometryPrior, *, k_sd: float = BAND_SD) -> tuple[BandField, ...]:
    """The band's fields: each nuisance of ``geometry`` within ``k_sd`` prior sds of its nominal value.

    For a paper rotor the journal diameter share is ``[0, k_sd sd]`` (nominal 0: the two_step shaft).
    :class:`~rotor_id.errors.InputError` for a non-positive ``k_sd`` or a geometry without nuisances.
    """
    if not np.isfinite(k_sd) or k_sd <= 0.0:
        raise InputError(f"the band's half-width must be a positive number of sds, got {k_sd!r}", field="k_sd")
    if geometry.n == 0:
        raise InputError(f"{geometry.rotor.name}: no uncertain geometry (no [uncertainty] table, not a paper rotor): "
                         "no band to sample", file=geometry.rotor.source, field="uncertainty")
    out = []
    for p in geometry.priors:
        if geometry.source == "paper" and p.name == JOURNAL_SHARE:
            out.append(BandField(p.name, 0.0, k_sd * p.sd, 0.0, p.why + "; one-sided: the nominal two_step shaft is 0"))
        else:
            out.append(BandField(p.name, p.mean - k_sd * p.sd, p.mean + k_sd * p.sd, p.mean, p.why))
    return tuple(out)


def _rebuild(geometry: GeometryPrior, values: Mapping[str, float], label: str) -> Rotor:
    """The rotor at nuisance ``values`` (own units), through the prior's own rebuild."""
    delta = [(values[p.name] - p.mean) / p.sd for p in geometry.priors]
    try:
        return geometry.rebuild(delta)
    except (InputError, ModelError) as err:
        raise ModelError(f"{geometry.rotor.name}: band member {label} ({dict(values)}) is no valid rotor: {err}") from None


def sample_band(geometry: GeometryPrior, n: int, *, seed: int = BAND_SEED, k_sd: float = BAND_SD) -> tuple[BandMember, ...]:
    """``n`` members of the band of ``geometry`` (a Latin hypercube over :func:`band_fields`, ``seed`` fixed).

    Labels ``sample_1`` .. ``sample_n``; ``n = 0`` gives none. A member that is no valid rotor is a
    :class:`~rotor_id.errors.ModelError` naming the rotor, the member and its values.
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise InputError(f"the number of band members must be a non-negative integer, got {n!r}", field="n")
    fields = band_fields(geometry, k_sd=k_sd)
    if n == 0:
        return ()
    u = qmc.LatinHypercube(d=len(fields), rng=np.random.default_rng(seed)).random(int(n))
    members = []
    for i, row in enumerate(u):
        values = tuple((f.name, float(f.low + x * (f.high - f.low))) for f, x in zip(fields, row))
        label = f"sample_{i + 1}"
        members.append(BandMember(label, "sample", values, _rebuild(geometry, dict(values), label)))
    return tuple(members)


def paper_band(name: str, n: int, *, seed: int = BAND_SEED, k_sd: float = BAND_SD) -> tuple[BandMember, ...]:
    """:func:`sample_band` of paper rotor ``name``'s reconstruction choices (module docstring)."""
    return sample_band(paper_geometry(name), n, seed=seed, k_sd=k_sd)
