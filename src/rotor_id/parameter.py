"""The parameter: what a model defines of it, what a user sets of it, and the fit's vector.

Three things, one module, at the bottom of the layers (it imports only :mod:`rotor_id.errors`
and :mod:`rotor_id.text`), in the way lmfit's ``Parameter`` owns its bounds and its transform:

* :class:`ParameterSpec` -- the model's definition (name, SI unit, default, the model's own
  bounds, log scale). It owns the map to the *fit variable* ``u`` a fit works on (the value
  itself, or its base-10 logarithm for a log-scale parameter) and that map's chain rule:
  :meth:`~ParameterSpec.to_internal`, :meth:`~ParameterSpec.from_internal`,
  :meth:`~ParameterSpec.scale_gradient`.
* :class:`Parameter` / :class:`Parameters` -- what a user sets by name before a fit (``value``,
  ``min``, ``max``, ``vary``) and reads after it (``stderr``, ``ci95``).
* :func:`prepare_fit` -- the one step from a :class:`Parameters` set to the fit's vector: the
  varied names, the start ``u0`` and the bounds in ``u``.

>>> spec = ParameterSpec("Kc", "N/m", 5.1e10, 1e6, 1e15, log_scale=True)
>>> spec.to_internal(1e10), spec.from_internal(10.0)
(10.0, 10000000000.0)
>>> params = Parameters.from_specs([spec])
>>> params["Kc"].set(min=1e8, value=3e10)
>>> params["Kc"].min, params["Kc"].value, params["Kc"].vary
(100000000.0, 30000000000.0, True)
>>> vector = prepare_fit(params)
>>> vector.names, vector.u0.round(3).tolist(), vector.lower.tolist()
(('Kc',), [10.477], [8.0])
>>> params["kc"]
Traceback (most recent call last):
...
rotor_id.errors.InputError: params: no parameter 'kc'; valid names: Kc

Bounds may be narrowed within the model's own (:attr:`Parameter.bounds`), never widened: the
model is not defined outside them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Iterable, Iterator, Mapping, Sequence

import numpy as np

from .errors import InputError, ModelError
from .text import format_range, format_value

__all__ = ["ParameterSpec", "Parameter", "Parameters", "FitVector", "prepare_fit", "unknown_names_error"]

_LN10 = math.log(10.0)
#: Largest base-10 exponent a float holds; past it :meth:`ParameterSpec.from_internal` gives ``inf``.
_MAX_EXPONENT = 308.0


@dataclass(frozen=True)
class ParameterSpec:
    """One model parameter as the model defines it, in SI units.

    ``log_scale`` says the parameter spans decades and is best searched and fitted in log space
    (``E_core``, ``Kc``): its fit variable is ``u = log10(value)``; otherwise ``u = value``.
    """

    name: str
    unit: str
    default: float
    lower: float
    upper: float
    log_scale: bool = False
    description: str = ""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lower) and math.isfinite(self.upper) and self.lower < self.upper):
            raise ModelError(f"parameter {self.name}: bounds {format_range(self.lower, self.upper, self.unit)} are not an interval")
        if self.log_scale and self.lower <= 0:
            raise ModelError(f"parameter {self.name}: a log-scale parameter needs a positive lower bound")

    # ------------------------------------------------------------ the fit variable
    def to_internal(self, value: float) -> float:
        """Parameter value (SI) -> fit variable ``u``."""
        return math.log10(value) if self.log_scale else float(value)

    def from_internal(self, u: float) -> float:
        """Fit variable ``u`` -> parameter value (SI); ``inf`` past the float range, not an overflow."""
        u = float(u)
        if not self.log_scale:
            return u
        return math.inf if u > _MAX_EXPONENT else 10.0**u

    def from_internal_symbolic(self, u):
        """:meth:`from_internal` on a symbolic or array ``u`` (CasADi, numpy): ``10**u`` or ``u``."""
        return 10.0**u if self.log_scale else u

    def scale_gradient(self, u: float) -> float:
        """d value / d u at ``u``: ``ln 10 * value`` for a log-scale parameter, else 1 (the chain rule)."""
        return self.value_gradient(self.from_internal(u))

    def value_gradient(self, value: float) -> float:
        """d value / d u where the parameter is ``value`` (SI): :meth:`scale_gradient` without the round trip."""
        return _LN10 * float(value) if self.log_scale else 1.0

    @property
    def internal_bounds(self) -> tuple[float, float]:
        """The model's bounds in ``u``."""
        return self.to_internal(self.lower), self.to_internal(self.upper)


def unknown_names_error(what: str, unknown: Iterable[str], valid: Iterable[str], *, argument: str) -> InputError:
    """An :class:`InputError` naming the unknown names and listing the valid ones."""
    unknown, valid = list(unknown), list(valid)
    noun = what if len(unknown) == 1 else what + "s"
    names = ", ".join(repr(u) for u in unknown)
    return InputError(f"no {noun} {names}; valid names: {', '.join(valid) or 'none'}", field=argument)


