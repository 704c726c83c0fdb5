"""The text of an error budget and of a fit's noise test (formatting only)."""

from __future__ import annotations

from .values import format_value

__all__ = ["format_budget", "format_noise_test"]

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
