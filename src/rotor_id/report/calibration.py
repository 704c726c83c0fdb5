"""The text table of a joint calibration (``rotor-id calibrate``); formatting only."""

from __future__ import annotations

import math

from .values import format_value

__all__ = ["format_calibration_text"]


def _finite(x) -> bool:
    return x is not None and math.isfinite(float(x))


def _interval(result) -> str:
    low, high = result.ci95
    unit = result.unit
    if _finite(low) and _finite(high):
        return f"  95% [{format_value(float(low), unit)}, {format_value(float(high), unit)}]"
    if result.objective != "lsq":
        return f"  (no interval for objective {result.objective})"
    return "  (no interval)"


def format_calibration_text(result) -> str:
    """The human-readable table of a :class:`~rotor_id.fit.joint_result.JointResult`.

    One row per rotor: mean |error| (%) at the shared value, with the value calibrated
    on the other rotors (leave one rotor out, ``-`` when not computed) and that value.
    """
    unit = result.unit
    bound = f"  ON {result.at_bound.upper()} BOUND" if result.at_bound else ""
    lines = [
        f"model {result.model}, objective {result.objective}, {len(result.rotors)} rotors",
        f"{result.parameter} = {format_value(result.value, unit)}{_interval(result)}{bound}",
        "",
        f"{'rotor':<12}  {'mean |error| %':>14}  {'leave-one-out %':>15}  {'value without it':>16}",
    ]
    loo = result.leave_one_out or {}
    for name in result.rotors:
        mean = float(result.mean_abs_error_pct[name])
        value, error = loo.get(name, (None, None))
        left_out = f"{float(error):.2f}" if _finite(error) else "-"
        without = format_value(float(value), unit) if _finite(value) else "-"
        lines.append(f"{name:<12}  {mean:>14.2f}  {left_out:>15}  {without:>16}")
    lines += [
        "",
        f"worst |error| over all rotors and modes: {result.worst_abs_error_pct:.2f} %",
        f"converged: {result.converged} ({result.status}); evaluations: {result.evaluations}",
    ]
    return "\n".join(lines)
