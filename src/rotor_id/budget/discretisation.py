"""The FE mesh error of a model's frequencies, by Richardson extrapolation.

The model's mesh (largest element ``h``, and ``h_core`` along the core) is compared with the
same model on a uniform mesh of element length ``min(h, h_core) / 2`` (``element_length_m``:
every region at least halved). With frequencies converging as ``h^p``
(:func:`rotor_id.fe.mesh.rotor_mesh`: ``p = 2`` for the Timoshenko elements with their constant
shear strain and the linear elastic layer), the error of the model's own mesh is
``e_h = f_h - f_exact ~ (f_h - f_h/2) / (1 - 2^-p)``. Its magnitude is the discretisation part
(a bias, quoted as one standard uncertainty). tests/test_budget.py checks it against the exact
reference solver's difference and the observed rate against ``p``.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Sequence

import numpy as np

from ..models.base import FEModel
from ..models.spec import ModelCache
from .solves import PointSolves, paired_hz, variant

__all__ = ["NOMINAL_RATE", "refined", "richardson_error_hz", "discretisation_hz"]

#: The asymptotic convergence rate p of the FE frequencies in the element size (h^p).
NOMINAL_RATE = 2.0


def refined(model: FEModel, ratio: float = 2.0, *, cache: ModelCache | None = None) -> FEModel:
    """``model`` rebuilt on a uniform mesh ``ratio`` times finer than its largest element (the
    core's largest if smaller); ``cache``: taken from that :class:`~rotor_id.models.spec.ModelCache`."""
    x = np.asarray(model.mesh.x_m, float)
    h = np.diff(x)
    core = model.rotor.core
    if core is not None:
        inside = h[(x[:-1] >= core.start_m - 1e-12) & (x[1:] <= core.end_m + 1e-12)]
        if inside.size:
            return variant(model, options=replace(model.options, element_length_m=min(h.max(), inside.max()) / ratio),
                           cache=cache)
    return variant(model, options=replace(model.options, element_length_m=float(h.max()) / ratio), cache=cache)


def richardson_error_hz(coarse_hz: np.ndarray, fine_hz: np.ndarray, rate: float = NOMINAL_RATE) -> np.ndarray:
    """The coarse mesh's signed error ``f_h - f_exact`` estimated from ``f_h`` and ``f_h/2``, Hz.

    >>> richardson_error_hz(np.array([104.0]), np.array([101.0])).tolist()  # exact 100, p = 2
    [4.0]
    """
    return (np.asarray(coarse_hz, float) - np.asarray(fine_hz, float)) / (1.0 - 2.0 ** (-rate))


def discretisation_hz(model: FEModel, values: Sequence[float], model_modes: Sequence[int], *,
                      model_hz: np.ndarray | None = None, fine: FEModel | None = None,
                      solves: PointSolves | None = None) -> np.ndarray:
    """|Richardson error| of the model's paired frequencies at ``values``, Hz (``model_hz``: its
    frequencies there when already solved; ``fine``: :func:`refined` of it when already built;
    ``solves``: the point's shared solves)."""
    coarse = paired_hz(model, values, model_modes, solves=solves) if model_hz is None else np.asarray(model_hz, float)
    fine_hz = paired_hz(fine if fine is not None else refined(model), values, model_modes, solves=solves)
    return np.abs(richardson_error_hz(coarse, fine_hz))
