"""The status flags of a fit (one rotor or several), with their sentences.

The vocabulary is :data:`rotor_id.fit.result.FLAGS`; what each flag means is
documented on :class:`~rotor_id.fit.result.FitResult`. Both
:class:`~rotor_id.fit.result.FitResult` and
:class:`~rotor_id.fit.joint_result.JointResult` get theirs from :func:`status_flags`.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .engine import Estimate, FitProblem, Outcome

__all__ = ["status_flags", "close_modes", "FLAT_RELATIVE_CHANGE", "FLAT_SWEEP_SIGMA", "ILL_CONDITIONED_COND",
           "CLOSE_MODES_SIGMA"]

#: "flat": the chi-square over every point the search evaluated (both bounds included) varies by
#: at most this fraction of its minimum.
FLAT_RELATIVE_CHANGE = 0.01
#: "flat": sweeping a parameter over its whole range at the optimum's sensitivity would move the
#: weighted residuals (in standard uncertainties, Euclidean norm) by less than this.
FLAT_SWEEP_SIGMA = 1.0
#: "ill_conditioned": cond(J^T J) in the fit variables above this (several parameters); for one
#: parameter, J^T J x (range of the fit variable)^2 below its inverse.
ILL_CONDITIONED_COND = 1e10
#: "close_modes": two model modes within this many standard uncertainties of one measured frequency.
CLOSE_MODES_SIGMA = 3.0


def close_modes(model_hz: np.ndarray, measured_hz: np.ndarray, sigma_hz: np.ndarray) -> list[tuple[int, tuple[int, ...]]]:
    """``(i, model modes)`` for each measured mode ``i`` with two or more model modes (0-based, all
    solved ones ``model_hz``) within :data:`CLOSE_MODES_SIGMA` x ``sigma_hz[i]`` of ``measured_hz[i]``.

    >>> close_modes(np.array([100.0, 200.0, 203.0]), np.array([100.0, 201.0]), np.array([1.0, 1.0]))
    [(1, (1, 2))]
    """
    out = []
    for i, (f, s) in enumerate(zip(measured_hz, sigma_hz)):
        near = tuple(int(j) for j in np.flatnonzero(np.abs(model_hz - f) <= CLOSE_MODES_SIGMA * s))
        if len(near) >= 2:
            out.append((i, near))
    return out


def _close_modes_status(problem: FitProblem, u: np.ndarray, found: set[str], warnings: list[str]) -> None:
    """The ``close_modes`` flag of every frequency block paired by order (no MAC ``pairer``)."""
    for block in problem.blocks:
        if not hasattr(block, "measured_hz") or getattr(block, "pairer", None) is not None:
            continue
        for i, near in close_modes(block.evaluator.frequencies(u), block.measured_hz, block.sigma_hz):
            found.add("close_modes")
            label = block.labels[i] if block.labels else i + 1
            warnings.append(
                f"{block.name}: model modes {', '.join(str(j + 1) for j in near)} all lie within {CLOSE_MODES_SIGMA:g} "
                f"standard uncertainties of measured mode {label} ({block.measured_hz[i]:.6g} Hz) at the optimum: "
                "pairing by order cannot tell which was measured (modes crossing); give mode shapes to pair by MAC"
            )


def status_flags(problem: FitProblem, est: Estimate, outcome: Outcome, *, converged: bool, status: str,
                 pairing_warnings: Sequence[str] = ()) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """``(flags, warnings)``: the flags in vocabulary order, and every warning sentence (the estimate's first)."""
    from .result import FLAGS

    names = problem.names
    span = problem.upper - problem.lower
    r, jac = est.residual, est.jacobian
    found: set[str] = set()
    warnings = list(pairing_warnings) + list(est.warnings)
    if not converged:
        found.add("not_converged")
        warnings.append(f"the local solver did not report convergence ({status}): the values are where it stopped, not an optimum")
    on_bound = any(side is not None for side in est.at_bound)
    if on_bound:
        found.add("at_bound")
    # the frequency residuals only (shape residuals have no sign to compare)
    rf = np.concatenate([b.residual(est.u) for b in problem.blocks if hasattr(b, "measured_hz")] or [r])
    if on_bound and rf.size and float(rf @ rf) > rf.size and (np.all(rf < 0) or np.all(rf > 0)):
        found.add("unreachable")
        where = "above" if np.all(rf < 0) else "below"
        warnings.append(
            f"all measured frequencies lie {where} every model frequency the parameter range can give: "
            "check the units or the model"
        )
    if est.competing:
        found.add("multimodal")
    with np.errstate(all="ignore"):
        sweep = np.linalg.norm(jac, axis=0) * span
    for name, sw in zip(names, sweep):
        if not np.isfinite(sw) or sw < FLAT_SWEEP_SIGMA:
            found.add("flat")
            warnings.append(
                f"the frequencies hardly depend on {name} at the optimum: sweeping it over its whole range would move "
                f"them by {sw:.2g} standard uncertainties (< {FLAT_SWEEP_SIGMA:g}); the data do not identify it"
            )
    scanned = outcome.scanned_chi2
    if scanned is not None and scanned.size and np.all(np.isfinite(scanned)):
        cmin, cmax = float(scanned.min()), float(scanned.max())
        if cmax - cmin <= FLAT_RELATIVE_CHANGE * cmin:
            found.add("flat")
            warnings.append(
                f"the chi-square changes by {cmax - cmin:.3g} ({(cmax - cmin) / cmin:.2%}, <= {FLAT_RELATIVE_CHANGE:.0%}) "
                f"over the whole range of {names[0]}: the data do not identify it"
            )
    _conditioning(names, jac, span, found, warnings)
    if pairing_warnings:
        found.add("ambiguous_pairing")
    _close_modes_status(problem, est.u, found, warnings)
    return tuple(f for f in FLAGS if f in found), tuple(dict.fromkeys(warnings))


def _conditioning(names, jac, span, found: set[str], warnings: list[str]) -> None:
    jtj = jac.T @ jac
    if len(names) > 1:
        with np.errstate(all="ignore"):
            cond = float(np.linalg.cond(jtj)) if np.all(np.isfinite(jtj)) else float("inf")
        if not np.isfinite(cond) or cond > ILL_CONDITIONED_COND:
            found.add("ill_conditioned")
            warnings.append(
                f"cond(J^T J) = {cond:.3g} in the fit variables exceeds {ILL_CONDITIONED_COND:.0e}: "
                f"the data do not identify {', '.join(names)} separately; their intervals are not meaningful"
            )
        return
    scaled = float(jtj[0, 0] * span[0] ** 2)
    if not np.isfinite(scaled) or scaled < 1.0 / ILL_CONDITIONED_COND:
        found.add("ill_conditioned")
        warnings.append(
            f"the frequencies do not depend on {names[0]} at the optimum (J^T J x range^2 = {scaled:.3g} "
            f"< {1.0 / ILL_CONDITIONED_COND:.0e}): its standard error is not meaningful"
        )
