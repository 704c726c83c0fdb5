"""JSON output: the one NaN-to-null conversion and the one deterministic ``dumps``.

JSON has no NaN or infinity: every non-finite float becomes ``null``; keys
are sorted, so the same result always gives the same bytes.

>>> print(dumps_json({"b": float("nan"), "a": (1.0, 2)}, indent=None))
{"a": [1.0, 2], "b": null}
"""

from __future__ import annotations

import json
import math

__all__ = ["json_safe", "dumps_json", "finite_or_none"]


def json_safe(obj):
    """``obj`` with every non-finite float (NaN, inf) replaced by ``None``, recursively; tuples become lists.

    The one NaN-to-null conversion of the package: JSON has no NaN.

    >>> json_safe({"a": float("nan"), "b": (1.0, float("inf")), "c": [2]})
    {'a': None, 'b': [1.0, None], 'c': [2]}
    """
    import numpy as np

    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return [json_safe(v) for v in obj.tolist()]
    if isinstance(obj, (float, np.floating)):
        return finite_or_none(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


def finite_or_none(x) -> float | None:
    """``x`` as a Python float, or ``None`` when it is ``None``, NaN or infinite (JSON's ``null``).

    >>> finite_or_none(2), finite_or_none(float("nan")), finite_or_none(None)
    (2.0, None, None)
    """
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def dumps_json(obj, *, indent: int | None = 2) -> str:
    """``json.dumps`` of :func:`json_safe` ``(obj)`` with sorted keys; never writes NaN."""
    return json.dumps(json_safe(obj), indent=indent, sort_keys=True, allow_nan=False)
