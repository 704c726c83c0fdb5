"""Figures. Each function takes results and returns PNG bytes (Agg backend, deterministic metadata)."""

from __future__ import annotations

import io
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["error_curves_png", "min_error_comparison_png", "figure_png"]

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
    fig.tight_layout()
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
