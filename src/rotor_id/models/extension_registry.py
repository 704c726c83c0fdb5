"""The extension record and its registry: what a mechanism is, how it is registered and applied to a build.

An :class:`Extension` is a named physical mechanism a base core model lacks, with its own
parameters (CasADi symbols, so the exact sensitivities come for free); it acts on the model in
two ways only: :attr:`Extension.modifies` returns fields of the typed, frozen
:class:`~rotor_id.models.modifiers.Modifiers` that the builders receive, and
:attr:`Extension.elements` returns elements of its own, which
:meth:`~rotor_id.models.base.ModelAssembly.finish` adds. :func:`apply_extensions` does both for
a build. The catalogue of mechanisms registers itself in :mod:`rotor_id.models.extensions`
(import :data:`EXTENSIONS` from there, so that it is filled).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

from ..core_models import core_model, core_model_names
from ..errors import ModelError
from ..geometry import Rotor
from ..parameter import ParameterSpec
from .base import ModelAssembly
from .modifiers import AppliedExtensions, Modifiers, modifiers_from

__all__ = ["Extension", "Form", "EXTENSIONS", "register", "apply_extensions", "applicable_extensions", "CORE_MODELS",
           "Symbols", "sets_modifier", "extended_parameter_names"]

#: The core models the extensions may extend (their records say ``takes_extensions``).
CORE_MODELS = tuple(n for n in core_model_names() if core_model(n).takes_extensions)

Symbols = tuple[Any, ...]


@dataclass(frozen=True)
class Form:
    """One form of a mechanism family: which of its parameters are free, the others held.

    ``free`` names the parameters fitted; ``fixed`` holds the others at stated values
    (a parameter in neither is held at its default); ``start`` gives starting values of
    free parameters (the rest start at the probe). A form with fewer free parameters
    leaves frequency-only data degrees of freedom for the noise test.
    """

    free: tuple[str, ...]
    fixed: Mapping[str, float] = field(default_factory=dict)
    start: Mapping[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class Extension:
    """A physical mechanism with its own parameters.

    Attributes
    ----------
    name: registry key and cause name, e.g. ``"core_shear"``.
    mechanism: one sentence naming the physics.
    applies_to: base models it can extend.
    parameters: ``rotor -> tuple[ParameterSpec, ...]`` (bounds may depend on the rotor);
        the defaults must leave the base model unchanged.
    modifies: ``(rotor, symbols) -> {Modifiers field: value}``, or ``None``.
    elements: ``(assembly, symbols) -> list of elements``, called once the base elements are
        in place (reads the assembly's nodes and layer pairs); or ``None``.
    probe: ``rotor -> values``: a clearly present but plausible magnitude (default: mid-bounds).
    forms: ``rotor -> {name: Form}``: the family's named forms (e.g. the contact profile's
        smooth, loose-middle, loose-ends and lost-zone forms); default one form, all free.
    unavailable: ``rotor -> reason or None``: why the mechanism cannot exist on this rotor
        (no rings for ``ring_mass``); building it there is a :class:`ModelError`.
    """

    name: str
    mechanism: str
    applies_to: tuple[str, ...]
    parameters: Callable[[Rotor], tuple[ParameterSpec, ...]]
    modifies: Callable[[Rotor, Symbols], Mapping[str, Any]] | None = None
    elements: Callable[[ModelAssembly, Symbols], list[Any]] | None = None
    probe: Callable[[Rotor], tuple[float, ...]] | None = None
    forms: Callable[[Rotor], dict[str, Form]] | None = None
    unavailable: Callable[[Rotor], str | None] | None = None

    def probe_values(self, rotor: Rotor) -> tuple[float, ...]:
        """A clearly-present but plausible magnitude of the mechanism, for screening (default: the midpoint of the bounds)."""
        if self.probe is not None:
            return self.probe(rotor)
        return tuple(0.5 * (p.lower + p.upper) for p in self.parameters(rotor))

    def family(self, rotor: Rotor) -> dict[str, Form]:
        """The named forms of the mechanism (one, ``"full"``, with every parameter free, by default)."""
        if self.forms is not None:
            return self.forms(rotor)
        return {"full": Form(free=tuple(p.name for p in self.parameters(rotor)))}

    def available_on(self, rotor: Rotor) -> bool:
        """Whether the mechanism can exist on ``rotor`` (e.g. ``ring_mass`` needs rings)."""
        return self.unavailable is None or self.unavailable(rotor) is None


EXTENSIONS: dict[str, Extension] = {}


def register(extension: Extension) -> Extension:
    """Add an extension to the registry (names are unique)."""
    if extension.name in EXTENSIONS:
        raise ModelError(f"extension {extension.name!r} is registered twice")
    EXTENSIONS[extension.name] = extension
    return extension


def _check(base: str, names: tuple[str, ...], rotor: Rotor) -> list[Extension]:
    out = []
    for name in names:
        if name not in EXTENSIONS:
            raise ModelError(f"unknown extension {name!r}; known: {', '.join(EXTENSIONS)}")
        ext = EXTENSIONS[name]
        if base not in ext.applies_to:
            raise ModelError(f"extension {name!r} does not apply to the {base!r} model (only to {', '.join(ext.applies_to)})")
        reason = ext.unavailable(rotor) if ext.unavailable is not None else None
        if reason is not None:
            raise ModelError(f"extension {name!r} cannot apply to rotor {rotor.name!r}: {reason}")
        out.append(ext)
    if len(set(names)) != len(names):
        raise ModelError(f"an extension is listed twice in {names}")
    return out


def apply_extensions(asm: ModelAssembly, base: str) -> AppliedExtensions:
    """The extensions of ``asm.options``: their parameters registered, their modifiers and element makers.

    Call once the base model's own parameters are registered (the extensions' come after).
    Two extensions setting the same modifier are refused.
    """
    names = tuple(asm.options.extensions)
    if names and not asm.parameters:
        raise ModelError("apply_extensions: register the base model's parameter first (the extensions' come after it)")
    changes: dict[str, Any] = {}
    setter: dict[str, str] = {}
    completions = []
    for ext in _check(base, names, asm.rotor):
        syms = tuple(asm.add_parameter(p) for p in ext.parameters(asm.rotor))
        for key, value in (ext.modifies(asm.rotor, syms) if ext.modifies is not None else {}).items():
            if key in changes:
                raise ModelError(f"extensions {setter[key]!r} and {ext.name!r} both set the modifier {key!r}")
            changes[key], setter[key] = value, ext.name
        if ext.elements is not None:
            completions.append(lambda a, make=ext.elements, s=syms: make(a, s))
    return AppliedExtensions(names=names, modifiers=modifiers_from(changes, source=setter), completions=tuple(completions))


def extended_parameter_names(rotor: Rotor, base_names: tuple[str, ...], extensions: tuple[str, ...]) -> tuple[str, ...]:
    """The parameter names of a model built with ``extensions`` (in that order, as its options list
    them), without building it: the base model's ``base_names`` first, then each extension's own
    parameters in its order, as :func:`apply_extensions` registers them."""
    return tuple(base_names) + tuple(p.name for name in _check_names(extensions) for p in EXTENSIONS[name].parameters(rotor))


def _check_names(names: tuple[str, ...]) -> tuple[str, ...]:
    unknown = [n for n in names if n not in EXTENSIONS]
    if unknown:
        raise ModelError(f"unknown extension(s) {unknown}; known: {', '.join(EXTENSIONS)}")
    return tuple(names)


def applicable_extensions(rotor: Rotor, base: str) -> tuple[str, ...]:
    """Names of the registered extensions that apply to ``base`` and can exist on ``rotor``."""
    return tuple(n for n, e in EXTENSIONS.items() if base in e.applies_to and e.available_on(rotor))


def sets_modifier(key: str) -> Callable[[Rotor, Symbols], dict[str, Any]]:
    """``modifies`` for a one-parameter extension that sets one modifier field to its symbol."""
    if key not in Modifiers.__dataclass_fields__:
        raise ModelError(f"no modifier {key!r}; valid: {', '.join(Modifiers.__dataclass_fields__)}")
    return lambda rotor, syms: {key: syms[0]}
