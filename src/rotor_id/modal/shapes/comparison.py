"""Measured mode shapes against a model's: MAC per mode and COMAC per station.

Pairing is the caller's (a diagnosis passes its base fit's, by MAC with shapes), else by
order: label k is the k-th elastic model mode, a gap in the labels skipping a model mode
(:func:`~rotor_id.modal.shapes.pairing.order_places`). A shape whose label is not in ``labels`` is ignored.

Scaling (the same for the numbers and the figures):

- each model shape ``phi_a,i`` is normalised to max |w| = 1 along the whole
  shaft (a dense grid of :data:`CURVE_POINTS` points plus the stations);
- each measured shape ``phi_m,i`` is multiplied by its modal scale factor
  ``s_i = (phi_a,i . phi_m,i) / (phi_m,i . phi_m,i)`` (the least-squares factor
  that maps it onto the model shape at its stations; this also fixes the sign).

Then, over the stations ``j`` of mode ``i``::

    MAC_i   = (phi_m,i . phi_a,i)^2 / ((phi_m,i . phi_m,i) (phi_a,i . phi_a,i))
    COMAC_j = (sum_i |phi_m,ij phi_a,ij|)^2 / (sum_i phi_m,ij^2  sum_i phi_a,ij^2)

the COMAC sum running over the modes measured at station ``j``. Both lie in
[0, 1] (Cauchy-Schwarz); MAC does not depend on the scaling, COMAC does (hence
the stated scaling). An undefined value (all-zero shape) is NaN.

>>> a = np.array([1.0, 0.5, -1.0]); b = 2 * a
>>> round(mac(a, b), 12)
1.0
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ...measured import MeasuredShapes
from ...models.base import FEModel
from ..eigen import solve_modes
from ..mac import mac
from .pairing import order_places

__all__ = ["CURVE_POINTS", "CROSS_MAC_EXTRA", "STATION_TOLERANCE_M", "ShapeComparison", "compare_shapes"]

#: Points of the dense model deflection curve along the shaft.
CURVE_POINTS = 201
#: Model modes beyond the highest paired one in the cross-MAC matrix (the rivals a pairing must beat).
CROSS_MAC_EXTRA = 2
#: Positions closer than this are one station.
STATION_TOLERANCE_M = 1e-6


@dataclass(frozen=True, eq=False)
class ShapeComparison:
    """Measured shapes against the model's at one parameter value, scaled as the module states.

    ``labels[i]``: the measured label; ``model_modes[i]``: the paired elastic model mode (0-based);
    ``positions_m[i]``, ``measured[i]`` (scaled by ``scale[i]``), ``model_at_stations[i]``: per mode;
    ``curve_x_m`` and ``curves[i]``: the model deflection along the shaft (max |w| = 1);
    ``stations_m``: distinct positions of all modes, ascending; ``mac[i]``, ``comac[j]``;
    ``cross_mac[i, k]``: the MAC of measured mode ``labels[i]`` with model mode ``k`` (0-based, the paired
    ones and :data:`CROSS_MAC_EXTRA` beyond the highest), shape (n_used, n_model).
    """

    labels: tuple[int, ...]
    model_modes: tuple[int, ...]
    frequencies_hz: tuple[float, ...]
    positions_m: tuple[np.ndarray, ...]
    measured: tuple[np.ndarray, ...]
    model_at_stations: tuple[np.ndarray, ...]
    scale: tuple[float, ...]
    curve_x_m: np.ndarray
    curves: tuple[np.ndarray, ...]
    stations_m: np.ndarray
    mac: np.ndarray
    comac: np.ndarray
    pairing: str = "order"
    cross_mac: np.ndarray | None = None

    def to_dict(self) -> dict:
        def num(x):
            x = float(x)
            return x if np.isfinite(x) else None

        return {
            "pairing": self.pairing,
            "labels": list(self.labels),
            "model_modes": [k + 1 for k in self.model_modes],
            "mac": [num(v) for v in self.mac],
            "stations_m": [float(x) for x in self.stations_m],
            "comac": [num(v) for v in self.comac],
            "cross_mac": None if self.cross_mac is None else [[num(v) for v in row] for row in self.cross_mac],
        }


def _stations(positions: Sequence[np.ndarray]) -> np.ndarray:
    xs = np.sort(np.concatenate([np.asarray(p, float) for p in positions])) if positions else np.empty(0)
    out: list[float] = []
    for x in xs:
        if not out or x - out[-1] > STATION_TOLERANCE_M:
            out.append(float(x))
    return np.asarray(out)


def _comac(stations: np.ndarray, positions, measured, model) -> np.ndarray:
    """COMAC per station (module docstring) of the scaled measured and the model shapes, NaN where undefined."""
    num = np.zeros(stations.size)
    sm = np.zeros(stations.size)
    sa = np.zeros(stations.size)
    for x, m, a in zip(positions, measured, model):
        idx = np.searchsorted(stations, x - STATION_TOLERANCE_M)
        np.add.at(num, idx, np.abs(m * a))
        np.add.at(sm, idx, m * m)
        np.add.at(sa, idx, a * a)
    den = sm * sa
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num**2 / np.where(den > 0, den, 1.0), np.nan)


def compare_shapes(model: FEModel, values, shapes: MeasuredShapes, labels: Sequence[int],
                   model_modes: Sequence[int] | None = None, pairing: str = "order") -> ShapeComparison:
    """Solve ``model`` at ``values`` and compare its mode shapes with ``shapes``: measured mode ``labels[i]`` with
    model mode ``model_modes[i]`` (0-based; default by order, :func:`~.pairing.order_places`), the
    pairing named ``pairing``."""
    labels = [int(v) for v in labels]
    places = order_places(labels) if model_modes is None else tuple(int(k) for k in model_modes)
    used = [(lab, places[labels.index(lab)]) for lab in shapes.labels if lab in labels]
    n_modes = max((k for _, k in used), default=-1) + 1
    length = float(model.mesh.x_m[-1])
    x_curve = np.linspace(0.0, length, CURVE_POINTS)
    if n_modes == 0:
        empty = np.empty(0)
        return ShapeComparison((), (), (), (), (), (), (), x_curve, (), empty, empty, empty, pairing)
    modes = solve_modes(model, model.check_values(values), n_modes + CROSS_MAC_EXTRA)
    out_pos, out_meas, out_model, out_scale, out_curves, out_mac, out_f = [], [], [], [], [], [], []
    cross = []
    for lab, k in used:
        x, a = shapes.for_mode(lab)
        x = np.asarray(x, float)
        a = np.asarray(a, float)
        curve = modes.deflection_at(x_curve)[:, k]
        every = modes.surface_deflection_at(np.clip(x, 0.0, length))  # the core's inside its span (formats.md 3)
        at = every[:, k]
        peak = max(float(np.max(np.abs(curve))), float(np.max(np.abs(at))) if at.size else 0.0)
        peak = peak if peak > 0 else 1.0
        curve, at = curve / peak, at / peak
        aa = float(a @ a)
        s = float(at @ a) / aa if aa > 0 else float("nan")
        out_pos.append(x)
        out_meas.append(s * a)
        out_model.append(at)
        out_scale.append(s)
        out_curves.append(curve)
        out_mac.append(mac(a, at))
        cross.append([mac(a, every[:, j]) for j in range(every.shape[1])])
        out_f.append(float(modes.frequencies_hz[k]))
    stations = _stations(out_pos)
    comac_values = _comac(stations, out_pos, out_meas, out_model)
    return ShapeComparison(
        labels=tuple(lab for lab, _ in used),
        model_modes=tuple(k for _, k in used),
        frequencies_hz=tuple(out_f),
        positions_m=tuple(out_pos),
        measured=tuple(out_meas),
        model_at_stations=tuple(out_model),
        scale=tuple(out_scale),
        curve_x_m=x_curve,
        curves=tuple(out_curves),
        stations_m=stations,
        mac=np.asarray(out_mac),
        comac=comac_values,
        pairing=pairing,
        cross_mac=np.asarray(cross),
    )

