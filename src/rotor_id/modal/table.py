"""The lowest free-free modes of one rotor and core model, as a plain table (``rotor-id modes``).

>>> from rotor_id.geometry import Material, Rotor, ShaftSegment
>>> rotor = Rotor("bar", Material(2.1e11, 0.3, 7800.0), (ShaftSegment(1.0, 0.05),))
>>> table = modes_table(rotor, "shaft", n_modes=2, positions_m=[0.0, 0.5])
>>> table.frequencies_hz.round(1).tolist(), table.shapes.shape
([229.5, 625.2], (2, 2))
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..errors import InputError, ModelError
from ..geometry import Rotor

__all__ = ["ModesTable", "ParameterValue", "modes_table"]


@dataclass(frozen=True)
class ParameterValue:
    """A model parameter's name, value and unit (SI)."""

    name: str
    value: float
    unit: str


@dataclass(frozen=True, eq=False)
class ModesTable:
    """What :func:`modes_table` computed.

    Attributes
    ----------
    rotor_name, model: the rotor's ``name`` and the core model's.
    parameter: the model's parameter at the value used, or ``None`` (no free parameter).
    n_dof: degrees of freedom of the model.
    total_mass_kg: the mass the model carries, kg.
    frequencies_hz: elastic natural frequencies, ascending, shape (n_modes,), Hz.
    positions_m: the positions asked for, shape (n_positions,), m, or ``None``.
    shapes: deflection of each mode there, shape (n_modes, n_positions), each row
        scaled to max |w| = 1, or ``None``.
    method: ``"fe"`` (the finite-element model) or ``"exact"`` (the mesh-free
        reference solver, :mod:`rotor_id.reference`; ``n_dof`` is then 0).
    """

    rotor_name: str
    model: str
    parameter: ParameterValue | None
    n_dof: int
    total_mass_kg: float
    frequencies_hz: np.ndarray
    positions_m: np.ndarray | None = None
    shapes: np.ndarray | None = None
    method: str = "fe"


def normalise_rows(a: np.ndarray) -> np.ndarray:
    """Each row scaled to max |.| = 1 (an all-zero row is left as is)."""
    peak = np.max(np.abs(a), axis=1, keepdims=True)
    return a / np.where(peak > 0.0, peak, 1.0)


def modes_table(
    rotor: Rotor,
    model_name: str,
    *,
    param: float | None = None,
    n_modes: int = 4,
    positions_m: Sequence[float] | None = None,
    element_length_m: float | None = None,
    method: str = "fe",
) -> ModesTable:
    """Build the model, solve, and sample the shapes; raises the library's errors.

    ``param`` is the model's one parameter in SI units (``None``: its default);
    a parameter given to a parameter-free model is a :class:`ModelError`;
    ``positions_m`` off the shaft an :class:`~rotor_id.errors.InputError`.
    ``method="exact"`` solves the same physics with the mesh-free reference
    solver (the FE model is still built, for the parameter's name, unit and bounds).
    """
    from ..models import build_model
    from .eigen import solve_modes

    if method not in ("fe", "exact"):
        raise ModelError(f"unknown method {method!r}; expected 'fe' or 'exact'")
    if method == "exact" and element_length_m is not None:
        raise InputError("the exact method has no mesh: drop --element-length", field="--element-length")
    model = build_model(rotor, model_name, element_length_m=element_length_m)
    if param is not None and model.n_parameters == 0:
        raise ModelError(f"model {model_name!r} has no free parameter: drop --param")
    values = model.check_values(None if param is None else [param])
    x = None if positions_m is None else rotor.check_on_shaft(positions_m, field="--positions")
    if method == "exact":
        return _exact_table(rotor, model_name, model.parameters, values, n_modes, x)
    modes = solve_modes(model, values, n_modes=n_modes)
    parameter = None
    if model.n_parameters:
        spec = model.parameters[0]
        parameter = ParameterValue(spec.name, float(values[0]), spec.unit)
    return ModesTable(
        rotor_name=rotor.name,
        model=model.name,
        parameter=parameter,
        n_dof=model.n_dof,
        total_mass_kg=model.total_mass_kg(values),
        frequencies_hz=np.asarray(modes.frequencies_hz, dtype=float),
        positions_m=x,
        shapes=None if x is None else normalise_rows(modes.deflection_at(x).T),
    )


def _exact_table(rotor: Rotor, model_name: str, specs, values: np.ndarray, n_modes: int, x: np.ndarray | None) -> ModesTable:
    """:func:`modes_table` by the exact reference solver (same physics as the FE model's defaults)."""
    from ..reference import from_rotor, solve_reference

    ref = from_rotor(rotor, model_name, float(values[0]) if specs else None)
    modes = solve_reference(ref, n_modes)
    parameter = ParameterValue(specs[0].name, float(values[0]), specs[0].unit) if specs else None
    return ModesTable(
        rotor_name=rotor.name,
        model=model_name,
        parameter=parameter,
        n_dof=0,
        total_mass_kg=ref.mass_kg,
        frequencies_hz=np.asarray(modes.frequencies_hz, dtype=float),
        positions_m=x,
        shapes=None if x is None else normalise_rows(modes.deflection_at(x).T),
        method="exact",
    )
