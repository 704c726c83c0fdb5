"""The natural frequencies as a CasADi ``Function`` with an exact Jacobian.

:func:`frequency_function` wraps the eigen-solve in a ``casadi.Callback``
whose Jacobian is another callback evaluating the exact sensitivities, so the
frequencies can sit inside a CasADi NLP (IPOPT gets exact first derivatives).

>>> from rotor_id.geometry import Core, Material, Rotor, ShaftSegment
>>> from rotor_id.models import build_model
>>> rotor = Rotor("r", Material(2.1e11, 0.3, 7800.0), (ShaftSegment(1.0, 0.05),),
...               core=Core(start_m=0.4, length_m=0.2, outer_diameter_m=0.12, mass_kg=10.0))
>>> f = frequency_function(build_model(rotor, "branched"), n_modes=2)
>>> import casadi as ca
>>> p = ca.MX.sym("p")
>>> J = ca.Function("J", [p], [ca.jacobian(f(p), p)])
>>> J(5e10).shape
(2, 1)
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..models.base import FEModel
from .eigen import solve_modes
from .sensitivity import frequency_sensitivities

__all__ = ["frequency_function", "FrequencyCallback"]


class _FrequencyJacobian(ca.Callback):
    def __init__(self, name: str, parent: "FrequencyCallback", opts: dict):
        ca.Callback.__init__(self)
        self._parent = parent
        self.construct(name, opts)

    def get_n_in(self) -> int:
        return 2  # p and the nominal output

    def get_n_out(self) -> int:
        return 1

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        n = self._parent.model.n_parameters if i == 0 else self._parent.n_modes
        return ca.Sparsity.dense(n, 1)

    def get_sparsity_out(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self._parent.n_modes, self._parent.model.n_parameters)

    def eval(self, arg):
        p = np.array(arg[0]).ravel()
        modes = solve_modes(self._parent.model, p, self._parent.n_modes)
        self._parent.evaluations += 1
        return [ca.DM(frequency_sensitivities(modes))]


class FrequencyCallback(ca.Callback):
    """CasADi callback: parameters (n_parameters,) -> elastic frequencies (n_modes,), Hz.

    Attribute ``evaluations`` counts eigen-solves (values and Jacobians).
    Keep a reference to the callback for as long as CasADi functions use it.
    """

    def __init__(self, model: FEModel, n_modes: int, name: str = "frequencies", opts: dict | None = None):
        ca.Callback.__init__(self)
        self.model = model
        self.n_modes = int(n_modes)
        self.evaluations = 0
        self._jacobian = None
        self.construct(name, dict(opts or {}))

    def get_n_in(self) -> int:
        return 1

    def get_n_out(self) -> int:
        return 1

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.model.n_parameters, 1)

    def get_sparsity_out(self, i: int) -> ca.Sparsity:
        return ca.Sparsity.dense(self.n_modes, 1)

    def eval(self, arg):
        p = np.array(arg[0]).ravel()
        self.evaluations += 1
        return [ca.DM(solve_modes(self.model, p, self.n_modes).frequencies_hz)]

    def has_jacobian(self) -> bool:
        return True

    def get_jacobian(self, name, inames, onames, opts):
        self._jacobian = _FrequencyJacobian(name, self, opts)
        return self._jacobian


def frequency_function(model: FEModel, n_modes: int = 4) -> FrequencyCallback:
    """The model's first ``n_modes`` elastic frequencies (Hz) as a differentiable CasADi function."""
    return FrequencyCallback(model, n_modes)
