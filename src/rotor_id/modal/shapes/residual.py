"""The mode-shape part of the likelihood: weighted residuals and their exact Jacobian.

Per measured mode with amplitudes ``a_j`` at its stations ``x_j``, standard
uncertainties ``s_j`` (in the measured mode's own scale) and the paired
model mode's deflection ``phi_j`` at the same stations (the surface the
accelerometer sits on, :mod:`rotor_id.modal.stations`), the model shape is
scaled optimally onto the measured one (weighted least squares)::

    c   = sum_j (a_j phi_j / s_j^2) / sum_j (phi_j^2 / s_j^2)
    r_j = (a_j - c phi_j) / s_j

so the residual is in the measured shape's own scale and does not depend on
the model shape's normalisation or sign (``phi -> alpha phi`` gives
``c -> c / alpha``). Each mode has ``n_stations - 1`` degrees of freedom (the
scale ``c`` is fitted). A station with ``s_j = 0`` is the one the mode was
normalised by (amplitude 1, formats.md section 3, as ``rotor-id modal``
writes it): it is left out of the residual and of ``c`` (its amplitude is 1 by
construction; the normalisation's uncertainty is already in the other
stations' ``s_j``, and a common scale error is absorbed by ``c``), so that mode
has ``n_stations - 2`` degrees of freedom; the MAC still uses every station. The Jacobian is exact (variable projection, the
scale's own derivative included)::

    dc/dp   = (sum_j a_j dphi_j / s_j^2 - 2 c sum_j phi_j dphi_j / s_j^2) / sum_j (phi_j^2 / s_j^2)
    dr_j/dp = -(dc/dp phi_j + c dphi_j/dp) / s_j

with ``dphi/dp = S dPhi/dp + dS/dp Phi`` from Nelson's eigenvector
derivatives (:mod:`rotor_id.modal.shape_sensitivity`) and the station
matrix's (:func:`rotor_id.modal.stations.station_matrix_derivatives`).

With a covariance over the stations instead of a sigma per station
(:class:`~rotor_id.modal.shapes.covariance.StationCovariance`, ``C = L L^T``: the shapes' error
budget's model parts as rank-one terms) the same formulas hold for the whitened vectors
``L^-1 a``, ``L^-1 phi``, ``L^-1 dphi/dp`` with unit weights: ``c`` is the generalised
least-squares scale and ``r = L^-1 (a - c phi)``, whose sum of squares is
``(a - c phi)^T C^-1 (a - c phi)``. The modes stay independent of each other (one block each).

>>> a, s = np.array([2.0, 1.0, -2.0]), np.full(3, 0.1)
>>> phi = np.array([-1.0, -0.5, 1.0])  # the same shape, other scale and sign
>>> r = mode_shape_residual(a, s, phi)
>>> float(r.scale), float(np.abs(r.residual).max()) < 1e-12
(-2.0, True)
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ...errors import InputError
from ...measured import MeasuredShapes, misplaced_zero_std
from ..eigen import ModalResult
from ..mac import mac
from ..shape_sensitivity import mode_shape_sensitivities
from ..stations import StationsAt, StationStore
from .covariance import StationCovariance

__all__ = ["ModeResidual", "ShapeResidual", "fitted_scale", "mode_shape_residual", "residual_stations", "shape_residuals", "station_shapes", "mac_per_mode"]


@dataclass(frozen=True, eq=False)
class ModeResidual:
    """One mode's weighted shape residual: ``residual`` (n_used,), ``jacobian`` (n_used, n_parameters)
    or ``None``, the optimal ``scale`` c of the model shape and the unweighted ``mac`` (every station);
    n_used is n_stations, less the normalising station where its sigma is 0."""

    residual: np.ndarray
    jacobian: np.ndarray | None
    scale: float
    mac: float


def residual_stations(sigma: np.ndarray | StationCovariance) -> np.ndarray:
    """The stations of a mode that have a residual row: all but the normalising station (sigma 0,
    docs/formats.md section 3), whose amplitude is 1 by construction. Boolean, shape (n_stations,).
    ``sigma``: per station, or a :class:`~rotor_id.modal.shapes.covariance.StationCovariance`."""
    if isinstance(sigma, StationCovariance):
        return sigma.rows
    return np.asarray(sigma, float) > 0


def _whitener(sigma: np.ndarray | StationCovariance, n: int):
    """``(independent sigma (n,), whiten)``: ``whiten(x)`` maps ``x`` (n,) or (n, k) over the stations to
    the residual rows in standard uncertainties: ``x / s`` for a diagonal sigma, ``L^-1 x`` for a covariance."""
    if isinstance(sigma, StationCovariance):
        if sigma.rows.size != n:
            raise ValueError(f"the covariance has {sigma.rows.size} stations, the mode {n}")
        return sigma.independent_std, sigma.whiten
    s = np.asarray(sigma, float)
    if s.shape != (n,):
        raise ValueError(f"amplitudes and sigma differ in shape: ({n},), {s.shape}")
    keep = s > 0

    def whiten(x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, float)[keep]
        return x / (s[keep] if x.ndim == 1 else s[keep][:, None])

    return s, whiten


def _checked(amplitudes: np.ndarray, sigma: np.ndarray | StationCovariance):
    """``(amplitudes, whiten)`` after the checks of :func:`mode_shape_residual` on the independent sigma."""
    a = np.asarray(amplitudes, float)
    if a.ndim != 1:
        raise ValueError(f"amplitudes must be one mode's (n_stations,), got {a.shape}")
    s, whiten = _whitener(sigma, a.size)
    bad = np.flatnonzero(~(np.isfinite(s) & (s >= 0)))
    j = int(bad[0]) if bad.size else misplaced_zero_std(a, s)
    if j is not None:
        raise InputError(
            f"amplitude sigma {s[j]!r} at station {j + 1} of {s.size} (amplitude {a[j]:.6g}) cannot weight a "
            "residual: it must be positive and finite (zero only at the station the mode was normalised by, amplitude 1)",
            field="amplitude_std",
        )
    return a, whiten


def _scale(a_white: np.ndarray, phi_white: np.ndarray) -> tuple[float, float]:
    """``(c, norm)``: the generalised least-squares scale of the whitened model shape onto the whitened
    amplitudes, ``c = (phi^T C^-1 a) / (phi^T C^-1 phi)``, and ``norm = phi^T C^-1 phi``."""
    norm = float(phi_white @ phi_white)
    if not norm > 0:
        raise InputError("the model shape is zero at every station of the mode: no scale can be fitted", field="position_m")
    return float(a_white @ phi_white) / norm, norm


def fitted_scale(amplitudes: np.ndarray, sigma: np.ndarray | StationCovariance, model_shape: np.ndarray) -> float:
    """The scale ``c`` of ``model_shape`` onto ``amplitudes`` that the residual fits (arrays (n_stations,);
    ``sigma`` per station or a covariance): weighted (generalised) least squares over the residual rows."""
    a, whiten = _checked(amplitudes, sigma)
    return _scale(whiten(a), whiten(np.asarray(model_shape, float)))[0]


def mode_shape_residual(
    amplitudes: np.ndarray, sigma: np.ndarray | StationCovariance, model_shape: np.ndarray,
    model_shape_derivative: np.ndarray | None = None
) -> ModeResidual:
    """The residual of one mode (module docstring); arrays over its stations.

    ``amplitudes``, ``sigma`` (> 0, same scale as the amplitudes) and
    ``model_shape`` have shape (n_stations,); ``model_shape_derivative``,
    d model_shape / dp of shape (n_stations, n_parameters), gives the Jacobian. ``sigma`` may be a
    :class:`~rotor_id.modal.shapes.covariance.StationCovariance`: the same formulas on the
    whitened vectors ``L^-1 a``, ``L^-1 phi``, ``L^-1 dphi`` with unit weights (generalised least
    squares), so that the chi-square is ``r^T C^-1 r``.
    """
    a_all, phi_all = np.asarray(amplitudes, float), np.asarray(model_shape, float)
    if phi_all.shape != a_all.shape:
        raise ValueError(f"amplitudes and model_shape differ in shape: {a_all.shape}, {phi_all.shape}")
    a_all, whiten = _checked(a_all, sigma)
    a, phi = whiten(a_all), whiten(phi_all)
    c, norm = _scale(a, phi)
    residual = a - c * phi
    jacobian = None
    if model_shape_derivative is not None:
        dphi = whiten(np.asarray(model_shape_derivative, float).reshape(phi_all.size, -1))
        dc = (a @ dphi - 2.0 * c * phi @ dphi) / norm
        jacobian = -(np.outer(phi, dc) + c * dphi)
    return ModeResidual(residual, jacobian, c, mac(a_all, phi_all))


def station_shapes(modes: ModalResult, positions_m: np.ndarray, mode: int, dphi: np.ndarray | None = None,
                   parameters: Sequence[int] | None = None, *, stations: StationsAt | None = None):
    """Model mode ``mode``'s deflection at the stations (n_stations,) and, given Nelson's ``dphi``
    (n_dof, n_modes, n_parameters), its derivative (n_stations, n_parameters); else ``None``.
    ``parameters``: the indices of the parameters ``dphi`` holds, in its order (default all).
    ``stations``: the station matrices at ``modes``' point, if the caller keeps them (default: built here)."""
    at = _stations_at(modes, stations)
    s = at.matrix(positions_m)
    shape = s @ modes.shapes[:, mode]
    if dphi is None:
        return shape, None
    ds = at.derivatives(positions_m, parameters=parameters)  # (n_parameters, n_stations, n_dof)
    return shape, s @ dphi[:, mode, :] + np.einsum("jsd,d->sj", ds, modes.shapes[:, mode])


