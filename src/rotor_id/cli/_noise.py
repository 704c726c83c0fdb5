"""The noise-model options of ``fit``, ``calibrate`` and ``diagnose`` (parse only)."""

from __future__ import annotations

import argparse
import math

__all__ = ["add_noise_arguments", "noise_options", "shape_noise_option"]

#: As ``rotor_id.fit.budgeted.NOISE_MODELS`` (tests/test_budget_cli.py checks they agree).
NOISE_MODEL_CHOICES = ("budget", "measured")


def _percentage(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a percentage >= 0, got {text!r}") from None
    if not (math.isfinite(value) and value >= 0.0):
        raise argparse.ArgumentTypeError(f"expected a percentage >= 0, got {text!r}")
    return value


def add_noise_arguments(p: argparse.ArgumentParser, *, shapes: bool = False) -> None:
    """The noise options; ``shapes``: also ``--shape-repeatability-pct`` (commands that read ``--shapes``)."""
    p.add_argument("--noise-model", choices=NOISE_MODEL_CHOICES, default="budget",
                   help="budget (default): sigma per mode = the error budget's total (measurement, repeatability, "
                   "discretisation, model form, geometry; docs/error_budget.md); measured: the file's std_hz only")
    p.add_argument("--repeatability-pct", type=_percentage, metavar="PCT",
                   help="the budget's test-to-test repeatability floor, %% of each frequency (default 0.3, an "
                   "engineering judgement: docs/error_budget.md)")
    if shapes:
        p.add_argument("--shape-repeatability-pct", type=_percentage, metavar="PCT",
                       help="with --shapes: the shapes' budget's repeatability floor, %% of each mode's largest "
                       "|amplitude| (default 1, an engineering judgement: docs/error_budget.md)")


def noise_options(args: argparse.Namespace) -> tuple[str, float | None]:
    """``(noise_model, repeatability_pct)``; ``--repeatability-pct`` with ``--noise-model measured`` is refused."""
    from ..errors import InputError

    if args.noise_model == "measured" and args.repeatability_pct is not None:
        raise InputError("--repeatability-pct applies to --noise-model budget only", field="--repeatability-pct")
    return args.noise_model, args.repeatability_pct


def shape_noise_option(args: argparse.Namespace) -> float | None:
    """``--shape-repeatability-pct``; refused with ``--noise-model measured``."""
    from ..errors import InputError

    if args.noise_model == "measured" and args.shape_repeatability_pct is not None:
        raise InputError("--shape-repeatability-pct applies to --noise-model budget only",
                         field="--shape-repeatability-pct")
    return args.shape_repeatability_pct
