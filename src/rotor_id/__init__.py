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
