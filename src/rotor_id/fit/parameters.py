"""Fit parameters a user sets by name, as lmfit users expect (:mod:`rotor_id.parameter`).

A :class:`~rotor_id.parameter.Parameters` set holds one :class:`~rotor_id.parameter.Parameter`
per model parameter, in the model's order, each with a starting ``value``, bounds ``min``/``max``
and ``vary`` (``False``: held at ``value``). It is built from a model (``model.make_params()``) and
passed to :func:`~rotor_id.fit.fit_rotor` or :func:`~rotor_id.fit.calibrate`; results give a set back
with ``stderr`` and ``ci95`` filled in. This module adds the fit's helper over a model.
"""

from __future__ import annotations

from typing import Sequence

from ..errors import InputError
from ..parameter import Parameter, Parameters, unknown_names_error

__all__ = ["Parameter", "Parameters", "parameters_for", "unknown_names_error"]


def parameters_for(model, vary: Sequence[str] | None = None) -> Parameters:
    """A fresh :class:`Parameters` set of ``model`` (an :class:`~rotor_id.models.base.FEModel`): defaults,
    model bounds, all varied; with ``vary`` (names, checked: an InputError lists the valid ones) only those
    vary, the others held at their defaults."""
    params = Parameters.from_specs(model.parameters)
    if vary is not None:
        if isinstance(vary, str):
            raise InputError(f"vary must be a sequence of names, got the string {vary!r}", field="vary")
        params.check_names(vary, argument="vary")
        for p in params.values():
            p.vary = p.name in vary
    return params
