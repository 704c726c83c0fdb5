"""The one solve every part of the budget makes: a model's modes at a parameter point.

:class:`PointSolves` holds each model's solve at one point, so that the frequency budget and the
shapes' budget (:mod:`.shape_parts`) made at the same point solve each model once.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..geometry import Rotor
from ..modal.eigen import ModalResult, solve_modes
from ..errors import ModelError
from ..models import MODEL_NAMES, build_model
from ..models.base import FEModel, ModelOptions
from ..models.spec import ModelCache, ModelSpec

__all__ = ["PointSolves", "paired_hz", "variant"]


class PointSolves:
    """Each model's ``n_modes`` lowest elastic modes at one parameter point ``values`` (SI), solved
    on first use and kept (keyed by the model object, which it holds) for every later part."""

    def __init__(self, values: Sequence[float], n_modes: int) -> None:
        self.values = np.asarray(values, float)
        self.n_modes = int(n_modes)
        self._done: dict[int, tuple[FEModel, ModalResult]] = {}

    def modes(self, model: FEModel) -> ModalResult:
        """``model``'s modes at the point (one eigen-solve per model object)."""
        hit = self._done.get(id(model))
        if hit is None or hit[0] is not model:
            hit = (model, solve_modes(model, self.values, self.n_modes))
            self._done[id(model)] = hit
        return hit[1]

    @property
    def solved(self) -> int:
        """How many eigen-solves were made."""
        return len(self._done)


def paired_hz(model: FEModel, values: Sequence[float], model_modes: Sequence[int], *,
              solves: PointSolves | None = None) -> np.ndarray:
    """The model's elastic frequencies at ``values`` (SI), of the 0-based ``model_modes``, Hz
    (``solves``: the point's :class:`PointSolves`, at these ``values``, to share the solve)."""
    modes = [int(m) for m in model_modes]
    if solves is not None:
        result = solves.modes(model)
    else:
        result = solve_modes(model, np.asarray(values, float), max(modes) + 1)
    return np.asarray(result.frequencies_hz, float)[modes]


def variant(model: FEModel, *, rotor: Rotor | None = None, options: ModelOptions | None = None,
            cache: ModelCache | None = None) -> FEModel:
    """``model`` rebuilt as the same core model on ``rotor`` and/or with ``options`` (default: its own);
    with ``cache`` (a :class:`~rotor_id.models.spec.ModelCache`) taken from it, built there once."""
    opts = options if options is not None else model.options
    base = model.name.split("+", 1)[0]  # an extended model's name lists its extensions; they come from opts
    if base not in MODEL_NAMES:
        raise ModelError(f"the error budget rebuilds the model (refined mesh, model-form swaps, geometry), but "
                         f"{model.name!r} is not one of build_model's ({', '.join(MODEL_NAMES)}): fit it with "
                         "noise_model='measured'")
    target = rotor if rotor is not None else model.rotor
    if cache is not None:
        return cache.get(ModelSpec(base, opts), target)
    return build_model(target, base, opts)
