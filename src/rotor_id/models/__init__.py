"""Core models: each turns a rotor into a differentiable :class:`FEModel`.

=============  ==========  ==================================================
name           parameter   what the core is
=============  ==========  ==================================================
``shaft``      none        absent: the bare shaft and its discs (verification)
``equivalent`` ``pt``      a thicker shaft plus lumped discs (paper Model 01)
``api684``     none        a thicker shaft carrying the core's mass (Eq. 4)
``unbranched`` ``E_core``  a hollow beam on the shaft's nodes (Model 02)
``branched``   ``Kc``      a second beam on an elastic layer (Model 03)
=============  ==========  ==================================================

>>> from rotor_id.geometry import Material, Rotor, ShaftSegment
>>> rotor = Rotor("bar", Material(2.1e11, 0.3, 7800.0), (ShaftSegment(1.0, 0.05),))
>>> model = build_model(rotor, "shaft")
>>> model.n_dof, round(model.total_mass_kg(), 4) == round(rotor.shaft_mass_kg, 4)
(102, True)
"""

from __future__ import annotations

from types import MappingProxyType
from typing import Callable, Mapping, Sequence

from ..core_models import RegisteredNames, core_model
from ..errors import ModelError
from ..geometry import Rotor
from ..parameter import ParameterSpec
from .base import FEModel, ModelAssembly, ModelOptions
from .branched import build_branched
from .equivalent import build_api684, build_equivalent, pt_upper_bound
from .shaft import build_shaft
from .unbranched import build_unbranched
from .extensions import EXTENSIONS, Extension, applicable_extensions
from .modifiers import Modifiers

__all__ = [
    "FEModel",
    "ModelAssembly",
    "ModelOptions",
    "ParameterSpec",
    "MODEL_BUILDERS",
    "MODEL_NAMES",
    "ModelBuilder",
    "register_model_builder",
    "unregister_model_builder",
    "build_model",
    "pt_upper_bound",
    "EXTENSIONS",
    "Extension",
    "Modifiers",
    "applicable_extensions",
    "ModelSpec",
    "ModelCache",
    "as_model_spec",
    "PROCESS_MODELS",
]

#: ``(rotor, options) -> FEModel``: each core model's FE physics.
ModelBuilder = Callable[[Rotor, ModelOptions], FEModel]
_BUILDERS: dict[str, ModelBuilder] = {}
#: The FE builders by core model name, in registration order (read-only and live:
#: :func:`register_model_builder` adds one).
MODEL_BUILDERS: Mapping[str, ModelBuilder] = MappingProxyType(_BUILDERS)
#: The names of :data:`MODEL_BUILDERS`, read whenever used.
MODEL_NAMES: Sequence[str] = RegisteredNames(lambda: tuple(_BUILDERS))


def register_model_builder(name: str, builder: ModelBuilder) -> ModelBuilder:
    """Register ``builder`` as core model ``name``'s FE physics; ``name`` must be a registered
    :class:`~rotor_id.core_models.CoreModel`, given one builder. Returns ``builder``."""
    core_model(name)
    if name in _BUILDERS:
        raise ModelError(f"the FE builder of core model {name!r} is registered twice")
    _BUILDERS[name] = builder
    return builder


def unregister_model_builder(name: str) -> None:
    """Remove ``name``'s FE builder (an unknown name is a :class:`ModelError`)."""
    if name not in _BUILDERS:
        raise ModelError(f"unknown model {name!r}; expected one of {', '.join(_BUILDERS)}")
    del _BUILDERS[name]


register_model_builder("shaft", build_shaft)
register_model_builder("equivalent", build_equivalent)
register_model_builder("api684", build_api684)
register_model_builder("unbranched", build_unbranched)
register_model_builder("branched", build_branched)


def build_model(rotor: Rotor, name: str, options: ModelOptions | None = None, **option_overrides) -> FEModel:
    """Build the named core model for ``rotor``.

    ``option_overrides`` are :class:`ModelOptions` fields, e.g.
    ``build_model(rotor, "branched", element_length_m=0.01)``.
    """
    if name not in MODEL_BUILDERS:
        raise ModelError(f"unknown model {name!r}; expected one of {', '.join(MODEL_NAMES)}")
    opts = options if options is not None else ModelOptions()
    if option_overrides:
        from dataclasses import replace

        opts = replace(opts, **option_overrides)
    if opts.extensions and not core_model(name).takes_extensions:
        raise ModelError(f"the {name!r} model takes no extensions")
    return MODEL_BUILDERS[name](rotor, opts)


# the spec builds through build_model above: imported once it is defined
from .spec import PROCESS_MODELS, ModelCache, ModelSpec, as_model_spec  # noqa: E402
