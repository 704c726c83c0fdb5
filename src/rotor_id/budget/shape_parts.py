"""The parts of the shapes' error budget (:class:`~rotor_id.budget.shape_budget.ShapeErrorBudget`).

Per measured mode with a shape (amplitudes ``a`` at stations ``x``, the file's ``amplitude_std``
``s``) and per station, in the amplitudes' own scale:

* ``measurement``: ``s`` (the identification's own uncertainty; 0 at the normalising station);
* ``repeatability``: a floor, ``pct`` % of the mode's largest |amplitude|
  (:func:`~rotor_id.budget.repeatability.shape_repeatability`);
* the model-dependent parts compare model shapes at the stations **after the scaling the fit's
  residual uses** (:func:`rotor_id.modal.shapes.residual.mode_shape_residual`): the model's
  surface deflection ``phi`` of the paired mode, at the stations
  (:func:`~rotor_id.modal.shapes.residual.station_shapes`), scaled onto ``a`` by weighted least
  squares, ``q = c phi`` with ``c = (a W phi) / (phi W phi)``, ``W = 1 / sigma^2`` over the
  stations with a residual row (``sigma``: the shapes' sigma of the fit the budget is made at).
  A change of the model from ``q`` to ``q'`` moves the residual by ``(q - q') / sigma``:

  - ``discretisation``: the frequencies' Richardson step on the same two meshes (the model's and
    :func:`~rotor_id.budget.discretisation.refined`), ``|q_h - q_h/2| / (1 - 2^-p)``, ``p`` =
    :data:`~rotor_id.budget.discretisation.NOMINAL_RATE` (observed 1.85-1.96 at the stations:
    tests/test_shape_budget.py);
  - ``model_form``: per swap of :mod:`.model_form`, ``|q_swapped - q|``; root-sum-square;
  - ``geometry``: per ``[uncertainty]`` path, ``|q(p + s_j) - q(p - s_j)| / 2``; root-sum-square.

Every part is 0 at the normalising station (no residual row there: docs/formats.md section 3).
The models are the frequency budget's (:class:`~rotor_id.budget.compute.BudgetModels`), their
solves at the point shared with it (:class:`~rotor_id.budget.solves.PointSolves`): the shapes'
budget costs no eigen-solve of its own, only the station matrices.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ..measured import MeasuredShapes
from ..modal.eigen import ModalResult
from ..modal.shapes.covariance import StationCovariance
from ..modal.shapes.residual import fitted_scale, residual_stations, station_shapes
from ..models.base import FEModel
from .discretisation import NOMINAL_RATE
from .geometry import MovedModels
from .repeatability import shape_repeatability
from .shape_budget import ShapeErrorBudget
from .solves import PointSolves

__all__ = ["scaled_station_shape", "shape_error_budget", "start_shape_budget"]


def scaled_station_shape(modes: ModalResult, positions_m: np.ndarray, amplitudes: np.ndarray,
                         sigma: np.ndarray | StationCovariance, mode: int) -> np.ndarray:
    """Model mode ``mode`` (0-based) of ``modes`` at the stations, scaled onto ``amplitudes`` as the fit's
    residual scales it (:func:`~rotor_id.modal.shapes.residual.fitted_scale`: weights ``1/sigma^2`` over
    the stations with ``sigma > 0``, or ``C^-1`` of a covariance), shape (n_stations,)."""
    phi = station_shapes(modes, np.asarray(positions_m, float), int(mode))[0]
    return phi * fitted_scale(amplitudes, sigma, phi)


def _measured(shapes: MeasuredShapes, labels: Sequence[int], repeatability_pct: float):
    out = []
    for label in labels:
        x, a = shapes.for_mode(label)
        s = np.asarray(shapes.std_for_mode(label), float)
        out.append((np.asarray(x, float), np.asarray(a, float), s, shape_repeatability(a, s, repeatability_pct)))
    return out


def start_shape_budget(shapes: MeasuredShapes, labels: Sequence[int], repeatability_pct: float) -> ShapeErrorBudget:
    """The shapes' budget a fit starts from: measurement and repeatability; the model-dependent parts
    (which need the fitted point and the pairing) zero. ``labels``: the measured modes with a shape,
    every one with ``amplitude_std``."""
    rows = _measured(shapes, labels, repeatability_pct)
    return ShapeErrorBudget(tuple(int(v) for v in labels), tuple(x for x, _, _, _ in rows),
                            tuple(s for _, _, s, _ in rows), tuple(r for _, _, _, r in rows), repeatability_pct,
                            notes=("start budget: the shapes' discretisation, model form and geometry not yet "
                                   "evaluated (zero)",))


def shape_error_budget(model: FEModel, fine: FEModel, swapped: Sequence[tuple[str, FEModel]], moved: MovedModels,
                       shapes: MeasuredShapes, pairing: Mapping[int, int], solves: PointSolves, *,
                       scale_sigma: Mapping[int, np.ndarray | StationCovariance],
                       repeatability_pct: float) -> ShapeErrorBudget:
    """Every part of the shapes' budget (module docstring) at the point of ``solves``.

    ``model`` and the frequency budget's ``fine``, ``swapped`` and ``moved`` models; ``pairing``:
    measured label -> 0-based model mode for each measured mode with a shape (every one with
    ``amplitude_std``), all below ``solves.n_modes``; ``scale_sigma``: label -> the shapes' sigma per
    station (or covariance) the residual is scaled with (the fit's). Besides the per-station parts,
    each model part's **signed** station vectors (``model_terms``: the Richardson difference, each
    swap's difference, each path's central difference), the rank-one terms of the shapes' covariance
    (:meth:`~rotor_id.budget.shape_budget.ShapeErrorBudget.as_noise`)."""
    labels = tuple(int(v) for v in pairing)
    rows = _measured(shapes, labels, repeatability_pct)
    base, refined_modes = solves.modes(model), solves.modes(fine)
    factor = 1.0 - 2.0 ** (-NOMINAL_RATE)
    terms = []
    for label, (x, a, s, _) in zip(labels, rows):
        k, w = int(pairing[label]), scale_sigma[label]
        q = scaled_station_shape(base, x, a, w, k)

        def at(m: FEModel) -> np.ndarray:
            return scaled_station_shape(solves.modes(m), x, a, w, k)

        signed = ([(q - scaled_station_shape(refined_modes, x, a, w, k)) / factor]
                  + [at(m) - q for _, m in swapped] + [(at(up) - at(down)) / 2.0 for _, _, up, down in moved])
        terms.append(np.array(signed, float).reshape(len(signed), x.size) * residual_stations(s))
    notes = () if moved else ("the rotor file has no [uncertainty] table: the shapes' geometry part is zero",)
    names = (("discretisation",) + tuple(f"model_form:{n}" for n, _ in swapped)
             + tuple(f"geometry:{p}" for p, _, _, _ in moved))
    return ShapeErrorBudget(labels, tuple(x for x, _, _, _ in rows), tuple(s for _, _, s, _ in rows),
                            tuple(r for _, _, _, r in rows), repeatability_pct,
                            model_modes=tuple(int(pairing[lab]) for lab in labels),
                            model_term_names=names, model_terms=tuple(terms), notes=notes)
