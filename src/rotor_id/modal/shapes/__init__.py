"""Measured mode shapes against a model's: the one place of the package that compares them.

Every layer that puts measured shapes beside model shapes (the per-rotor fit and the joint
calibration, the diagnosis, the test planner, the report and the figures) imports from here:

- **the stations** a model's deflection is read at: the surface the accelerometer sits on (the
  core's inside its span, the shaft's elsewhere; ``docs/formats.md`` section 3), with its exact
  derivative (:func:`station_shapes`, over :mod:`rotor_id.modal.stations`);
- **the pairing** of measured with model modes, by order (a gap in the labels skips a model mode)
  or by MAC, at one point or re-paired at every evaluation of a fit (:mod:`.pairing`:
  :func:`pair_by_order`, :func:`mac_pairing`, :func:`mode_macs`, :class:`MacTracker`, :class:`Pairing`);
- **the fit's residual**: the model shape scaled optimally (weighted least squares) onto the
  measured one, the normalising station (sigma 0, formats.md section 3) left out, with its exact
  Jacobian (:mod:`.residual`: :func:`shape_residuals`, :class:`ShapeResidual`);
- **the shapes' covariance** over a mode's stations (independent sigmas plus signed rank-one
  terms, the model's own errors in the shape) and its whitening by the Cholesky factor, which the
  residual applies in place of a sigma per station (:mod:`.covariance`: :class:`StationCovariance`);
- **the amplitude sigma**: the file's ``amplitude_std``, else the pooled estimate at the
  frequency-only base fit (:mod:`.sigma`: :func:`amplitude_sigma`, :func:`given_sigma`,
  :func:`estimated_sigma`, :data:`SIGMA_BASES`);
- **MAC per mode, the cross-MAC and COMAC per station** of the measured shapes against the model's
  at one parameter value, as a diagnosis reports and plots them: :class:`ShapeComparison`
  (:func:`compare_shapes`; its scaling, the measured shape onto the model's normalised to
  max |w| = 1, is stated in :mod:`.comparison`).

MAC itself is :func:`rotor_id.modal.mac.mac` (the package's one implementation).
"""

from .comparison import CROSS_MAC_EXTRA, CURVE_POINTS, STATION_TOLERANCE_M, ShapeComparison, compare_shapes
from .pairing import (MAC_MARGIN, MAC_MIN, MacTracker, Pairing, mac_matrix, mac_pairing, mode_macs, order_places,
                      pair_by_mac, pair_by_order, shape_pairing_map, with_order_notes)
from .covariance import MAX_CONDITION, StationCovariance, covariance_sigma
from .residual import (ModeResidual, ShapeResidual, fitted_scale, mac_per_mode, mode_shape_residual, residual_stations, shape_residuals,
                       station_shapes)
from .sigma import SIGMA_BASES, AmplitudeSigma, amplitude_sigma, estimated_sigma, given_sigma, pooled_relative_sigma

__all__ = [
    "ShapeComparison", "compare_shapes", "CURVE_POINTS", "CROSS_MAC_EXTRA", "STATION_TOLERANCE_M",
    "Pairing", "MAC_MIN", "MAC_MARGIN", "mac_matrix", "order_places", "pair_by_order", "pair_by_mac",
    "with_order_notes", "mode_macs", "mac_pairing", "shape_pairing_map", "MacTracker",
    "MAX_CONDITION", "StationCovariance", "covariance_sigma",
    "ModeResidual", "ShapeResidual", "fitted_scale", "mode_shape_residual", "residual_stations", "shape_residuals", "station_shapes",
    "mac_per_mode",
    "SIGMA_BASES", "AmplitudeSigma", "amplitude_sigma", "pooled_relative_sigma", "given_sigma", "estimated_sigma",
]
