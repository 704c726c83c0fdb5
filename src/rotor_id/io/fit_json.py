"""The parameter values of a ``rotor-id fit --json`` output, checked against the model they are for.

>>> import json
>>> from rotor_id.geometry import Core, Material, Rotor, ShaftSegment
>>> from rotor_id.models import build_model
>>> rotor = Rotor("r", Material(2.05e11, 0.29, 7850.0), (ShaftSegment(0.3, 0.07), ShaftSegment(0.2, 0.09),
...               ShaftSegment(0.3, 0.07)), core=Core(start_m=0.3, length_m=0.2, outer_diameter_m=0.22, mass_kg=40.0))
>>> model = build_model(rotor, "branched")
>>> text = json.dumps({"rotor": "r", "model": "branched", "parameters": [{"name": "Kc", "unit": "N/m"}],
...                    "values": [2.0e10], "converged": True})
>>> fit_values(text, model=model, source="fit.json").values.tolist()
[20000000000.0]
>>> fit_values(text.replace('"branched"', '"unbranched"'), model=model, source="fit.json")
Traceback (most recent call last):
...
rotor_id.errors.InputError: fit.json: model: the fit is of the 'unbranched' model, not of 'branched'
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InputError, ModelError

__all__ = ["FitValues", "fit_values"]


@dataclass(frozen=True)
class FitValues:
    """A fit's parameter values (SI, in the model's order) and what a user should know about them."""

    values: np.ndarray
    warnings: tuple[str, ...]


def _field(data: dict[str, Any], key: str, source: str) -> Any:
    if key not in data:
        raise InputError("missing (is this the output of rotor-id fit --json?)", file=source, field=key)
    return data[key]


def fit_values(text: str, *, model: Any, source: str, rotor_sha256: str | None = None) -> FitValues:
    """Parse ``rotor-id fit --json`` output ``text`` for ``model`` (an :class:`~rotor_id.models.FEModel`).

    The fit's ``model``, ``rotor`` (the rotor's name) and parameter names must be
    the model's; every value finite and within the model's bounds. A fit that did
    not converge, sits on a bound, or was made from a rotor file with other bytes
    (``inputs.rotor.sha256`` vs ``rotor_sha256``) gives a warning.
    """
    try:
        data = json.loads(text)
    except json.JSONDecodeError as err:
        raise InputError(f"not JSON: {err.msg} (line {err.lineno})", file=source) from None
    if not isinstance(data, dict):
        raise InputError("must hold one JSON object", file=source)
    base = model.name.split("+")[0]
    if _field(data, "model", source) != base:
        raise InputError(f"the fit is of the {data['model']!r} model, not of {base!r}", file=source, field="model")
    if _field(data, "rotor", source) != model.rotor.name:
        raise InputError(
            f"the fit is of rotor {data['rotor']!r}, but the rotor file holds {model.rotor.name!r}", file=source, field="rotor"
        )
    params = _field(data, "parameters", source)
    names = [p.get("name") if isinstance(p, dict) else None for p in params] if isinstance(params, list) else None
    if names != list(model.parameter_names):
        raise InputError(f"the fit's parameters {names} are not the model's {list(model.parameter_names)}", file=source, field="parameters")
    raw = _field(data, "values", source)
    if not isinstance(raw, list) or len(raw) != len(names):
        raise InputError(f"must list {len(names)} number(s)", file=source, field="values")
    for i, v in enumerate(raw):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise InputError(f"must be a finite number, got {v!r}", file=source, field=f"values[{i}]")
    try:
        values = model.check_values(raw)
    except ModelError as err:  # the model's bounds: attribute them to the file
        raise InputError(str(err), file=source, field="values") from None
    notes = []
    if data.get("converged") is False:
        notes.append(f"the fit in {source} did not converge ({data.get('status', 'no status')})")
    if data.get("at_bound"):
        notes.append(f"the fit in {source} sits on a parameter bound: {data['at_bound']}")
    recorded = ((data.get("inputs") or {}).get("rotor") or {}).get("sha256")
    if rotor_sha256 is not None and recorded is not None and recorded != rotor_sha256:
        notes.append(f"the fit in {source} was made from a rotor file with other contents (SHA-256 differs)")
    return FitValues(values=values, warnings=tuple(notes))
