"""The physical ceiling of a rotor's frequencies: how stiff can its laminated core possibly be?

The stiffest physically admissible core is the full stack perfectly bonded to
the shaft and made of the shaft's own steel: the ``unbranched`` model with
``E_core`` equal to the shaft's Young's modulus, full section. No core model
within its admissible range can exceed it, mode by mode: a branched core
(links that leave the sections free to rotate) is the bonded one with a
constraint released, so by the Courant-Fischer minimax theorem each of its
eigenvalues lies at or below the bonded one's, for every ``Kc``; an
unbranched core with ``E_core`` below the steel's is softer term by term.
A measured frequency above the ceiling therefore says that the rotor's
geometry or mass (the drawing, the reconstruction) is wrong, not the core
parameter.

The floor is the core as dead mass bonded to the shaft (``unbranched`` at
its lowest ``E_core``): the frequencies of a core that adds no stiffness. It
is a reference, not a bound for every model: a branched core on a very soft
layer decouples, and its shaft modes rise towards the bare shaft's.

>>> from rotor_id.io import load_rotor
>>> from rotor_id.paper.tables import rotors_dir
>>> lim = core_limits(load_rotor(rotors_dir() / "225IIP.toml"))
>>> bool((lim.ceiling_hz > lim.floor_hz).all()), lim.ceiling_hz.shape
(True, (4,))
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry import Rotor

__all__ = ["CoreLimits", "core_limits", "ceiling_hz", "beyond_ceiling"]


@dataclass(frozen=True, eq=False)
class CoreLimits:
    """Frequencies of the stiffest and of the stiffness-free core, ascending, shape (n_modes,), Hz."""

    rotor: str
    ceiling_hz: np.ndarray
    floor_hz: np.ndarray


def _bonded_full_hz(rotor: Rotor, n_modes: int, element_length_m: float | None, *, floor: bool) -> tuple[np.ndarray, ...]:
    """The full-section bonded core's first ``n_modes`` frequencies (Hz, each shape (n_modes,)): at the shaft
    steel's modulus (the ceiling), then, with ``floor``, at the model's lowest ``E_core`` (the dead mass)."""
    from ..models import build_model
    from .eigen import solve_modes

    model = build_model(rotor, "unbranched", element_length_m=element_length_m, core_section="full")
    values = [rotor.material.youngs_modulus_pa] + ([model.parameters[0].lower] if floor else [])
    return tuple(np.asarray(solve_modes(model, [e], n_modes=n_modes).frequencies_hz, dtype=float) for e in values)


def ceiling_hz(rotor: Rotor, n_modes: int = 4, *, element_length_m: float | None = None) -> np.ndarray:
    """The ceiling alone (bonded core at the shaft steel's modulus): the first ``n_modes`` frequencies, Hz, shape (n_modes,)."""
    return _bonded_full_hz(rotor, n_modes, element_length_m, floor=False)[0]


def core_limits(rotor: Rotor, n_modes: int = 4, *, element_length_m: float | None = None) -> CoreLimits:
    """The ceiling (bonded steel core) and the floor (core as bonded dead mass) of ``rotor``'s first modes."""
    ceiling, floor = _bonded_full_hz(rotor, n_modes, element_length_m, floor=True)
    return CoreLimits(rotor.name, ceiling, floor)


def beyond_ceiling(limits: CoreLimits, measured_hz, model_modes) -> tuple[int, ...]:
    """Indices of the measured frequencies above the ceiling of the model mode each is paired with.

    ``model_modes[i]`` is the 0-based model mode paired with measured ``i``;
    a pairing beyond the modes computed is not judged.
    """
    out = []
    for i, (f, m) in enumerate(zip(np.asarray(measured_hz, dtype=float), model_modes)):
        if m < len(limits.ceiling_hz) and f > limits.ceiling_hz[m]:
            out.append(i)
    return tuple(out)
