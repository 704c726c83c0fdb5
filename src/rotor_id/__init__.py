"""rotor_id: model updating and system identification of electrical-machine rotors.

Data flow: ``io`` (file formats) -> ``geometry`` (a validated :class:`Rotor`)
-> ``fe`` (elements, mesh, assembly) -> ``models`` (the laminated-core models,
differentiable in CasADi) -> ``modal`` (free-free eigen-solve, exact
sensitivities) -> ``cli``.
"""

from .errors import ImplausibleValueWarning, InputError, ModelError, RotorIdError, SolverError
from .geometry import Core, Disc, Material, Ring, Rotor, ShaftSegment

__version__ = "0.1.0"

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
