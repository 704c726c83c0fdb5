"""The text table of a joint calibration (``rotor-id calibrate``); formatting only."""

from __future__ import annotations

from .values import format_value

__all__ = ["format_calibration_text"]


def format_calibration_text(result) -> str:
    """The human-readable table of a :class:`~rotor_id.fit.joint.JointResult`."""
    d = result.to_dict()
    unit = result.unit
    low, high = d["ci95"]
    if low is not None and high is not None:
        interval = f"  95% [{format_value(low, unit)}, {format_value(high, unit)}]"
    elif result.objective != "lsq":
        interval = f"  (no interval for objective {result.objective})"
    else:
        interval = "  (no interval)"
    bound = f"  ON {result.at_bound.upper()} BOUND" if result.at_bound else ""
    lines = [
        f"model {result.model}, objective {result.objective}, {len(result.rotors)} rotors",
        f"{result.parameter} = {format_value(result.value, unit)}{interval}{bound}",
        "",
        f"{'rotor':<12}  {'mean |error| %':>14}  {'leave-one-out %':>15}  {'value without it':>16}",
    ]
    loo, loo_values = d["leave_one_out"], d["leave_one_out_values"]
    for name in result.rotors:
        mean = d["per_rotor"][name]
        left_out = "-" if loo is None or loo[name] is None else f"{loo[name]:.2f}"
        without = "-" if loo_values is None or loo_values[name] is None else format_value(loo_values[name], unit)
        lines.append(f"{name:<12}  {mean:>14.2f}  {left_out:>15}  {without:>16}")
    lines += [
        "",
        f"worst |error| over all rotors and modes: {result.worst_abs_error_pct:.2f} %",
        f"converged: {result.converged} ({result.status}); evaluations: {result.evaluations}",
    ]
    return "\n".join(lines)
