"""The test-to-test repeatability floor of a hammer test of a suspended rotor.

:data:`DEFAULT_REPEATABILITY_PCT` is an **engineering judgement**, not a published figure: no
citable measurement of the set-up-to-set-up scatter of free-free hammer tests of suspended
rotors was found (docs/error_budget.md gives the reasoning: temperature, suspension, sensor mass,
hammer tip, and the re-seating of a laminated core between handlings). Change it per test with
``rotor-id fit --repeatability-pct``.

The same for measured mode shapes: :data:`DEFAULT_SHAPE_REPEATABILITY_PCT` % of each mode's
largest |amplitude| over its stations, at every station but the normalising one (an engineering
judgement too: docs/error_budget.md, "The shapes' repeatability"; ``--shape-repeatability-pct``).

>>> repeatability_hz(np.array([100.0, 1000.0]), 0.3).tolist()
[0.3, 3.0]
>>> shape_repeatability(np.array([1.0, -0.5, 0.2]), np.array([0.0, 0.01, 0.01]), 1.0).tolist()
[0.0, 0.01, 0.01]
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError

__all__ = ["DEFAULT_REPEATABILITY_PCT", "DEFAULT_SHAPE_REPEATABILITY_PCT", "repeatability_hz",
           "checked_repeatability_pct", "shape_repeatability"]

#: Default repeatability floor, % of the measured frequency (1 sigma). An engineering judgement.
DEFAULT_REPEATABILITY_PCT = 0.3
#: Default repeatability floor of a measured shape, % of the mode's largest |amplitude| (1 sigma).
#: An engineering judgement (docs/error_budget.md).
DEFAULT_SHAPE_REPEATABILITY_PCT = 1.0


def checked_repeatability_pct(value: float | None, *, default: float = DEFAULT_REPEATABILITY_PCT,
                              field: str = "repeatability_pct") -> float:
    """``value`` (a percentage), or ``default`` for ``None``; an InputError naming ``field`` unless finite and >= 0."""
    if value is None:
        return default
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
        raise InputError(f"repeatability must be a finite percentage >= 0, got {value!r}", field=field)
    return float(value)


def repeatability_hz(measured_hz: np.ndarray, pct: float) -> np.ndarray:
    """The repeatability part: ``pct`` % of each measured frequency, Hz."""
    return np.abs(np.asarray(measured_hz, float)) * pct / 100.0


def shape_repeatability(amplitudes: np.ndarray, measured_sigma: np.ndarray, pct: float) -> np.ndarray:
    """The shapes' repeatability part of one mode: ``pct`` % of its largest |amplitude|, at every station
    but the normalising one (``measured_sigma`` 0 there: no residual row, docs/formats.md section 3).
    In the amplitudes' own scale, shape (n_stations,)."""
    a, s = np.asarray(amplitudes, float), np.asarray(measured_sigma, float)
    return np.where(s > 0, float(np.max(np.abs(a))) * pct / 100.0, 0.0)
