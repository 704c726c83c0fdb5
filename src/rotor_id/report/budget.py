"""The text of an error budget and of a fit's noise test (formatting only)."""

from __future__ import annotations

from .values import format_value

__all__ = ["format_budget", "format_shape_budget", "format_noise_test"]

_HEAD = ("mode", "measurement", "repeatability", "discretisation", "model_form", "geometry", "total")


def format_budget(budget, title: str = "[[Error budget]]") -> str:
    """A table of a :class:`~rotor_id.budget.ErrorBudget`: one row per mode, each part and the total, Hz."""
    from ..budget.budget import PARTS

    lines = [f"{title}  (standard uncertainties, Hz; total = root-sum-square, parts independent; "
             f"repeatability {budget.repeatability_pct:g} %)",
             "    " + "  ".join(f"{h:>14s}" if i else f"{h:>5s}" for i, h in enumerate(_HEAD)) + "  (Hz)"]
    total = budget.total_hz
    for i, label in enumerate(budget.mode_labels):
        mark = "*" if budget.measurement_defaulted[i] else " "
        cells = [f"{budget.part(p)[i]:14.4g}" for p in PARTS]
        lines.append(f"    {label:5d}  " + "  ".join(cells) + f"  {total[i]:14.4g}{mark}")
    if any(budget.measurement_defaulted):
        lines.append("    * measurement part defaulted (no std_hz in the file)")
    for name, row in zip(budget.model_form_swaps, [] if budget.model_form_by_swap is None else budget.model_form_by_swap):
        lines.append(f"    model form swap {name}: " + ", ".join(f"{v:.4g}" for v in row) + " Hz (per mode)")
    if budget.geometry_paths:
        lines.append("    geometry paths: " + ", ".join(budget.geometry_paths))
    lines.extend(f"    note: {n}" for n in budget.notes)
    return "\n".join(lines)


def format_shape_budget(budget, title: str = "[[Shape error budget]]") -> str:
    """A table of a :class:`~rotor_id.budget.ShapeErrorBudget`: per mode, one row per station, each part
    and the total, in the mode's amplitude scale."""
    from ..budget.budget import PARTS
    from ..budget.shape_budget import NOISE_STRUCTURE

    lines = [f"{title}  (standard uncertainties of the amplitudes, each mode's own scale; total = root-sum-square; "
             f"repeatability {budget.repeatability_pct:g} % of the mode's largest |amplitude|)"]
    total = budget.total
    for i, label in enumerate(budget.labels):
        paired = f", model mode {budget.model_modes[i] + 1}" if budget.model_modes else ""
        lines.append(f"    mode {label}{paired}:")
        lines.append("    " + "  ".join(f"{h:>14s}" if j else f"{'x m':>8s}" for j, h in enumerate(("x",) + _HEAD[1:])))
        for j, x in enumerate(budget.positions_m[i]):
            if total[i][j] == 0:
                lines.append(f"    {x:8.4f}  (normalising station: sigma 0, no residual row)")
                continue
            lines.append(f"    {x:8.4f}  " + "  ".join(f"{budget.part(p)[i][j]:14.3g}" for p in PARTS)
                         + f"  {total[i][j]:14.3g}")
    if budget.model_form_swaps:
        lines.append("    model form swaps: " + ", ".join(budget.model_form_swaps))
    if budget.geometry_paths:
        lines.append("    geometry paths: " + ", ".join(budget.geometry_paths))
    lines.append(f"    noise structure: {NOISE_STRUCTURE}")
    lines.extend(f"    note: {n}" for n in budget.notes)
    return "\n".join(lines)


def format_noise_test(result) -> str:
    """The noise test under the budget and, with lack of fit, the interval twice with which to quote."""
    test = result.noise_test
    lines = ["[[Noise test]]  (chi-square under the error budget, level 1 %)"]
    p = "n/a (no dof)" if test.dof <= 0 else f"{test.p_value:.3g}"
    lines.append(f"    chi-square {test.chi2:.4g} on {test.dof} dof, p = {p}, Birge ratio {test.birge_ratio:.3g}: "
                 + ("LACK OF FIT" if test.lack_of_fit else "consistent with the budget"))
    for name, unit, (a, b), (c, d) in zip(result.parameters, result.units, result.ci95, test.ci95_birge):
        lines.append(f"    {name}: formal 95% [{format_value(a, unit)}, {format_value(b, unit)}]; "
                     f"Birge-scaled 95% [{format_value(c, unit)}, {format_value(d, unit)}]")
    if test.quote == "birge":
        lines.append("    quote the Birge-scaled interval: it assumes the misfit is unstated noise alike in every mode; "
                     "if a missing mechanism causes it, neither interval covers the truth (rotor-id diagnose)")
    else:
        lines.append("    quote the formal interval (the data are consistent with the budget)")
    return "\n".join(lines)
