"""rotor_id: model updating and system identification of electrical-machine rotors.

Data flow: ``io`` (file formats, the atomic writer) -> ``geometry`` (a
validated :class:`Rotor`) -> ``fe`` (elements, mesh, assembly) -> ``models``
(the laminated-core models, differentiable in CasADi, and their extensions)
-> ``modal`` (free-free eigen-solve, exact sensitivities) -> ``fit`` (least
squares per rotor and across rotors) -> ``discrepancy`` (what the model
misses) -> ``report`` (text) -> ``cli`` (the ``rotor-id`` command). ``paper``
holds the source paper's tables, the rotor reconstructions and the study.
"""

from .errors import ImplausibleValueWarning, InputError, ModelError, RotorIdError, SolverError

__version__ = "0.1.0"

#: Exports loaded on first use (module ``__getattr__``), so that ``import rotor_id`` and
#: ``rotor-id --version`` do not import NumPy: name -> its module.
_LAZY = {name: "geometry" for name in ("Material", "ShaftSegment", "Core", "Ring", "Disc", "Rotor")}


def __getattr__(name: str):
    """``rotor_id.Rotor`` and the other geometry classes, imported on first access."""
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))

__all__ = [
    "__version__",
    "RotorIdError",
    "InputError",
    "ModelError",
    "SolverError",
    "ImplausibleValueWarning",
    "Material",
    "ShaftSegment",
    "Core",
    "Ring",
    "Disc",
    "Rotor",
]
