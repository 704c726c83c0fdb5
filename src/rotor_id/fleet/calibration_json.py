"""The JSON form of a :class:`~.calibration.FleetCalibration` (``CAL.json``) and its validating reader.

``rotor-id calibrate --hierarchical --out CAL.json`` writes it and
``rotor-id predict`` reads it. Keys: ``kind`` (``"rotor_id.fleet_calibration"``),
``schema`` (:data:`SCHEMA_VERSION`), ``model``, ``parameter``, ``unit``, ``method``,
``geometry_source``, ``covariates`` (``names``, ``centre``, ``scale``),
``element_length_m``, ``n_modes``, ``n_mode_bias``, ``posterior`` (``names``, ``draws`` S x P,
``mode``, ``covariance``, ``diagnostics``), ``population``, ``per_rotor``,
``leave_one_out``, ``leave_one_out_summary``, ``baselines`` (:func:`~.calibration.calibrate_fleet`'s
baselines and their scores; ``null`` without leave-one-out), ``reconstructed_rotors`` (the paper
reconstructions among the rotors: their core values are the reconstructions', not the real rotors').

:func:`read_calibration` checks what prediction needs and raises an
:class:`InputError` naming the file and the field that is missing or wrong.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core_models import core_model_of_parameter
from ..errors import InputError, ModelError

__all__ = ["KIND", "SCHEMA_VERSION", "calibration_to_dict", "StoredCalibration", "read_calibration"]

KIND = "rotor_id.fleet_calibration"
SCHEMA_VERSION = 1


def calibration_to_dict(cal) -> dict:
    """The JSON-ready dict of a FleetCalibration."""
    post = cal.posterior
    diag = post.diagnostics
    return {
        "kind": KIND,
        "schema": SCHEMA_VERSION,
        "model": cal.model,
        "parameter": cal.parameter,
        "unit": cal.unit,
        "method": cal.method,
        "geometry_source": cal.geometry_source,
        "covariates": {"names": list(cal.covariate_names), "centre": cal.covariate_centre.tolist(), "scale": cal.covariate_scale.tolist()},
        "element_length_m": cal.element_length_m,
        "n_modes": cal.n_modes,
        "n_mode_bias": cal.fleet.n_bias if cal.fleet is not None else len(cal.population.get("mode_bias", [])),
        "posterior": {
            "names": list(post.names),
            "draws": post.draws.tolist(),
            "mode": post.mode.tolist(),
            "covariance": post.covariance.tolist(),
            "diagnostics": None if diag is None else {
                "r_hat": diag.r_hat, "ess_bulk": diag.ess_bulk, "acceptance": diag.acceptance,
                "n_walkers": diag.n_walkers, "n_steps": diag.n_steps, "n_burn": diag.n_burn, "converged": diag.converged,
            },
        },  # fmt: skip
        "population": cal.population,
        "per_rotor": cal.per_rotor,
        "leave_one_out": cal.leave_one_out,
        "leave_one_out_summary": cal.leave_one_out_summary,
        "baselines": cal.baselines,
        "reconstructed_rotors": list(cal.reconstructed),
    }


@dataclass(frozen=True, eq=False)
class StoredCalibration:
    """What prediction needs from a CAL.json, validated.

    Attributes
    ----------
    model, parameter: the core model and its parameter.
    geometry_source: how the calibration set up geometry nuisances.
    covariate_names, covariate_centre, covariate_scale: the population's covariates.
    element_length_m: the mesh option of the calibration.
    n_modes: modes the calibration tabulated.
    draws: hyperparameter draws, shape (S, 3 + n_covariates + n_mode_bias).
    method: how the draws were obtained.
    """

    model: str
    parameter: str
    geometry_source: str
    covariate_names: tuple[str, ...]
    covariate_centre: np.ndarray
    covariate_scale: np.ndarray
    element_length_m: float | None
    n_modes: int
    draws: np.ndarray
    method: str


def _need(obj: dict, key: str, kind, source: str, where: str = ""):
    field = f"{where}{key}"
    if not isinstance(obj, dict) or key not in obj:
        raise InputError("missing", file=source, field=field)
    value = obj[key]
    if not isinstance(value, kind) or isinstance(value, bool) and kind is not bool:
        raise InputError(f"expected {getattr(kind, '__name__', kind)}, got {type(value).__name__}", file=source, field=field)
    return value


def _numbers(values, n: int | None, source: str, field: str) -> np.ndarray:
    if not isinstance(values, list) or (n is not None and len(values) != n):
        raise InputError(f"expected a list of {n if n is not None else ''} numbers".replace("  ", " "), file=source, field=field)
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in values):
        raise InputError("expected finite numbers", file=source, field=field)
    return np.array(values, dtype=float)


def read_calibration(obj, source: str) -> StoredCalibration:
    """Validate a parsed CAL.json; a wrong or missing field is an :class:`InputError` naming it."""
    if not isinstance(obj, dict):
        raise InputError("expected a JSON object", file=source)
    if obj.get("kind") != KIND:
        raise InputError(f"not a rotor_id fleet calibration (expected {KIND!r})", file=source, field="kind")
    if obj.get("schema") != SCHEMA_VERSION:
        raise InputError(f"schema {obj.get('schema')!r} not supported (expected {SCHEMA_VERSION})", file=source, field="schema")
    parameter = _need(obj, "parameter", str, source)
    try:
        owner = core_model_of_parameter(parameter).name
    except ModelError as err:
        raise InputError(str(err), file=source, field="parameter") from None
    model = _need(obj, "model", str, source)
    if owner != model.split("+")[0]:
        raise InputError(f"model {model!r} does not have parameter {parameter!r}", file=source, field="model")
    cov = _need(obj, "covariates", dict, source)
    names = _need(cov, "names", list, source, "covariates.")
    if len(names) > 2 or not all(isinstance(n, str) for n in names):
        raise InputError("expected at most two covariate names", file=source, field="covariates.names")
    centre = _numbers(cov.get("centre"), len(names), source, "covariates.centre")
    scale = _numbers(cov.get("scale"), len(names), source, "covariates.scale")
    post = _need(obj, "posterior", dict, source)
    rows = _need(post, "draws", list, source, "posterior.")
    n_bias = _need(obj, "n_mode_bias", int, source)
    if n_bias < 0:
        raise InputError("must not be negative", file=source, field="n_mode_bias")
    width = 3 + len(names) + n_bias
    if not rows:
        raise InputError("no draws", file=source, field="posterior.draws")
    draws = np.array([_numbers(r, width, source, f"posterior.draws[{i}]") for i, r in enumerate(rows)])
    n_modes = _need(obj, "n_modes", int, source)
    if n_modes < 1:
        raise InputError("must be at least 1", file=source, field="n_modes")
    element = obj.get("element_length_m")
    if element is not None and not (isinstance(element, (int, float)) and element > 0):
        raise InputError("expected a positive number or null", file=source, field="element_length_m")
    geometry = _need(obj, "geometry_source", str, source)
    if geometry not in ("uncertainty", "paper", "none"):
        raise InputError(f"unknown geometry source {geometry!r}; valid: uncertainty, paper, none", file=source, field="geometry_source")
    return StoredCalibration(model, parameter, geometry, tuple(names), centre, scale, element, n_modes, draws, _need(obj, "method", str, source))
