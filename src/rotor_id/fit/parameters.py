"""Fit parameters a user sets by name, as lmfit users expect (:mod:`rotor_id.parameter`).

A :class:`~rotor_id.parameter.Parameters` set holds one :class:`~rotor_id.parameter.Parameter`
per model parameter, in the model's order, each with a starting ``value``, bounds ``min``/``max``
and ``vary`` (``False``: held at ``value``). It is built from a model (``model.make_params()``) and
passed to :func:`~rotor_id.fit.fit_rotor` or :func:`~rotor_id.fit.calibrate`; results give a set back
with ``stderr`` and ``ci95`` filled in. This module adds the fit's two helpers over a model.
"""

from __future__ import annotations

from typing import Mapping, Sequence

from ..errors import InputError
from ..parameter import Parameter, Parameters, unknown_names_error

__all__ = ["Parameter", "Parameters", "parameters_for", "unknown_names_error"]


def parameters_for(model) -> Parameters:
    """A fresh :class:`Parameters` set of ``model`` (an :class:`~rotor_id.models.base.FEModel`): defaults, model bounds, all varied."""
    return Parameters.from_specs(model.parameters)


def from_legacy(model, *, varied: Sequence[str] | None, fixed_values: Mapping[str, float] | None,
                initial: Mapping[str, float] | None) -> Parameters:
    """The Parameters equivalent of the older ``varied`` / ``fixed_values`` / ``initial`` keywords (names checked)."""
    params = parameters_for(model)
    if varied is not None:
        if isinstance(varied, str):
            raise InputError(f"varied must be a sequence of names, got the string {varied!r}", field="varied")
        params.check_names(varied, argument="varied")
        for p in params.values():
            p.vary = p.name in varied
    for argument, values in (("fixed_values", fixed_values), ("initial", initial)):
        if not values:
            continue
        params.check_names(values, argument=argument)
        for name, v in values.items():
            p = params[name]
            if argument == "fixed_values" and varied is None:
                p.vary = False
            p.set(value=v)
    return params
