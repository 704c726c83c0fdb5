"""What "model" means at the entry points that build models: a :class:`ModelSpec`, and the one
:class:`ModelCache` of built models.

A :class:`ModelSpec` is a core model's name (:func:`rotor_id.core_models.core_model_names`) and its
:class:`~rotor_id.models.options.ModelOptions` (mesh, section choices, the extensions a diagnosis
adds): frozen and hashable, so it is a cache key, a task's payload and a dictionary key.
``spec.build(rotor)`` is ``build_model(rotor, spec.name, spec.options)``. The functions that
build a model per rotor (``fit_many``, ``calibrate_many``, ``diagnose``, ``calibrate_fleet``, the
paper's study) take one; a bare name string is accepted as shorthand for ``ModelSpec(name)``
(:func:`as_model_spec`). The functions that fit a given model (``fit_rotor``, ``calibrate``) take
built :class:`~rotor_id.models.base.FEModel` s.

>>> from rotor_id.geometry import Material, Rotor, ShaftSegment
>>> spec = ModelSpec("shaft", ModelOptions(element_length_m=0.05))
>>> spec == ModelSpec("shaft", ModelOptions(element_length_m=0.05)), hash(spec) == hash(ModelSpec("shaft", ModelOptions(element_length_m=0.05)))
(True, True)
>>> rotor = Rotor("bar", Material(2.1e11, 0.3, 7800.0), (ShaftSegment(1.0, 0.05),))
>>> spec.build(rotor).n_dof
42
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from dataclasses import dataclass, field, replace
from typing import Iterable

from ..core_models import core_model, core_model_names
from ..errors import InputError
from ..geometry import Rotor
from . import build_model
from .base import FEModel
from .options import ModelOptions

__all__ = ["ModelSpec", "ModelCache", "as_model_spec", "PROCESS_MODELS", "PROCESS_MODELS_SIZE"]


@dataclass(frozen=True)
class ModelSpec:
    """A core model by name with its options; ``build(rotor)`` makes the :class:`FEModel`.

    Attributes
    ----------
    name: a core model (:func:`rotor_id.core_models.core_model_names`: ``"shaft"``,
        ``"equivalent"``, ``"api684"``, ``"unbranched"``, ``"branched"``).
    options: the modelling choices (default ``ModelOptions()``: the default mesh, no extensions);
        ``options.extensions`` names the mechanisms added to the core model.

    Raises
    ------
    InputError: an unknown name (the valid ones listed), options that are not ``ModelOptions``,
        or extensions on a core model that takes none.
    """

    name: str
    options: ModelOptions = field(default_factory=ModelOptions)

    def __post_init__(self) -> None:
        valid = core_model_names()
        if not isinstance(self.name, str) or self.name not in valid:
            raise InputError(f"unknown model {self.name!r}; valid names: {', '.join(valid)}", field="model")
        if not isinstance(self.options, ModelOptions):
            raise InputError(f"options must be ModelOptions (rotor_id.models.ModelOptions), got "
                             f"{type(self.options).__name__}", field="model.options")
        if self.options.extensions and not core_model(self.name).takes_extensions:
            raise InputError(f"the {self.name!r} model takes no extensions, got {list(self.options.extensions)}",
                             field="model.options.extensions")

    def build(self, rotor: Rotor) -> FEModel:
        """The model of ``rotor`` (a new build each call; :class:`ModelCache` keeps them)."""
        return build_model(rotor, self.name, self.options)

    def with_extensions(self, extensions: Iterable[str]) -> "ModelSpec":
        """This core model with ``extensions`` instead of its own (order-independent: kept sorted,
        so the same set is the same spec and the same cache entry)."""
        return replace(self, options=replace(self.options, extensions=tuple(sorted(extensions))))

    @property
    def element_length_m(self) -> float | None:
        """The mesh's target element length, m (``None``: the default mesh)."""
        return self.options.element_length_m


def as_model_spec(model: ModelSpec | str, *, argument: str = "model") -> ModelSpec:
    """``model`` as a :class:`ModelSpec`: a spec as it is, a name as ``ModelSpec(name)``; else an
    :class:`InputError` naming ``argument``."""
    if isinstance(model, ModelSpec):
        return model
    if isinstance(model, str):
        return ModelSpec(model)
    raise InputError(f"{argument} must be a ModelSpec or a core model's name, got {type(model).__name__}", field=argument)


class ModelCache:
    """Built models by ``(spec, rotor)``, the last ``maxsize`` used kept (least recently used evicted).

    A model is immutable, so one built model serves every fit of the same rotor and spec (a
    diagnosis's refits, a Monte-Carlo study, the leave-one-out calibrations). Safe to share between
    threads. ``hits`` and ``misses`` count the look-ups. Built models (compiled CasADi functions)
    are never shipped: a cache sent to another process (pickled with a task) arrives there as that
    process's :data:`PROCESS_MODELS`, so the tasks a worker runs share its models.
    """

    def __init__(self, maxsize: int = 64):
        if isinstance(maxsize, bool) or not isinstance(maxsize, int) or maxsize < 1:
            raise InputError(f"maxsize must be a positive integer, got {maxsize!r}", field="maxsize")
        self.maxsize = maxsize
        self.hits = 0
        self.misses = 0
        self._models: OrderedDict[tuple[ModelSpec, Rotor], FEModel] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, spec: ModelSpec, rotor: Rotor) -> FEModel:
        """``spec.build(rotor)``, built once while kept."""
        key = (spec, rotor)
        with self._lock:
            model = self._models.get(key)
            if model is not None:
                self._models.move_to_end(key)
                self.hits += 1
                return model
        model = spec.build(rotor)  # outside the lock: a build takes up to a second
        with self._lock:
            self.misses += 1
            self._models[key] = model
            self._models.move_to_end(key)
            while len(self._models) > self.maxsize:
                self._models.popitem(last=False)
        return model

    def __reduce__(self):
        return (_process_models, ())

    def __len__(self) -> int:
        return len(self._models)

    def clear(self) -> None:
        with self._lock:
            self._models.clear()


#: Entries of :data:`PROCESS_MODELS`.
PROCESS_MODELS_SIZE = 128
#: The one per-process cache: the models of the tasks a process pool runs (the leave-one-out
#: calibrations of ``calibrate_many`` and the paper's study build each rotor's model once per
#: worker process, as a serial loop over prebuilt models would). A task cannot be handed a cache
#: (it is shipped to another process), so its function reads this one; in-process callers pass
#: their own :class:`ModelCache` instead.
PROCESS_MODELS = ModelCache(PROCESS_MODELS_SIZE)


def _process_models() -> ModelCache:
    """:data:`PROCESS_MODELS` of the process that unpickles a :class:`ModelCache`."""
    return PROCESS_MODELS
