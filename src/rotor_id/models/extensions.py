"""Candidate model extensions: named physical mechanisms a base core model lacks.

Each :class:`Extension` brings its own parameters (CasADi symbols, so the
exact sensitivities come for free) and acts on the model at two points of
its build: :attr:`Extension.install` sets *modifiers* that the builders read
while they create elements (a stiffness or mass factor, a layer profile), and
:attr:`Extension.complete` adds elements once the base model is in place (a
rotational layer, a lumped mass). Adding a mechanism is one
:func:`register` call in this module.

Every extension's default values leave the base model unchanged, so a base
model and its extension agree at the defaults:

>>> from rotor_id.geometry import Core, Material, Rotor, ShaftSegment
>>> from rotor_id.models import build_model
>>> from rotor_id.modal import solve_modes
>>> rotor = Rotor("r", Material(2.05e11, 0.29, 7850.0), (ShaftSegment(0.3, 0.07), ShaftSegment(0.2, 0.09),
...               ShaftSegment(0.3, 0.07)), core=Core(start_m=0.3, length_m=0.2, outer_diameter_m=0.22, mass_kg=40.0))
>>> base = solve_modes(build_model(rotor, "branched")).frequencies_hz
>>> ext = build_model(rotor, "branched", extensions=("core_shear",))
>>> ext.parameter_names
('Kc', 'core_shear_factor')
>>> bool(abs(solve_modes(ext).frequencies_hz / base - 1).max() < 1e-9)
True
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import casadi as ca

from ..errors import ModelError
from ..fe.elements import RigidDisc, RotationalLayer
from ..geometry import Rotor
from .base import ModelAssembly, Parameter

__all__ = ["Extension", "EXTENSIONS", "register", "install_extensions", "complete_extensions", "CORE_MODELS"]

CORE_MODELS = ("equivalent", "unbranched", "branched")


@dataclass(frozen=True)
class Extension:
    """A physical mechanism with its own parameters.

    Attributes
    ----------
    name: registry key, e.g. ``"core_shear"``.
    mechanism: one sentence naming the physics.
    applies_to: base models it can extend.
    parameters: ``rotor -> tuple[Parameter, ...]`` (bounds may depend on the rotor);
        the defaults must leave the base model unchanged.
    install: ``(assembly, symbols) -> None``, before the base elements are made
        (sets ``assembly.modifiers``).
    complete: ``(assembly, symbols) -> None``, after them (adds elements); may be ``None``.
    """

    name: str
    mechanism: str
    applies_to: tuple[str, ...]
    parameters: Callable[[Rotor], tuple[Parameter, ...]]
    install: Callable[[ModelAssembly, tuple[ca.SX, ...]], None] | None = None
    complete: Callable[[ModelAssembly, tuple[ca.SX, ...]], None] | None = None
    probe: Callable[[Rotor], tuple[float, ...]] | None = None

    def probe_values(self, rotor: Rotor) -> tuple[float, ...]:
        """A clearly-present but plausible magnitude of the mechanism, for screening (default: the midpoint of the bounds)."""
        if self.probe is not None:
            return self.probe(rotor)
        return tuple(0.5 * (p.lower + p.upper) for p in self.parameters(rotor))


EXTENSIONS: dict[str, Extension] = {}


def register(extension: Extension) -> Extension:
    """Add an extension to the registry (names are unique)."""
    if extension.name in EXTENSIONS:
        raise ModelError(f"extension {extension.name!r} is registered twice")
    EXTENSIONS[extension.name] = extension
    return extension


def _check(base: str, names: tuple[str, ...]) -> list[Extension]:
    out = []
    for name in names:
        if name not in EXTENSIONS:
            raise ModelError(f"unknown extension {name!r}; known: {', '.join(EXTENSIONS)}")
        ext = EXTENSIONS[name]
        if base not in ext.applies_to:
            raise ModelError(f"extension {name!r} does not apply to the {base!r} model (only to {', '.join(ext.applies_to)})")
        out.append(ext)
    if len(set(names)) != len(names):
        raise ModelError(f"an extension is listed twice in {names}")
    return out


def install_extensions(asm: ModelAssembly, base: str) -> None:
    """Register the extensions' parameters and let them set modifiers (call after the base parameter)."""
    names = tuple(asm.options.extensions)
    asm.extensions = names
    symbols: dict[str, tuple[ca.SX, ...]] = {}
    for ext in _check(base, names):
        syms = tuple(asm.add_parameter(p) for p in ext.parameters(asm.rotor))
        symbols[ext.name] = syms
        if ext.install is not None:
            ext.install(asm, syms)
    asm.modifiers["_extension_symbols"] = symbols


