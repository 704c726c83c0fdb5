"""The model's idealisations, each measured by swapping it at the fitted point.

A swap rebuilds the model with one modelling choice replaced by its alternative and takes the
|frequency change| at the same parameter values as one standard uncertainty of that choice; the
part is the root-sum-square over the swaps. The swaps the FE models offer
(:class:`~rotor_id.models.base.ModelOptions`), each made only where the model has what it swaps
(otherwise absent from the budget, not a zero):

* ``shear_formula``: Hutchinson (2001) <-> Cowper (1966) Timoshenko shear coefficient, where the
  model has shear deformation (``shaft_shear`` or ``core_shear``).
* ``layer_form``: the consistent (distributed) core-shaft layer <-> the lumped one (node-to-node
  springs, the paper's Model 03), where the model has an elastic layer (the branched model). Both
  converge to the same continuous layer: this swap measures how far the model's mesh is from
  that limit in the layer's terms (it overlaps the ``discretisation`` part, docs/error_budget.md).
* ``ring_form``: shorting rings as rigid bodies <-> short beams of their own annulus cantilevered
  from the end plate (:mod:`rotor_id.models.rings`), where the model carries rings (not the
  ``shaft`` model, not a rotor without rings).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Sequence

import numpy as np

from ..fe.elements import ElasticLayer
from ..models.base import FEModel
from ..models.spec import ModelCache
from .solves import PointSolves, paired_hz, variant

__all__ = ["SWAPS", "applicable_swaps", "swapped_models", "model_form_parts", "model_form_note"]

#: Swap name -> what it does (for reports), in the order they are made.
SWAPS = {
    "shear_formula": "Hutchinson <-> Cowper shear coefficient",
    "layer_form": "consistent <-> lumped core-shaft layer",
    "ring_form": "shorting rings rigid <-> short beams",
}
_OTHER = {
    "shear_formula": {"hutchinson": "cowper", "cowper": "hutchinson"},
    "layer_form": {"consistent": "lumped", "lumped": "consistent"},
    "ring_form": {"rigid": "beam", "beam": "rigid"},
}


def applicable_swaps(model: FEModel) -> tuple[str, ...]:
    """The names of the swaps (:data:`SWAPS`) that change something ``model`` has, in order."""
    opts = model.options
    has = {
        "shear_formula": opts.shaft_shear or opts.core_shear,
        "layer_form": any(isinstance(e, ElasticLayer) for e in model.elements),
        "ring_form": bool(model.rotor.rings) and model.name.split("+", 1)[0] != "shaft",
    }
    return tuple(name for name in SWAPS if has[name])


def swapped_models(model: FEModel, *, cache: ModelCache | None = None) -> tuple[tuple[str, FEModel], ...]:
    """``(swap name, the model with that choice swapped)`` for every swap that applies to ``model``
    (``cache``: taken from that :class:`~rotor_id.models.spec.ModelCache`)."""
    opts = model.options
    return tuple((name, variant(model, options=replace(opts, **{name: _OTHER[name][getattr(opts, name)]}), cache=cache))
                 for name in applicable_swaps(model))


def model_form_parts(swapped: tuple[tuple[str, FEModel], ...], values: Sequence[float], model_modes: Sequence[int], *,
                     model_hz: np.ndarray, solves: PointSolves | None = None) -> tuple[tuple[str, ...], np.ndarray]:
    """``(swap names, |change| per swap and mode (n_swaps, n_modes) in Hz)`` at ``values`` (``swapped``
    from :func:`swapped_models`, ``model_hz`` the unswapped model's paired frequencies there;
    ``solves``: the point's shared solves)."""
    rows = [np.abs(paired_hz(m, values, model_modes, solves=solves) - model_hz) for _, m in swapped]
    return tuple(n for n, _ in swapped), np.array(rows, float).reshape(len(rows), len(model_hz))


def model_form_note(model: FEModel, swaps: Sequence[str]) -> str:
    """One sentence for a budget's notes: which swaps were made and which do not apply to ``model``."""
    absent = [n for n in SWAPS if n not in swaps]
    made = ", ".join(f"{n} ({SWAPS[n]})" for n in swaps) or "none"
    why = {"shear_formula": "no shear deformation", "layer_form": "no core-shaft layer",
           "ring_form": "no shorting rings in the model"}
    rest = "; not applicable: " + ", ".join(f"{n} ({why[n]})" for n in absent) if absent else ""
    return f"model form swaps made: {made}{rest}"
