"""Figures. Each function takes results and returns PNG bytes (Agg backend, deterministic metadata)."""

from __future__ import annotations

import io
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = [
    "error_curves_png",
    "min_error_comparison_png",
    "figure_png",
    "diagnosis_residuals_png",
    "per_mode_values_png",
    "mode_shapes_png",
]

_MARKERS = ("D", "s", "x", "^", "o", "v")


def figure_png(fig) -> bytes:
    """Render and close a figure; no timestamps, so the same figure gives the same bytes."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, metadata={"Software": None})
    plt.close(fig)
    return buf.getvalue()


def error_curves_png(curves: Sequence, title: str, optima: dict[str, float] | None = None, log_x: bool = False) -> bytes:
    """A grid of error curves (one panel per rotor): |error| per mode and the mean, as the paper's Figs. 7-9.

    ``curves`` are :class:`~rotor_id.paper.study.ErrorCurve`; ``optima`` marks
    each rotor's fitted value with a vertical line.
    """
    n = len(curves)
    cols = 3
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.0 * cols, 3.0 * rows), squeeze=False)
    for ax, c in zip(axes.ravel(), curves):
        for k in range(c.abs_errors_pct.shape[1]):
            ax.plot(c.values, c.abs_errors_pct[:, k], marker=_MARKERS[k % len(_MARKERS)], markevery=6, ms=4, lw=0.9, label=f"mode {k + 1}")
        ax.plot(c.values, c.mean_abs_error_pct, color="red", lw=2.0, label="mean")
        if optima and c.rotor in optima:
            ax.axvline(optima[c.rotor], color="k", ls=":", lw=1.0)
        if log_x:
            ax.set_xscale("log")
        ax.set_ylim(0, min(60.0, float(np.nanmax(c.abs_errors_pct)) * 1.05 + 1e-9))
        ax.set_title(c.rotor, fontsize=9)
        ax.set_xlabel(c.parameter, fontsize=8)
        ax.set_ylabel("|error| %", fontsize=8)
        ax.tick_params(labelsize=7)
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    axes.ravel()[0].legend(fontsize=7)
    fig.suptitle(title, fontsize=11)
    # Fixed margins, not tight_layout: on log axes that one spent about three quarters of the figure's
    # time measuring tick labels (5.6 s against 1.25 s for a 3 x 3 grid, measured under load 6).
    fig.subplots_adjust(left=0.055, right=0.99, bottom=0.06 / rows * 3, top=1.0 - 0.075 / rows * 3,
                        wspace=0.22, hspace=0.42 + 0.1 * (rows == 1))
    return figure_png(fig)


def min_error_comparison_png(rotors: Sequence[str], models: Sequence[str], paper: dict, ours: dict, band: dict) -> bytes:
    """Bars of the paper's minimum errors against ours, with our reconstruction band as error bars.

    ``paper[model][rotor]``, ``ours[model][rotor]`` and ``band[model][rotor] = (low, high)`` in per cent.
    """
    fig, axes = plt.subplots(1, len(models), figsize=(4.5 * len(models), 3.6), sharey=True, squeeze=False)
    x = np.arange(len(rotors))
    for ax, m in zip(axes.ravel(), models):
        p = [paper[m][r] for r in rotors]
        o = np.array([ours[m][r] for r in rotors])
        lo = o - np.array([band[m][r][0] for r in rotors])
        hi = np.array([band[m][r][1] for r in rotors]) - o
        ax.bar(x - 0.2, p, 0.4, label="paper (Table 4)")
        ax.bar(x + 0.2, o, 0.4, yerr=[np.maximum(lo, 0), np.maximum(hi, 0)], capsize=2, label="ours (band over reconstructions)")
        ax.set_xticks(x, rotors, rotation=60, fontsize=7)
        ax.set_title(m, fontsize=9)
        ax.set_ylabel("minimum mean |error| %", fontsize=8)
    axes.ravel()[0].legend(fontsize=7)
    fig.tight_layout()
    return figure_png(fig)


# ---------------------------------------------------------------- diagnosis
def _as_dict(d) -> dict:
    return d.to_dict() if hasattr(d, "to_dict") else d


def _after_label(d: dict) -> str:
    causes = d["chosen"]["causes"]
    if not causes:
        return "after (base model: consistent)"
    name = " + ".join(causes)
    if d["causes"] == ["unexplained"]:
        return f"best candidate {name} (fails the noise test)"
    return f"after: base + {name}"


def diagnosis_residuals_png(d, labels: Sequence[int] | None = None) -> bytes:
    """Bars of each mode's error (model - measured, % of measured) before (base) and after (chosen model).

    ``d`` is a :class:`~rotor_id.discrepancy.Diagnosis` or its ``to_dict()``;
    ``labels`` are the measured mode labels (default 1..n). A mode the chosen
    model sets aside as spurious has no "after" bar and is marked.
    """
    d = _as_dict(d)
    before = np.array([np.nan if e is None else e for e in d["base"]["errors_pct"]], float)
    n = before.size
    labels = list(labels) if labels is not None else list(range(1, n + 1))
    excluded = set(d["chosen"]["excluded_modes"])
    kept = [lab for lab in labels if lab not in excluded]
    after = np.full(n, np.nan)
    for lab, e in zip(kept, d["chosen"]["errors_pct"]):
        after[labels.index(lab)] = np.nan if e is None else e
    x = np.arange(n)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    ax.bar(x - 0.2, before, 0.4, color="tab:gray", label=f"before: {d['base_model']} "
           f"(mean |e| {d['error_before_pct']:.2f} %)")
    ax.bar(x + 0.2, after, 0.4, color="tab:blue", label=_after_label(d)
           + (f" (mean |e| {d['chosen']['mean_abs_error_pct']:.2f} %)" if d["chosen"]["causes"] else ""))
    for i, lab in enumerate(labels):
        if lab in excluded:
            ax.annotate("set aside", (x[i] + 0.2, 0.0), ha="center", va="bottom", fontsize=7, color="tab:red",
                        rotation=90)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xticks(x, [f"mode {lab}" for lab in labels], fontsize=8)
    ax.set_ylabel("error (model - measured) %", fontsize=8)
    ax.tick_params(labelsize=7)
    p = d["base_p_value"]
    ptxt = "n/a" if p is None else ("< 1e-300" if p == 0.0 else f"= {p:.3g}")
    ax.set_title(f"{d['rotor']}: {d['verdict']} (base model's noise test: p {ptxt}, alpha {d['alpha']:g})", fontsize=9)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.09), frameon=False)
    fig.tight_layout()
    return figure_png(fig)


def per_mode_values_png(d, unit: str, labels: Sequence[int] | None = None, name: str | None = None) -> bytes:
    """Each measured mode's own parameter value(s) (reproducing that mode alone) against the fitted value.

    Log y axis for parameters in N/m or Pa (``Kc``, ``E_core``). A mode no
    value within the bounds reproduces is marked at the bottom.
    """
    d = _as_dict(d)
    vals = d["per_mode_values"]
    n = len(vals)
    labels = list(labels) if labels is not None else list(range(1, n + 1))
    name = name or next(iter(d["base"]["estimates"]))
    fitted = d["base"]["estimates"][name]
    log = unit in ("N/m", "Pa")
    fig, ax = plt.subplots(figsize=(6.0, 3.8))
    if fitted is not None:
        ax.axhline(fitted, color="tab:red", lw=1.5, label=f"fitted (base {d['base_model']}): {fitted:.4g} {unit}")
    after = d["chosen"]["estimates"].get(name)
    if d["chosen"]["causes"] and after is not None:
        fails = " (fails the noise test)" if d["causes"] == ["unexplained"] else ""
        ax.axhline(after, color="tab:blue", ls="--", lw=1.2,
                   label=f"with {' + '.join(d['chosen']['causes'])}{fails}: {after:.4g} {unit}")
    shown = False
    missing = []
    for i, v in enumerate(vals):
        v = [x for x in v if x is not None]
        if v:
            ax.plot([i] * len(v), v, "o", color="k", ms=6, label=None if shown else "per-mode value")
            shown = True
        else:
            missing.append(i)
    if log:
        ax.set_yscale("log")
    ax.set_xlim(-0.5, n - 0.5)
    ax.set_xticks(range(n), [f"mode {lab}" + ("\n(none in bounds)" if i in missing else "")
                             for i, lab in enumerate(labels)], fontsize=8)
    ax.set_ylabel(f"{name} ({unit})" if unit != "1" else name, fontsize=8)
    ax.tick_params(labelsize=7)
    ax.set_title(f"{d['rotor']}: per-mode {name} (a spread means one value cannot fit all modes)", fontsize=9)
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    return figure_png(fig)


def mode_shapes_png(comparison, title: str = "", core_m: tuple[float, float] | None = None) -> bytes:
    """Measured against model mode shapes along the shaft, one panel per mode (as the paper's Fig. 10).

    ``comparison`` is a :class:`~rotor_id.modal.shapes.ShapeComparison`:
    model curves normalised to max |w| = 1, measured points scaled by their
    modal scale factor. ``core_m`` = (start, end) shades the core.
    """
    c = comparison
    n = len(c.labels)
    cols = min(max(n, 1), 2)
    rows = max(1, int(np.ceil(n / cols)))
    fig, axes = plt.subplots(rows, cols, figsize=(4.6 * cols, 2.8 * rows), squeeze=False, sharex=True)
    for i, ax in enumerate(axes.ravel()):
        if i >= n:
            ax.axis("off")
            continue
        if core_m is not None:
            ax.axvspan(core_m[0], core_m[1], color="0.92", lw=0, label="core")
        ax.axhline(0.0, color="0.6", lw=0.6)
        ax.plot(c.curve_x_m, c.curves[i], color="tab:blue", lw=1.5, label=f"model ({c.frequencies_hz[i]:.0f} Hz)")
        ax.plot(c.positions_m[i], c.measured[i], "o", color="tab:red", ms=5, mfc="none", mew=1.3, label="measured")
        ax.set_ylim(-1.25, 1.25)
        ax.set_title(f"mode {c.labels[i]} (model mode {c.model_modes[i] + 1}, {c.frequencies_hz[i]:.0f} Hz): MAC {c.mac[i]:.3f}", fontsize=9)
        ax.set_ylabel("deflection (max |w| = 1)", fontsize=8)
        ax.tick_params(labelsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("axial position x (m)", fontsize=8)
    handles, names = axes.ravel()[0].get_legend_handles_labels() if n else ([], [])
    names = [("model" if nm.startswith("model") else nm) for nm in names]
    height = fig.get_figheight()
    top = 1.0 - (0.5 if title else 0.3) / height  # room for the title and the legend, in inches
    fig.tight_layout()
    fig.subplots_adjust(top=top - 0.3 / height)  # and for the panels' titles
    if handles:
        fig.legend(handles, names, loc="lower center", ncol=len(handles), fontsize=8, frameon=False,
                   bbox_to_anchor=(0.5, top - 0.03 / height))
    if title:
        fig.suptitle(title, fontsize=10, y=1.0 - 0.05 / height, va="top")
    return figure_png(fig)
