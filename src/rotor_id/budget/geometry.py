"""The rotor file's ``[uncertainty]`` table through the frequency sensitivities (linearised).

For each dotted value path ``p_j`` with standard uncertainty ``s_j`` the sensitivity is the
central difference over ``+/- s_j`` (the rotor rebuilt by :func:`rotor_id.value_paths.replace_value`,
the model rebuilt on it, solved at the same parameter values), so that
``sigma_geo,i = sqrt(sum_j (df_i/dp_j s_j)^2) = sqrt(sum_j ((f_i(p+s_j) - f_i(p-s_j)) / 2)^2)``:
linear in the uncertainties, the paths independent. The secant over the full 1-sigma step holds
the curvature's first effect out of the slope; tests/test_budget.py checks the linearisation
against a smaller step and the second-order term.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ..errors import InputError
from ..geometry import Rotor
from ..models.base import FEModel
from ..models.spec import ModelCache
from ..value_paths import get_value, replace_value
from .solves import PointSolves, paired_hz, variant

__all__ = ["MovedModels", "moved_drawings", "moved_models", "path_changes_hz", "geometry_parts"]

#: Per ``[uncertainty]`` path: ``(path, step, model moved by +step, model moved by -step)``.
MovedModels = tuple[tuple[str, float, FEModel, FEModel], ...]


def moved_drawings(rotor: Rotor, path: str, step: float, *, halvings: int = 0,
                   who: str = "the geometry part") -> tuple[float, Rotor, Rotor]:
    """``(step used, rotor at path + step, rotor at path - step)``; where the rotor refuses a move (a ring
    mass below 0 kg), the step halved up to ``halvings`` times, then an :class:`InputError` naming the
    path's ``[uncertainty]`` entry (``who``: what moved it, for the message)."""
    centre, step = get_value(rotor, path), float(step)
    for _ in range(halvings + 1):
        try:
            return step, replace_value(rotor, path, centre + step), replace_value(rotor, path, centre - step)
        except InputError as err:
            last, step = err, 0.5 * step
    refused = 2.0 * step  # the last step tried
    raise InputError(f"{who} moves {path} by +/- {refused:g} from {centre:g}, which the rotor refuses ({last}); "
                     "state a smaller uncertainty", file=rotor.source, field=f'uncertainty."{path}"') from last


def _moved_pair(model: FEModel, path: str, step: float, cache: ModelCache | None = None) -> tuple[FEModel, FEModel]:
    _, up, down = moved_drawings(model.rotor, path, step)
    return variant(model, rotor=up, cache=cache), variant(model, rotor=down, cache=cache)


def moved_models(model: FEModel, *, cache: ModelCache | None = None) -> MovedModels:
    """The models moved by +/- each path's standard uncertainty of the rotor's ``[uncertainty]`` table
    (``cache``: taken from that :class:`~rotor_id.models.spec.ModelCache`)."""
    return tuple((path, float(s), *_moved_pair(model, path, float(s), cache))
                 for path, s in model.rotor.uncertainty_map.items())


def path_changes_hz(model: FEModel, values: Sequence[float], model_modes: Sequence[int], path: str,
                    step: float) -> tuple[np.ndarray, np.ndarray]:
    """``(f(p + step), f(p - step))``: the paired frequencies with ``path`` moved by ``+/- step``, Hz."""
    up, down = _moved_pair(model, path, step)
    return paired_hz(up, values, model_modes), paired_hz(down, values, model_modes)


def geometry_parts(moved: MovedModels, values: Sequence[float], model_modes: Sequence[int], *,
                   solves: PointSolves | None = None) -> tuple[tuple[str, ...], np.ndarray]:
    """``(paths, |df/dp_j| s_j per path and mode (n_paths, n_modes) in Hz)`` (``moved`` from :func:`moved_models`;
    ``solves``: the point's shared solves)."""
    rows = [np.abs(paired_hz(up, values, model_modes, solves=solves)
                   - paired_hz(down, values, model_modes, solves=solves)) / 2.0
            for _, _, up, down in moved]
    return tuple(p for p, _, _, _ in moved), np.array(rows, float).reshape(len(rows), len(model_modes))
