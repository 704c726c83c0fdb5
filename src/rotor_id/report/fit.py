"""The text report of a single-rotor fit (:meth:`FitResult.fit_report`); formatting only."""

from __future__ import annotations

from .budget import format_budget, format_noise_test, format_shape_budget
from ..fit.vary import CORRELATION_LIMIT, inseparable_pairs
from .mac import format_mac_matrix
from .values import format_value

__all__ = ["format_fit", "format_ceiling", "ceiling_sentence", "ceiling_probability_sentence", "separation_sentences"]


def _budget_lines(result) -> list[str]:
    """The error budget, the shapes' budget (if any) and the noise test of a fit under the budget."""
    if getattr(result, "error_budget", None) is None:
        return []
    lines = [format_budget(result.error_budget)]
    if getattr(result, "shape_error_budget", None) is not None:
        lines.append(format_shape_budget(result.shape_error_budget))
    return lines + [format_noise_test(result)]


def format_fit(result) -> str:
    """Multi-line report of a :class:`~rotor_id.fit.result.FitResult`."""
    lines = [f"[[Fit]] rotor {result.rotor}, model {result.model}, solver {result.solver}"]
    lines.append(
        f"    converged: {result.converged} ({result.status}); evaluations: {result.evaluations}"
        + (f" (+{result.per_mode_evaluations} for per-mode values)" if result.per_mode_evaluations else "")
    )
    lines.append("    status flags: " + (", ".join(result.flags) if result.flags else "none"))
    lines.append(
        f"    chi-square {result.chi2:.4g}, dof {result.dof}, reduced {result.reduced_chi2:.4g}; "
        f"uncertainty basis: {result.uncertainty_basis}"
    )
    if getattr(result, "noise_model", "measured") == "budget":
        lines.append("    noise model: budget (sigma = the error budget's total per mode"
                     + ("; the shapes' sigma their budget's total per station)"
                        if getattr(result, "shape_error_budget", None) is not None else ")"))
    lines.append("[[Parameters]]")
    test = getattr(result, "noise_test", None)
    birge = test.ci95_birge if test is not None and test.quote == "birge" else [None] * len(result.parameters)
    for name, unit, v, se, (a, b), side, scaled in zip(
        result.parameters, result.units, result.values, result.stderr, result.ci95, result.at_bound, birge
    ):
        flag = f"  ON {side.upper()} BOUND" if side else ""
        if scaled is not None:
            flag += (f"  LACK OF FIT: quote the Birge-scaled 95% [{format_value(scaled[0], unit)}, "
                     f"{format_value(scaled[1], unit)}]")
        lines.append(
            f"    {name:8s} = {format_value(v, unit)} +/- {format_value(se, unit)}  "
            f"95% [{format_value(a, unit)}, {format_value(b, unit)}]{flag}"
        )
    corr = getattr(result, "correlation", None)
    if corr is not None and len(result.parameters) > 1:
        lines.append("[[Correlations]]")
        for i in range(len(result.parameters)):
            for j in range(i + 1, len(result.parameters)):
                lines.append(f"    C({result.parameters[i]}, {result.parameters[j]}) = {corr[i, j]:+.3f}")
        lines.extend(f"    {s}" for s in separation_sentences(result))
    lines.append("[[Modes]]  (pairing by " + result.pairing.method + ")")
    lines.append("    label  model#  measured Hz   model Hz   error %")
    for lab, m, fm, fs, e in zip(result.mode_labels, result.pairing.model_modes, result.measured_hz, result.model_hz, result.errors_pct):
        lines.append(f"    {lab:5d}  {m + 1:6d}  {fm:11.1f}  {fs:9.1f}  {e:+8.2f}")
    lines.append(f"    mean |error| (paper's criterion): {result.mean_abs_error_pct:.2f} %")
    lines += _mac_lines(result)
    if result.per_mode_values:
        lines.append("[[Per-mode values]]  (parameter reproducing each mode alone)")
        unit = result.units[0]
        for lab, vals in zip(result.mode_labels, result.per_mode_values):
            text = ", ".join(format_value(v, unit) for v in vals) if vals else "none in bounds"
            lines.append(f"    mode {lab}: {text}")
        spread = result.per_mode_spread
        if spread is not None:
            lines.append(f"    spread: {format_value(spread[0], unit)} to {format_value(spread[1], unit)}")
    lines += _budget_lines(result)
    if result.warnings:
        lines.append("[[Warnings]]")
        lines.extend(f"    {w}" for w in result.warnings)
    if getattr(result, "notes", ()):
        lines.append("[[Notes]]")
        lines.extend(f"    {n}" for n in result.notes)
    return "\n".join(lines)