def _stations_at(modes: ModalResult, stations: StationsAt | StationStore | None) -> StationsAt:
    """The station matrices at ``modes``' model and point: ``stations`` if it is theirs, from it if a store."""
    if isinstance(stations, StationStore):
        return stations.at(modes.model, modes.parameter_values)
    if stations is None:
        return StationsAt(modes.model, modes.parameter_values)
    if stations.model is not modes.model or not np.array_equal(stations.values, np.asarray(modes.parameter_values, float)):
        raise ValueError("the station matrices given are of another model or parameter point than the modes")
    return stations


@dataclass(frozen=True, eq=False)
class ShapeResidual:
    """The shape residuals of all measured modes used, stacked.

    ``residual`` (n_rows,), dimensionless; ``jacobian`` (n_rows, n_parameters), per SI
    parameter unit, or ``None``; ``label_of_row`` (n_rows,), the measured mode label of
    each row; per used mode (in ``labels`` order): ``model_modes`` (0-based elastic
    index), ``scale`` (c), ``mac``; ``dof`` = rows minus one per mode.
    """

    residual: np.ndarray
    jacobian: np.ndarray | None
    label_of_row: np.ndarray
    labels: tuple[int, ...]
    model_modes: tuple[int, ...]
    scale: np.ndarray
    mac: np.ndarray
    dof: int

    @property
    def chi2(self) -> float:
        """Sum of squared residuals."""
        return float(self.residual @ self.residual)


