"""A synthetic product line whose truth is the exact reference solver (validation of the fleet calibration).

One family (:func:`scaled_family`): scaled variants of a base rotor (every length x s, every mass x
s^3, inertias x s^5, the steel unchanged). Each variant's file carries an
``[uncertainty]`` table (:data:`FAMILY_UNCERTAINTY`, relative sds); the rotor
actually "built" deviates from its file by a hidden draw from those priors,
and its core parameter is a hidden draw from the population
``z ~ N(z_mean, z_sd^2)``. Its "measured" frequencies are the truth
solver's, times ``1 + noise_rel N(0, 1)``. The truth by default is
:func:`rotor_id.reference.solve_reference` (mesh-free, shares no code with the
FE models that are fitted); a test passes only the files and the measured
frequencies to the calibration, never the hidden values.

:func:`product_line_from_rotors` makes the same kind of line from any given rotors (e.g. the nine
paper reconstructions, whose core-to-shaft proportions differ: a line on which the core matters
to each rotor differently, unlike a geometrically scaled family).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from ..geometry import Rotor
from ..measured import MeasuredModes
from ..value_paths import get_value, replace_value
from .transforms import core_transform

__all__ = ["ProductLine", "scaled_rotor", "scaled_family", "FAMILY_SCALES", "product_line_from_rotors", "reference_truth", "FAMILY_UNCERTAINTY"]

#: Tolerances of the family's files: dotted path -> relative standard uncertainty.
FAMILY_UNCERTAINTY = {
    "shaft.segments.1.outer_diameter_m": 0.015,
    "shaft.segments.3.outer_diameter_m": 0.015,
    "core.mass_kg": 0.03,
    "shaft.material.youngs_modulus_pa": 0.02,
}

_POWERS = (("_kg_m2", 5), ("_kg", 3), ("_m", 1))


def _scale_item(item, s: float):
    changes = {}
    for f in dataclasses.fields(item):
        value = getattr(item, f.name)
        if not isinstance(value, float):
            continue
        for suffix, power in _POWERS:
            if f.name.endswith(suffix):
                changes[f.name] = value * s**power
                break
    return dataclasses.replace(item, **changes)


def scaled_rotor(rotor: Rotor, scale: float, name: str) -> Rotor:
    """``rotor`` scaled geometrically by ``scale`` (lengths x s, masses x s^3, inertias x s^5), renamed, no uncertainty."""
    return dataclasses.replace(
        rotor,
        name=name,
        segments=tuple(_scale_item(x, scale) for x in rotor.segments),
        core=None if rotor.core is None else _scale_item(rotor.core, scale),
        rings=tuple(_scale_item(x, scale) for x in rotor.rings),
        discs=tuple(_scale_item(x, scale) for x in rotor.discs),
        uncertainty=(),
        source=None,
    )


def reference_truth(rotor: Rotor, model: str, value: float, n_modes: int) -> np.ndarray:
    """Frequencies (Hz) of ``rotor`` under ``model`` at ``value`` from the exact mesh-free reference solver."""
    from ..reference import from_rotor, solve_reference

    return np.asarray(solve_reference(from_rotor(rotor, model, value), n_modes).frequencies_hz, dtype=float)


@dataclass(frozen=True, eq=False)
class ProductLine:
    """A generated product line: what a calibration may see, and the hidden truth.

    Attributes
    ----------
    files: the rotors as their files describe them (with ``[uncertainty]`` tables).
    measured: each rotor's measured frequencies (``std_hz`` = noise_rel x f).
    hidden_values: the true core parameter of each rotor (SI units) — for checking only.
    hidden_rotors: the rotors as built (files + hidden deviations) — for checking only.
    z_mean, z_sd: the population the core parameters were drawn from (z units).
    noise_rel: relative measurement noise.
    """

    files: tuple[Rotor, ...]
    measured: tuple[MeasuredModes, ...]
    hidden_values: np.ndarray
    hidden_rotors: tuple[Rotor, ...]
    z_mean: float
    z_sd: float
    noise_rel: float


#: The scale factors of :func:`scaled_family`'s variants (every length x s).
FAMILY_SCALES = (0.7, 0.78, 0.86, 0.94, 1.02, 1.1, 1.18, 1.26)


def scaled_family(base: Rotor, scales: Sequence[float] = FAMILY_SCALES) -> tuple[Rotor, ...]:
    """``len(scales)`` scaled variants of ``base`` (see the module docstring), named ``line-1``, ``line-2``, ...:
    a family to draw a line from with :func:`product_line_from_rotors`."""
    return tuple(scaled_rotor(base, s, f"line-{i + 1}") for i, s in enumerate(scales))


def product_line_from_rotors(
    rotors: Sequence[Rotor],
    *,
    model: str = "branched",
    parameter: str = "Kc",
    z_mean: float = 10.0,
    z_sd: float = 0.3,
    noise_rel: float = 0.005,
    n_modes: int = 4,
    seed: int = 0,
    truth: Callable[[Rotor, str, float, int], np.ndarray] = reference_truth,
    uncertainty: dict[str, float] | None = None,
) -> ProductLine:
    """A product line of the given rotors: each file gets the ``uncertainty`` table (relative sds, default
    :data:`FAMILY_UNCERTAINTY`; its paths must name values of every rotor), is built with a hidden draw from
    it and a hidden core parameter ``z ~ N(z_mean, z_sd^2)``, and "measured" by ``truth`` with noise."""
    rng = np.random.default_rng(seed)
    t = core_transform(parameter)
    files, built, values, measured = [], [], [], []
    for rotor in rotors:
        unc = tuple((path, rel * get_value(rotor, path)) for path, rel in (FAMILY_UNCERTAINTY if uncertainty is None else uncertainty).items())
        rotor = dataclasses.replace(rotor, uncertainty=unc)
        true_rotor = rotor
        for path, sd in unc:
            true_rotor = replace_value(true_rotor, path, get_value(rotor, path) + sd * rng.standard_normal())
        value = float(t.to_value(z_mean + z_sd * rng.standard_normal()))
        f = truth(true_rotor, model, value, n_modes)
        noisy = f * (1.0 + noise_rel * rng.standard_normal(f.size))
        files.append(rotor)
        built.append(true_rotor)
        values.append(value)
        measured.append(MeasuredModes(rotor.name, tuple(range(1, f.size + 1)), noisy, noise_rel * noisy))
    return ProductLine(tuple(files), tuple(measured), np.array(values), tuple(built), z_mean, z_sd, noise_rel)
