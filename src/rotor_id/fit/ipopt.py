"""The IPOPT refiner: the same weighted least squares as a CasADi NLP.

The frequencies enter through :class:`rotor_id.modal.FrequencyCallback` (exact
first derivatives; the Hessian as :data:`IPOPT_SECOND_DERIVATIVES`). Only
problems of one frequency block are supported (one rotor's fit).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..errors import InputError
from ..modal.function import FrequencyCallback
from .blocks import FrequencyBlock
from .engine import FitProblem

__all__ = ["refine_ipopt", "IPOPT_SECOND_DERIVATIVES"]

#: How the IPOPT path gets the Hessian of its cost (see FrequencyCallback).
IPOPT_SECOND_DERIVATIVES = "finite-differences"


def refine_ipopt(problem: FitProblem, u0: np.ndarray, max_iterations: int | None = None) -> tuple[np.ndarray, bool, str]:
    """IPOPT from ``u0`` within the problem's bounds: ``(u, converged, status)``."""
    if len(problem.blocks) != 1 or not isinstance(problem.blocks[0], FrequencyBlock):
        raise InputError("the IPOPT solver fits one rotor's frequencies only; use solver='scipy'", field="solver")
    block = problem.blocks[0]
    ev = block.evaluator
    model = ev.model
    callback = FrequencyCallback(model, ev.n_modes, second_derivatives=IPOPT_SECOND_DERIVATIVES)
    u = ca.MX.sym("u", len(ev.varied))
    base = ev.values(u0)
    p_parts = []
    for i, spec in enumerate(model.parameters):
        if spec.name in ev.varied:
            k = ev.varied.index(spec.name)
            value = spec.from_internal_symbolic(u[k])
            p_parts.append(ca.fmin(ca.fmax(value, spec.lower), spec.upper))  # 10**log10(upper) may round above it
        else:
            p_parts.append(ca.MX(base[i]))
    f = callback(ca.vertcat(*p_parts))
    r = (f[list(block.model_modes)] - block.measured_hz) / block.sigma_hz
    # scaled so that IPOPT's absolute tolerances mean the same for every rotor
    scale = 1.0 / max(1.0, problem.chi2(u0))
    nlp = {"x": u, "f": 0.5 * scale * ca.sumsqr(r)}
    opts = {
        "ipopt.print_level": 0,
        "print_time": False,
        "ipopt.sb": "yes",
        "ipopt.tol": 1e-10,
        "ipopt.bound_relax_factor": 0.0,
        "ipopt.max_iter": 100 if max_iterations is None else int(max_iterations),
    }
    solver = ca.nlpsol("fit", "ipopt", nlp, opts)
    sol = solver(x0=u0, lbx=problem.lower, ubx=problem.upper)
    stats = solver.stats()
    ev.evaluations += callback.evaluations
    return np.array(sol["x"]).ravel(), bool(stats["success"]), f"ipopt: {stats['return_status']}"
