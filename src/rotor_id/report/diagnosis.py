"""Plain-text report of a :class:`~rotor_id.discrepancy.Diagnosis` (``rotor-id diagnose``); formatting only."""

from __future__ import annotations

import math
from typing import Any, Sequence

from ..discrepancy.diagnose import ALPHA
from ..fit.engine import bound_side
from ..fit.result import per_mode_spread
from .mac import format_mac_matrix
from .values import format_value

__all__ = ["format_diagnosis_text", "parameter_specs", "per_mode_spread"]


def parameter_specs(rotor, base_model) -> dict[str, Any]:
    """Name -> :class:`~rotor_id.parameter.ParameterSpec` of the base model and every extension that applies to it."""
    from ..models.extensions import EXTENSIONS

    specs = {p.name: p for p in base_model.parameters}
    for ext in EXTENSIONS.values():
        if base_model.name in ext.applies_to:
            for p in ext.parameters(rotor):
                specs.setdefault(p.name, p)
    return specs


def _opt(x) -> float | None:
    """``x`` as a float, ``None`` where it is not finite (the report writes "n/a" for it)."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def _p_text(p: float | None) -> str:
    if p is None:
        return "p = n/a"
    return "p < 1e-300" if p == 0.0 else f"p = {p:.3g}"


def _pct(v: float | None) -> str:
    return "n/a" if v is None else f"{v:.2f} %"


def _unit(name: str, specs: dict[str, Any]) -> str:
    spec = specs.get(name)
    return spec.unit if spec is not None else "1"


def _value(name: str, value: float | None, specs: dict[str, Any]) -> str:
    value = _opt(value)
    spec = specs.get(name)
    text = format_value(float("nan") if value is None else value, _unit(name, specs))
    side = bound_side(spec, value) if spec is not None and value is not None else None
    if side is not None:
        text += f"  ON {side.upper()} BOUND"
    return text


def _base_name(d) -> str:
    return next(iter(d.base.estimates))


def _verdict_lines(d, specs: dict[str, Any]) -> list[str]:
    base, p = d.base, _opt(d.base_p_value)
    base_name = _base_name(d)
    lines = [f"[[Diagnosis]] rotor {d.rotor}, base model {d.base_model}"]
    drawing = getattr(d, "tolerance_test", None)
    if d.verdict == "consistent" and drawing is not None:
        lines.append("    verdict: CONSISTENT - the base model fits the data within the noise once the drawing is "
                     "free within its [uncertainty] tolerances (the drawing as stated does not; see the notes)")
    elif d.verdict == "consistent":
        lines.append("    verdict: CONSISTENT - the base model fits the frequencies within the measurement noise")
    else:
        what = ("no candidate mechanism explains it" if tuple(d.causes) == ("unexplained",)
                else "missing mechanism: " + " + ".join(d.causes))
        lines.append(f"    verdict: DISCREPANCY - the base model misses the data by more than the noise; {what}")
    rel = ">=" if p is None or p >= ALPHA else "<"
    lines.append(f"    noise test: chi2 = {float(base.chi2):.4g}, dof {base.dof}, {_p_text(p)} "
                 f"({rel} alpha = {ALPHA * 100:g} %)")
    if drawing is not None:
        lines.append(f"    with the drawing free within its tolerances: chi2 = {drawing.chi2:.4g}, dof {drawing.dof}, "
                     f"{_p_text(_opt(drawing.p_value))}; the drawing it needs: chi2 = {drawing.drawing_chi2:.4g}, "
                     f"dof {drawing.drawing_dof}, {_p_text(_opt(drawing.drawing_p_value))} (each against alpha/2)")
    lines.append(f"    noise model: {d.noise_model}")
    lines.append(f"    base fit: {base_name} = {_value(base_name, base.estimates[base_name], specs)}")
    return lines


def _residual_lines(d, labels: Sequence[int], measured_hz: Sequence[float]) -> list[str]:
    chosen = d.chosen
    excluded = set(chosen.excluded_modes)
    kept = [lab for lab in labels if lab not in excluded]
    after = dict(zip(kept, (_opt(e) for e in chosen.errors_pct)))
    after_name = ("base + " + " + ".join(chosen.causes)) if chosen.causes else "base"
    if tuple(d.causes) == ("unexplained",) and chosen.causes:
        after_name = "best candidate " + " + ".join(chosen.causes) + " (fails the noise test)"
    lines = ["[[Residuals per mode]]  (model - measured; sigma = the mode's standard deviation)",
             f"    after = {after_name}",
             "    label  measured Hz  before sigma  before %   after %"]
    for lab, f, r, e in zip(labels, measured_hz, d.residuals_sigma, d.base.errors_pct):
        a, r, e = after.get(lab), _opt(r), _opt(e)
        a_text = "set aside" if lab in excluded else ("n/a" if a is None else f"{a:+.2f}")
        r_text = "n/a" if r is None else f"{r:+.2f}"
        e_text = "n/a" if e is None else f"{e:+.2f}"
        lines.append(f"    {lab:5d}  {f:11.1f}  {r_text:>12}  {e_text:>8}  {a_text:>8}")
    return lines


def _per_mode_lines(d, labels: Sequence[int], specs: dict[str, Any]) -> list[str]:
    base_name = _base_name(d)
    spec, unit = specs.get(base_name), _unit(base_name, specs)
    values = [[_opt(v) for v in vals] for vals in d.per_mode_values]
    lines = [f"[[Per-mode values]]  ({base_name} reproducing each mode alone)"]
    for lab, vals in zip(labels, values):
        text = ", ".join(format_value(v, unit) for v in vals if v is not None) if vals else "none in bounds"
        lines.append(f"    mode {lab}: {text}")
    spread = per_mode_spread(values)
    if spread is None:
        lines.append("    spread: n/a (fewer than two modes have a value)")
    else:
        lo, hi = spread
        factor = f" (factor {hi / lo:.3g})" if lo > 0 and spec is not None and spec.log_scale else ""
        lines.append(f"    spread: {format_value(lo, unit)} to {format_value(hi, unit)}{factor}")
    return lines


def _cause_lines(d, specs: dict[str, Any], mechanisms: dict[str, str]) -> list[str]:
    lines = ["[[Causes]]"]
    if not d.causes:
        lines.append("    none (consistent)")
    for cause in d.causes:
        sentence = mechanisms.get(cause, "no candidate brings the residuals within the noise"
                                  if cause == "unexplained" else "")
        form = d.forms.get(cause)
        lines.append(f"    {cause}" + (f" (form {form})" if form else "") + (f": {sentence}" if sentence else ""))
    if d.closest:
        lines.append(f"    closest candidate (fails the noise test): {d.closest}")
    lines.append("    estimates:" if d.estimates else "    estimates: none")
    for name, v in d.estimates.items():
        lines.append(f"      {name:18s} = {_value(name, v, specs)}")
    lines.append("[[Alternatives]]  (also passing the noise test, AIC within 2 of the chosen cause: "
                 "the data cannot tell them apart)")
    lines.append("    " + (", ".join(d.alternatives) if d.alternatives else "none"))
    lines.append("[[Excluded modes]]")
    lines.append("    " + (", ".join(f"mode {m} (spurious)" for m in d.excluded_modes) if d.excluded_modes else "none"))
    return lines


def _gain_lines(d, heldout: bool) -> list[str]:
    lines = ["[[Gain]]  (mean |error|; held out: each mode predicted by a diagnosis of the others, nested)",
             f"    errors:   before {_pct(_opt(d.error_before_pct))}, after {_pct(_opt(d.error_after_pct))}"]
    if not heldout:
        lines.append("    held out: not computed (--no-heldout)")
    elif d.verdict == "consistent":
        lines.append("    held out: not computed (consistent: nothing to compare)")
    else:
        why = " (no chosen model)" if tuple(d.causes) == ("unexplained",) else ""
        lines.append(f"    held out: before {_pct(_opt(d.heldout_error_before_pct))}, "
                     f"after {_pct(_opt(d.heldout_error_after_pct))}{why}")
    return lines


def _shape_lines(d, shapes, specs: dict[str, Any]) -> list[str]:
    base_name = _base_name(d)
    value = format_value(float(d.base.estimates[base_name]), _unit(base_name, specs))
    lines = [f"[[Mode shapes]]  (base model at {base_name} = {value}, pairing by {getattr(shapes, 'pairing', 'order')})"]
    if not shapes.labels:
        lines.append("    no measured shape belongs to a measured mode")
    for lab, mac in zip(shapes.labels, shapes.mac):
        mac = _opt(mac)
        lines.append(f"    mode {lab}: MAC {'n/a' if mac is None else f'{mac:.4f}'}")
    cross = getattr(shapes, "cross_mac", None)
    if cross is not None and len(shapes.labels):
        lines.append("    cross-MAC (measured shapes down, model modes across; * the pair used):")
        lines += ["  " + line for line in format_mac_matrix(shapes.labels, cross, shapes.model_modes)]
    lines.append("    COMAC per station:")
    for x, c in zip(shapes.stations_m, shapes.comac):
        c = _opt(c)
        lines.append(f"      x = {float(x):.4f} m: {'n/a' if c is None else f'{c:.4f}'}")
    return lines


def format_diagnosis_text(
    diagnosis,
    *,
    labels: Sequence[int],
    measured_hz: Sequence[float],
    specs: dict[str, Any],
    mechanisms: dict[str, str] | None = None,
    heldout: bool = True,
    shapes=None,
) -> str:
    """The human-readable report of ``rotor-id diagnose`` of a :class:`~rotor_id.discrepancy.Diagnosis`.

    ``labels``/``measured_hz``: the measured modes (Hz); ``specs``: parameter name ->
    Parameter (units, bounds); ``mechanisms``: cause -> one sentence; ``heldout``: whether
    the held-out errors were asked for; ``shapes``: the
    :class:`~rotor_id.modal.shapes.ShapeComparison` of the base fit, or ``None``.
    Values that are not finite (NaN) are written ``n/a``.
    """
    lines = (_verdict_lines(diagnosis, specs)
             + _residual_lines(diagnosis, labels, measured_hz)
             + _per_mode_lines(diagnosis, labels, specs)
             + _cause_lines(diagnosis, specs, mechanisms or {})
             + _gain_lines(diagnosis, heldout))
    if shapes is not None:
        lines += _shape_lines(diagnosis, shapes, specs)
    if diagnosis.notes:
        lines.append("[[Notes]]")
        lines.extend(f"    {n}" for n in diagnosis.notes)
    return "\n".join(lines)
