"""An exact, mesh-free reference solver for free-free bending of rotors.

Independent of :mod:`rotor_id.fe` and :mod:`rotor_id.models` by design (it
imports neither): the rotor is a chain of uniform Timoshenko spans (the core
as a second beam on an elastic layer where it is one) and rigid bodies, each
span solved exactly through the matrix exponential of its state-space form,
assembled as an exact dynamic stiffness, roots counted by Wittrick-Williams.
It is the truth the finite-element models converge to and the generator of
synthetic measurements. Each core model's physics in its terms is one
:class:`ReferenceCore`, registered with :func:`register_reference_core`.
"""

from .description import Beam, RigidBody, ReferenceRotor, Span
from .core_spans import CoreSpans, ReferenceCore, ReferenceOptions, register_reference_core, unregister_reference_core
from .from_rotor import REFERENCE_MODELS, from_rotor
from .solver import ReferenceModes, count_roots, solve_reference
from .modal_mass import mass_normalised_deflection_at, modal_masses

__all__ = ["from_rotor", "REFERENCE_MODELS", "ReferenceCore", "CoreSpans", "ReferenceOptions", "register_reference_core",
           "unregister_reference_core", "Beam", "Span", "RigidBody", "ReferenceRotor", "ReferenceModes", "solve_reference", "count_roots", "modal_masses", "mass_normalised_deflection_at"]
