"""What defines each core model, written once: one :class:`CoreModel` record per model, registered.

Every layer that needs a fact of a core model reads it here: the FE builders (``models``) their
parameter's name, unit, default and scale; the exact reference (``reference``, which shares no FE
code) the same default; the fleet its population transform; the paper study the model's label and
its columns in the paper's Tables 4-6; the command line its ``--model`` choices. What differs
between the models' physics stays with the physics: the FE builder
(:func:`rotor_id.models.register_model_builder`) and the reference's spans in its own terms
(:func:`rotor_id.reference.register_reference_core`), each keyed by the record's name (a test
checks that every registered model has both). Adding a core model is those three registrations
and nothing else; :func:`unregister_core_model` and its two peers take one away again.

The defaults are the averages of the paper's Table 5. This module imports nothing heavy (the
command line's parser reads it).

>>> core_model("branched").parameter, core_model("branched").default, core_model("branched").unit
('Kc', 51000000000.0, 'N/m')
>>> fitted_core_models()
('equivalent', 'unbranched', 'branched')
>>> core_model_of_parameter("E_core").name
'unbranched'
>>> core_model("Branched")
Traceback (most recent call last):
...
rotor_id.errors.ModelError: unknown model 'Branched'; expected one of shaft, equivalent, api684, unbranched, branched
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Callable, Literal, overload

from .errors import ModelError

__all__ = ["CoreModel", "register_core_model", "unregister_core_model", "RegisteredNames", "core_model", "core_model_names", "fitted_core_models",
           "paper_core_models", "core_model_of_parameter", "POPULATION_TRANSFORMS"]

#: The coordinates a fleet calibration puts a core parameter in (:mod:`rotor_id.fleet.transforms`).
POPULATION_TRANSFORMS = ("log10", "logit")


@dataclass(frozen=True)
class CoreModel:
    """One core model's facts.

    Attributes
    ----------
    name: the registry key and ``--model`` choice, e.g. ``"branched"``.
    summary: what the core is in this model, one line.
    parameter: the fitted parameter's name (``None``: the model has none).
    unit: its SI unit.
    default: its default value, SI (the paper's Table 5 average).
    log_scale: it spans decades and is fitted as ``log10`` of itself.
    population_transform: the fleet's coordinate for it, one of :data:`POPULATION_TRANSFORMS`.
    paper_label: the paper's name of the model (``"Model 03"``); ``None``: not one of the paper's.
    paper_error_column: the model's column in the paper's Tables 4 and 6
        (:class:`~rotor_id.paper.tables.ErrorRow`), e.g. ``"model03_pct"``.
    paper_value_field: the model's column in the paper's Table 5, e.g. ``"kc_n_per_m"``.
    takes_extensions: the diagnosis may add mechanisms (:mod:`rotor_id.models.extensions`) to it.
    """

    name: str
    summary: str
    parameter: str | None = None
    unit: str | None = None
    default: float | None = None
    log_scale: bool = False
    population_transform: Literal["log10", "logit"] | None = None
    paper_label: str | None = None
    paper_error_column: str | None = None
    paper_value_field: str | None = None
    takes_extensions: bool = False

    def __post_init__(self) -> None:
        has = [self.unit is not None, self.default is not None, self.population_transform is not None]
        if self.parameter is None and any(has):
            raise ModelError(f"core model {self.name!r}: a unit, default or transform without a parameter")
        if self.parameter is not None and not all(has):
            raise ModelError(f"core model {self.name!r}: parameter {self.parameter!r} needs a unit, a default and a population transform")
        if self.population_transform is not None and self.population_transform not in POPULATION_TRANSFORMS:
            raise ModelError(f"core model {self.name!r}: population_transform must be one of {', '.join(POPULATION_TRANSFORMS)}, "
                             f"got {self.population_transform!r}")
        paper = [self.paper_label, self.paper_error_column, self.paper_value_field]
        if any(p is not None for p in paper) and not all(p is not None for p in paper):
            raise ModelError(f"core model {self.name!r}: give all of paper_label, paper_error_column, paper_value_field or none")


_REGISTRY: dict[str, CoreModel] = {}


def register_core_model(model: CoreModel) -> CoreModel:
    """Add ``model`` to the registry (names and parameter names are unique); returns it."""
    if model.name in _REGISTRY:
        raise ModelError(f"core model {model.name!r} is registered twice")
    if model.parameter is not None and any(m.parameter == model.parameter for m in _REGISTRY.values()):
        raise ModelError(f"parameter {model.parameter!r} already belongs to a registered core model")
    _REGISTRY[model.name] = model
    return model


def unregister_core_model(name: str) -> None:
    """Remove ``name``'s record (an unknown name is a :class:`ModelError`). Its physics registered
    elsewhere (FE builder, reference) is unregistered there."""
    core_model(name)
    del _REGISTRY[name]


def core_model(name: str) -> CoreModel:
    """The registered record of ``name``; an unknown name is a :class:`ModelError` listing the valid ones."""
    try:
        return _REGISTRY[name]
    except (KeyError, TypeError):
        raise ModelError(f"unknown model {name!r}; expected one of {', '.join(_REGISTRY)}") from None


def core_model_names() -> tuple[str, ...]:
    """Every registered core model, in registration order."""
    return tuple(_REGISTRY)


def fitted_core_models() -> tuple[str, ...]:
    """The core models with a parameter to fit."""
    return tuple(n for n, m in _REGISTRY.items() if m.parameter is not None)


def paper_core_models() -> tuple[str, ...]:
    """The paper's three models, in its order (Model 01, 02, 03)."""
    return tuple(sorted((n for n, m in _REGISTRY.items() if m.paper_label is not None), key=lambda n: _REGISTRY[n].paper_label))


def core_model_of_parameter(parameter: str) -> CoreModel:
    """The core model whose parameter is ``parameter``; unknown: a :class:`ModelError` listing the valid ones."""
    for m in _REGISTRY.values():
        if m.parameter == parameter:
            return m
    valid = ", ".join(m.parameter for m in _REGISTRY.values() if m.parameter is not None)
    raise ModelError(f"no core model has the parameter {parameter!r}; valid: {valid}")


class RegisteredNames(Sequence[str]):
    """A registry's names, read whenever used (so a model registered later is in them): a read-only
    sequence equal to the tuple of the same names, e.g. the command line's ``--model`` choices.

    >>> names = RegisteredNames(fitted_core_models)
    >>> names == ("equivalent", "unbranched", "branched"), "shaft" in names, list(names)[-1]
    (True, False, 'branched')
    """

    __hash__ = None  # type: ignore[assignment]  # its content changes with the registry

    def __init__(self, names: Callable[[], tuple[str, ...]]) -> None:
        self._names = names

    @overload
    def __getitem__(self, index: int) -> str: ...
    @overload
    def __getitem__(self, index: slice) -> tuple[str, ...]: ...
    def __getitem__(self, index):
        return self._names()[index]

    def __len__(self) -> int:
        return len(self._names())

    def __contains__(self, name: object) -> bool:
        return name in self._names()

    def __eq__(self, other: object) -> bool:
        if isinstance(other, (tuple, RegisteredNames)):
            return self._names() == tuple(other)
        return NotImplemented

    def __repr__(self) -> str:
        return f"RegisteredNames({self._names()!r})"


register_core_model(CoreModel("shaft", "absent: the bare shaft and its discs (verification)"))
register_core_model(CoreModel(
    "equivalent", "a thicker shaft plus lumped discs (paper Model 01)", parameter="pt", unit="1", default=0.312,
    population_transform="logit", paper_label="Model 01", paper_error_column="model01_pct", paper_value_field="pt",
    takes_extensions=True))
register_core_model(CoreModel("api684", "a thicker shaft carrying the core's mass (API 684, paper Eq. 4)"))
register_core_model(CoreModel(
    "unbranched", "a hollow beam on the shaft's nodes (paper Model 02)", parameter="E_core", unit="Pa", default=12.0e9,
    log_scale=True, population_transform="log10", paper_label="Model 02", paper_error_column="model02_pct",
    paper_value_field="e_core_pa", takes_extensions=True))
register_core_model(CoreModel(
    "branched", "a second beam on an elastic layer (paper Model 03)", parameter="Kc", unit="N/m", default=5.1e10,
    log_scale=True, population_transform="log10", paper_label="Model 03", paper_error_column="model03_pct",
    paper_value_field="kc_n_per_m", takes_extensions=True))
