"""Formatting of single values (numerics live elsewhere; this only formats)."""

from __future__ import annotations

import math

__all__ = ["format_value"]


def format_value(value: float, unit: str) -> str:
    """A value with its unit, e.g. ``5.1e+10 N/m`` or ``0.312`` (dimensionless); ``n/a`` if not finite.

    >>> format_value(5.1e10, "N/m"), format_value(0.312, "1"), format_value(float("nan"), "Pa")
    ('5.1e+10 N/m', '0.312', 'n/a')
    """
    if value is None or not math.isfinite(value):
        return "n/a"
    if unit == "1":
        return f"{value:.4g}"
    return f"{value:.4g} {unit}"
