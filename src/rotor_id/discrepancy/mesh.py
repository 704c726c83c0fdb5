"""The diagnosis's mesh: finer than the default, and one model with the error budget's refined mesh
where the two are the same mesh.

The diagnosis meshes :data:`MESH_REFINEMENT` times finer than the default (element length
``min(L / 100, L_core / 24)``); the error budget's discretisation part builds the base model on a
mesh twice as fine as the default one's largest element (:func:`rotor_id.budget.discretisation.refined`).
On a rotor whose default mesh has its largest element at ``L / 50`` (225IIP, 400IIP) the two are
the same length computed two ways, different in the last digit (225IIP: 0.008007863858267078 and
0.0080078638582671 m), so they were two cache entries and two builds of the same model; the
diagnosis now takes the budget's float there (:func:`diagnosis_options`, ``refined_m``).
"""

from __future__ import annotations

from dataclasses import replace

from ..fe.mesh import DEFAULT_ELEMENTS_ALONG_SHAFT, DEFAULT_MIN_CORE_ELEMENTS
from ..geometry import Rotor
from ..models.base import ModelOptions

__all__ = ["MESH_REFINEMENT", "SAME_LENGTH_RTOL", "diagnosis_options"]

#: Unless told otherwise, a diagnosis meshes this many times finer than the default, so that the
#: model's own discretisation error (h^2, about 0.1 % at the default) stays well below
#: the measurement noise the test compares the residuals with.
MESH_REFINEMENT = 2
#: Two element lengths this close (relative) give one mesh: every gap's and ring's element count is a
#: ceiling with a 1e-9 margin (:func:`rotor_id.fe.mesh.axial_mesh`, :mod:`rotor_id.models.rings`).
SAME_LENGTH_RTOL = 1e-12


def diagnosis_options(rotor: Rotor, options: ModelOptions | None, *, refined_m: float | None = None) -> ModelOptions:
    """The options with the diagnosis's mesh (:data:`MESH_REFINEMENT` finer) unless an element length is given.

    ``refined_m``: the element length (m) of a model already built on a refined mesh (the error
    budget's); where the diagnosis's length equals it to rounding (:data:`SAME_LENGTH_RTOL`) that very
    float is taken, so that both are one model, built once (module docstring).
    """
    opts = options or ModelOptions()
    if opts.element_length_m is None:
        h = rotor.shaft_length_m / (MESH_REFINEMENT * DEFAULT_ELEMENTS_ALONG_SHAFT)
        if rotor.core is not None:
            h = min(h, rotor.core.length_m / (MESH_REFINEMENT * DEFAULT_MIN_CORE_ELEMENTS))
        if refined_m is not None and abs(refined_m - h) <= SAME_LENGTH_RTOL * h:
            h = float(refined_m)
        opts = replace(opts, element_length_m=h)
    return opts