def separation_sentences(result) -> list[str]:
    """A sentence per pair of fitted parameters the data do not separate (:func:`rotor_id.fit.vary.inseparable_pairs`)."""
    return [f"the data cannot separate {a} and {b}: their estimates correlate {c:+.3f} (beyond {CORRELATION_LIMIT}), "
            "so only a combination of them is determined; fix one, or add data that moves them differently"
            for a, b, c in inseparable_pairs(getattr(result, "parameters", ()), getattr(result, "correlation", None))]


def _mac_lines(result) -> list[str]:
    """The ``[[MAC]]`` block of a fit with shapes: measured x model at the fitted value, the pairs marked."""
    mac = result.pairing.mac
    if mac is None:
        return []
    shaped = [(lab, k) for lab, k, m in zip(result.mode_labels, result.pairing.model_modes, result.mac) if m is not None]
    if len(shaped) != mac.shape[0]:  # the MAC matrix of another pairing than the result's modes (not expected)
        return []
    return (["[[MAC]]  (measured shapes down, model modes across, at the fitted value; * the pair used)"]
            + format_mac_matrix([lab for lab, _ in shaped], mac, [k for _, k in shaped]))


def ceiling_sentence(result, above) -> str:
    """What a measured frequency above the physical ceiling means, naming the modes."""
    labels = ", ".join(str(result.mode_labels[i]) for i in above)
    return (f"measured mode(s) {labels} lie above the rotor's physical ceiling (the full stack bonded at the shaft's "
            "steel modulus): a geometry or mass problem of the rotor file, not a core parameter")


def format_ceiling(limits, result, above, prob=None) -> str:
    """The ``[[Physical ceiling]]`` block of ``rotor-id fit``: bonded steel core (an upper bound per mode) and
    dead-mass core (a reference, not a bound: :mod:`rotor_id.modal.ceiling`) per paired mode; with ``prob``
    (a :class:`~rotor_id.modal.ceiling_prior.CeilingProbability`) the probability of each measured mode lying
    above its ceiling over the file's ``[uncertainty]`` table, or the note that there is no prior."""
    lines = ["[[Physical ceiling]]  (ceiling: the stiffest admissible core, bonded at the shaft's steel modulus, an upper",
             "    bound mode by mode; dead mass: the core bonded as mass without stiffness, its modes in order, a reference",
             "    and not a lower bound: a core on a soft link has modes of its own, so its k-th mode may lie below)",
             "    label  model#  measured Hz  ceiling Hz  dead-mass Hz" + ("  P(above)  MC se" if prob is not None else "")]
    for i, (lab, m, f) in enumerate(zip(result.mode_labels, result.pairing.model_modes, result.measured_hz)):
        mark = "  ABOVE THE CEILING" if i in above else ""
        cells = "" if prob is None else f"  {_prob_cell(prob.p_above[i], 8)}  {_prob_cell(prob.p_above_se[i], 5)}"
        lines.append(f"    {lab:5d}  {m + 1:6d}  {f:11.1f}  {limits.ceiling_hz[m]:10.1f}  {limits.floor_hz[m]:12.1f}{cells}{mark}")
    if above:
        lines.append("    " + ceiling_sentence(result, above))
    if prob is not None:
        lines.append("    " + ceiling_probability_sentence(prob))
    return "\n".join(lines)


def _prob_cell(x: float, width: int) -> str:
    return f"{'-':>{width}}" if x != x else f"{x:{width}.3f}"


def ceiling_probability_sentence(prob) -> str:
    """Where ``P(above)`` comes from (draws, valid draws, the uncertainty used), or why there is none."""
    if prob.source == "none":
        return f"P(above): none ({prob.note})"
    q = ", ".join(f"{lo:.0f}-{hi:.0f}" for lo, hi in zip(prob.ceiling_q_hz[0], prob.ceiling_q_hz[2]))
    return (f"P(above): probability that the measured frequency lies above its ceiling over the rotor file's [uncertainty] "
            f"table ({prob.n_valid} valid of {prob.n_draws} draws, each rebuilt and solved, seed {prob.seed}), with each "
            f"frequency's standard uncertainty (std_hz, else 1 %); MC se: its Monte Carlo standard error, an upper bound "
            f"(never 0 where no draw fell on one side; --ceiling-draws asks for more draws); the ceiling's "
            f"95 % range over the draws per mode: {q} Hz" + (f"; {prob.note}" if prob.note else ""))