def complete_extensions(asm: ModelAssembly) -> None:
    """Let the extensions add their elements (call before ``finish``)."""
    symbols = asm.modifiers.get("_extension_symbols", {})
    for name in asm.extensions:
        ext = EXTENSIONS[name]
        if ext.complete is not None:
            ext.complete(asm, symbols[name])


# =================================================================== registry
def _set(key: str) -> Callable[[ModelAssembly, tuple[Any, ...]], None]:
    def install(asm: ModelAssembly, syms: tuple[Any, ...]) -> None:
        asm.modifiers[key] = syms[0]

    return install


register(Extension(
    name="core_shear",
    mechanism="the laminated stack's transverse shear stiffness is far below its bending stiffness "
    "(the orthotropic core of Garvey et al.): the core beam's kappa G A is scaled by a factor",
    applies_to=("unbranched", "branched"),
    parameters=lambda rotor: (Parameter("core_shear_factor", "1", 1.0, 1e-4, 1.0, log_scale=True,
                                        description="core shear stiffness / isotropic value"),),
    install=_set("core_shear_factor"),
    probe=lambda rotor: (0.1,),
))


def _rotational_layer(asm: ModelAssembly, syms: tuple[Any, ...]) -> None:
    k_r = syms[0] / asm.rotor.core.length_m
    for shaft_nodes, core_nodes, length, _ in asm.layer_pairs:
        asm.elements.append(RotationalLayer(shaft_nodes, core_nodes, length, k_r))


register(Extension(
    name="interface_rotation",
    mechanism="the core-shaft interface also resists relative rotation of the sections: a rotational "
    "layer of total stiffness Kr spread along the stack",
    applies_to=("branched",),
    parameters=lambda rotor: (Parameter("Kr", "N m/rad", 1e-2, 1e-2, 1e16, log_scale=True,
                                        description="total rotational link stiffness (1e-2: negligible)"),),
    complete=_rotational_layer,
    probe=lambda rotor: (1e7,),
))


def _profile(asm: ModelAssembly, syms: tuple[Any, ...]) -> None:
    core = asm.rotor.core
    a = syms[0]

    def profile(x_m: float) -> Any:
        xi = (2.0 * (x_m - core.start_m) / core.length_m) - 1.0  # -1 .. 1 along the stack
        return 1.0 + a * (3.0 * xi * xi - 1.0)  # mean 1 over the stack: Kc stays the total

    asm.modifiers["layer_profile"] = profile


register(Extension(
    name="contact_profile",
    mechanism="the core-shaft coupling is not uniform along the stack: k(x) = Kc/L (1 + a (3 xi^2 - 1)), "
    "a > 0 stiff near the end plates and loose in the middle, a < 0 the reverse",
    applies_to=("branched",),
    parameters=lambda rotor: (Parameter("contact_profile_a", "1", 0.0, -0.45, 0.95,
                                        description="profile amplitude (0: uniform)"),),
    install=_profile,
    probe=lambda rotor: (0.5,),
))

register(Extension(
    name="core_mass",
    mechanism="the core's true mass differs from the nominal one (bars, slot fill, ventilation channels)",
    applies_to=CORE_MODELS,
    parameters=lambda rotor: (Parameter("core_mass_factor", "1", 1.0, 0.6, 1.4, description="core mass / nominal"),),
    install=_set("core_mass_factor"),
    probe=lambda rotor: (1.1,),
))

register(Extension(
    name="shaft_modulus",
    mechanism="the shaft's Young's (and shear) modulus differs from the nominal one",
    applies_to=CORE_MODELS,
    parameters=lambda rotor: (Parameter("shaft_modulus_factor", "1", 1.0, 0.7, 1.3, description="shaft E / nominal"),),
    install=_set("shaft_modulus_factor"),
    probe=lambda rotor: (1.05,),
))


def _end_mass(asm: ModelAssembly, syms: tuple[Any, ...]) -> None:
    asm.elements.append(RigidDisc(node=0, mass_kg=syms[0]))


register(Extension(
    name="end_mass",
    mechanism="an unmodelled lumped mass at the left (drive) shaft end: a coupling half, a fan",
    applies_to=CORE_MODELS,
    parameters=lambda rotor: (Parameter("end_mass_kg", "kg", 0.0, 0.0, 0.2 * rotor.total_mass_kg,
                                        description="lumped mass at x = 0"),),
    complete=_end_mass,
    probe=lambda rotor: (0.03 * rotor.total_mass_kg,),
))