def shape_residuals(
    modes: ModalResult,
    shapes: MeasuredShapes,
    pairing: Mapping[int, int],
    sigma: Mapping[int, np.ndarray | StationCovariance],
    *,
    jacobian: bool = True,
    dphi: np.ndarray | None = None,
    parameters: Sequence[int] | None = None,
    stations: StationStore | None = None,
) -> ShapeResidual:
    """Stacked shape residuals of the measured modes in ``pairing``.

    ``pairing``: measured label -> paired elastic model mode (0-based, < modes.n_modes);
    labels without a measured shape are skipped. ``sigma``: measured label -> the
    amplitudes' standard uncertainty per station (the file's ``amplitude_std`` or
    :func:`rotor_id.modal.shapes.sigma.amplitude_sigma`), or their covariance over the stations
    (:class:`~rotor_id.modal.shapes.covariance.StationCovariance`, e.g. the shapes' error budget's:
    each mode's residual whitened by its Cholesky factor). ``jacobian``: also the exact
    Jacobian; ``dphi``: Nelson's derivatives if already computed
    (:func:`~rotor_id.modal.shape_sensitivity.mode_shape_sensitivities`). ``parameters``: the
    Jacobian's columns, the indices of those parameters in that order (default all; a fit's varied
    ones, so that a model with many parameters of which few vary pays for those few); ``dphi``, if
    given, holds the same. ``stations``: the caller's store of station matrices (a fit's, shared with
    its MAC pairing at the same point); without it they are built once for this call, every mode
    sharing them.
    """
    at = _stations_at(modes, stations)
    used = [(label, int(pairing[label])) for label in shapes.labels if label in pairing]
    if jacobian and dphi is None and used:
        dphi = mode_shape_sensitivities(modes, only=[k for _, k in used if 0 <= k < modes.n_modes],
                                        parameters=parameters)
    rows, jac, label_of_row, scale, macs = [], [], [], [], []
    for label, k in used:
        if not 0 <= k < modes.n_modes:
            raise ValueError(f"measured mode {label} pairs with model mode {k + 1}, but {modes.n_modes} were solved")
        x, a = shapes.for_mode(label)
        phi, dphi_st = station_shapes(modes, x, k, dphi if jacobian else None, parameters, stations=at)
        try:
            one = mode_shape_residual(a, sigma[label], phi, dphi_st)
        except InputError as err:
            raise InputError(f"mode {label}: {err.message}", file=shapes.source, field=err.field) from None
        rows.append(one.residual)
        jac.append(one.jacobian)
        label_of_row.append(np.full(one.residual.size, label))
        scale.append(one.scale)
        macs.append(one.mac)
    n_p = modes.model.n_parameters if parameters is None else len(parameters)
    cat = lambda parts, empty: np.concatenate(parts) if parts else empty  # noqa: E731
    return ShapeResidual(
        residual=cat(rows, np.empty(0)),
        jacobian=cat(jac, np.empty((0, n_p))) if jacobian else None,
        label_of_row=cat(label_of_row, np.empty(0, int)).astype(int),
        labels=tuple(label for label, _ in used),
        model_modes=tuple(k for _, k in used),
        scale=np.asarray(scale),
        mac=np.asarray(macs),
        dof=int(sum(r.size - 1 for r in rows)),
    )


def mac_per_mode(labels, shape_labels, macs) -> tuple[float | None, ...]:
    """The MAC of each measured mode (``labels`` order) with its paired model mode; ``None`` where no shape.

    ``shape_labels`` and ``macs``: a :class:`ShapeResidual`'s ``labels`` and ``mac``.
    """
    by_label = {int(lab): float(m) for lab, m in zip(shape_labels, macs)}
    return tuple(by_label.get(int(label)) for label in labels)
