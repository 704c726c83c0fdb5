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


SECOND_DERIVATIVES = (None, "gauss-newton", "finite-differences")


class _FrequencyJacobian(ca.Callback):
    def __init__(self, name: str, parent: "FrequencyCallback", opts: dict):
        ca.Callback.__init__(self)
        self._parent = parent
        self._zero = None
        if parent.second_derivatives == "finite-differences":
            opts = {**opts, "enable_fd": True}
        self.construct(name, opts)

    def has_jacobian(self) -> bool:
        return self._parent.second_derivatives == "gauss-newton"

    def get_jacobian(self, name, inames, onames, opts):
        # Gauss-Newton: the frequencies' second derivatives are taken as zero, so
        # the exact Hessian of 1/2 |r(f(p))|^2 that an NLP asks for is J^T J.
        n_p, n_f = self._parent.model.n_parameters, self._parent.n_modes
        shapes = [(n_p, 1), (n_f, 1), (n_f, n_p)]
        ins = [ca.MX.sym(n, *shape) for n, shape in zip(inames, shapes)]
        outs = [ca.MX.zeros(n_f * n_p, n_p), ca.MX.zeros(n_f * n_p, n_f)]
        self._zero = ca.Function(name, ins, outs, inames, onames)
        return self._zero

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
        if self._parent.second_derivatives == "finite-differences":
            # finite-difference probes may step just past a bound; clip them back onto it
            specs = self._parent.model.parameters
            p = np.clip(p, [s.lower for s in specs], [s.upper for s in specs])
        modes = solve_modes(self._parent.model, p, self._parent.n_modes)
        self._parent.evaluations += 1
        return [ca.DM(frequency_sensitivities(modes))]


class FrequencyCallback(ca.Callback):
    """CasADi callback: parameters (n_parameters,) -> elastic frequencies (n_modes,), Hz.

    Attribute ``evaluations`` counts eigen-solves (values and Jacobians).
    Keep a reference to the callback for as long as CasADi functions use it.

    ``second_derivatives`` says what a second derivative (an exact-Hessian
    NLP) gets: ``None``, none (CasADi raises); ``"gauss-newton"``, zero, so
    the Hessian of a least-squares cost is J^T J; ``"finite-differences"``,
    central differences of the exact Jacobian.
    """

    def __init__(
        self,
        model: FEModel,
        n_modes: int,
        name: str = "frequencies",
        opts: dict | None = None,
        second_derivatives: str | None = None,
    ):
        ca.Callback.__init__(self)
        if second_derivatives not in SECOND_DERIVATIVES:
            raise ValueError(f"second_derivatives must be one of {SECOND_DERIVATIVES}, got {second_derivatives!r}")
        self.model = model
        self.n_modes = int(n_modes)
        self.second_derivatives = second_derivatives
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


def frequency_function(model: FEModel, n_modes: int = 4, second_derivatives: str | None = None) -> FrequencyCallback:
    """The model's first ``n_modes`` elastic frequencies (Hz) as a differentiable CasADi function.

    See :class:`FrequencyCallback` for ``second_derivatives``.
    """
    return FrequencyCallback(model, n_modes, second_derivatives=second_derivatives)