@dataclass(eq=False)
class Parameter:
    """One fit parameter: ``value`` (start, or the fitted value in a result), ``min``, ``max``, ``vary``.

    ``spec`` is the model's :class:`ParameterSpec` (unit, log scale, the model's own bounds).
    ``stderr`` and ``ci95`` are ``None`` until a fit fills them (SI units).
    """

    spec: ParameterSpec
    value: float
    min: float
    max: float
    vary: bool = True
    stderr: float | None = None
    ci95: tuple[float, float] | None = None

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def unit(self) -> str:
        return self.spec.unit

    @property
    def bounds(self) -> tuple[float, float]:
        """The model's own bounds, which ``min`` and ``max`` may narrow but not widen."""
        return (self.spec.lower, self.spec.upper)

    def set(self, *, value: float | None = None, min: float | None = None, max: float | None = None,
            vary: bool | None = None) -> None:
        """Change any of ``value``, ``min``, ``max``, ``vary``; checked at once (InputError)."""
        new_min = self.min if min is None else _real(self.name, "min", min)
        new_max = self.max if max is None else _real(self.name, "max", max)
        new_value = self.value if value is None else _real(self.name, "value", value)
        if vary is not None and not isinstance(vary, bool):
            raise InputError(f"vary must be True or False, got {vary!r}", field=f"params[{self.name!r}].vary")
        lo, hi = self.bounds
        if not lo <= new_min < new_max <= hi:
            raise InputError(
                f"bounds {format_range(new_min, new_max, self.unit)} must be an interval within the model's "
                f"{format_range(lo, hi, self.unit)}", field=f"params[{self.name!r}]",
            )
        if not new_min <= new_value <= new_max:
            raise InputError(f"value {format_value(new_value, self.unit)} lies outside {format_range(new_min, new_max, self.unit)}",
                             field=f"params[{self.name!r}].value")
        self.min, self.max, self.value = new_min, new_max, new_value
        if vary is not None:
            self.vary = vary

    def copy(self) -> "Parameter":
        return Parameter(self.spec, self.value, self.min, self.max, self.vary, self.stderr, self.ci95)

    def __repr__(self) -> str:
        extra = "" if self.stderr is None else f", stderr={self.stderr:.4g}"
        return (f"<Parameter {self.name!r} value={self.value:.6g} {self.unit}, bounds=[{self.min:.4g}, {self.max:.4g}], "
                f"vary={self.vary}{extra}>")


def _real(name: str, what: str, x: object) -> float:
    try:
        v = float(x)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InputError(f"{what} must be a number, got {x!r}", field=f"params[{name!r}].{what}") from None
    if not math.isfinite(v):
        raise InputError(f"{what} must be finite, got {x!r}", field=f"params[{name!r}].{what}")
    return v


@dataclass(eq=False)
class Parameters(Mapping[str, Parameter]):
    """An ordered set of :class:`Parameter` by name (the model's order). Unknown names raise InputError."""

    items_: tuple[Parameter, ...] = field(default=())

    @classmethod
    def from_specs(cls, specs: Sequence[ParameterSpec]) -> "Parameters":
        """Defaults, the model's bounds, all varied."""
        return cls(tuple(Parameter(s, float(s.default), float(s.lower), float(s.upper)) for s in specs))

    @classmethod
    def fitted(cls, specs: Sequence[ParameterSpec], values, stderr, ci95) -> "Parameters":
        """A set of fitted values with ``stderr`` and ``ci95`` filled in (the model's bounds)."""
        return cls(tuple(
            Parameter(s, float(v), float(s.lower), float(s.upper), True, float(se), (float(ci[0]), float(ci[1])))
            for s, v, se, ci in zip(specs, values, stderr, ci95)
        ))

    def __getitem__(self, name: str) -> Parameter:
        for p in self.items_:
            if p.name == name:
                return p
        raise unknown_names_error("parameter", [name], self.names, argument="params")

    def __iter__(self) -> Iterator[str]:
        return iter(self.names)

    def __len__(self) -> int:
        return len(self.items_)

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.items_)

    @property
    def varied(self) -> tuple[str, ...]:
        """Names of the parameters a fit varies."""
        return tuple(p.name for p in self.items_ if p.vary)

    def valuesdict(self) -> dict[str, float]:
        """Name -> value (lmfit's spelling)."""
        return {p.name: p.value for p in self.items_}

    def copy(self) -> "Parameters":
        return Parameters(tuple(p.copy() for p in self.items_))

    def check_names(self, names: Iterable[str], *, argument: str) -> None:
        """Raise InputError listing the valid names if any of ``names`` is not in the set."""
        unknown = [n for n in names if n not in self.names]
        if unknown:
            raise unknown_names_error("parameter", unknown, self.names, argument=argument)

    def pretty(self) -> str:
        """One line per parameter, for a reader."""
        return "\n".join(repr(p) for p in self.items_)


@dataclass(frozen=True)
class FitVector:
    """The fit's vector over the varied parameters of a set (:func:`prepare_fit`).

    Attributes
    ----------
    names: the varied parameters, in the set's order.
    specs: their :class:`ParameterSpec`.
    u0: start, shape (n_varied,), fit variables.
    lower, upper: the user's ``min`` / ``max`` in fit variables, shape (n_varied,).
    """

    names: tuple[str, ...]
    specs: tuple[ParameterSpec, ...]
    u0: np.ndarray
    lower: np.ndarray
    upper: np.ndarray

    def values(self, u: Sequence[float]) -> np.ndarray:
        """Fit variables -> the varied parameters' values (SI), shape (n_varied,)."""
        return np.array([s.from_internal(x) for s, x in zip(self.specs, u)])


def prepare_fit(params: Parameters, names: Sequence[str] | None = None) -> FitVector:
    """The fit's vector of ``params``: the varied parameters in the set's order (or ``names``, in
    their order), their start ``u0`` and bounds in fit variables (lmfit's ``prepare_fit``)."""
    if names is not None:
        params.check_names(names, argument="names")
    chosen = params.varied if names is None else tuple(names)
    ps = [params[n] for n in chosen]
    specs = tuple(p.spec for p in ps)
    return FitVector(
        chosen, specs,
        np.array([s.to_internal(p.value) for s, p in zip(specs, ps)], dtype=float),
        np.array([s.to_internal(p.min) for s, p in zip(specs, ps)], dtype=float),
        np.array([s.to_internal(p.max) for s, p in zip(specs, ps)], dtype=float),
    )
