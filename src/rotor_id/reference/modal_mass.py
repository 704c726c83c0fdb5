"""Modal masses of the exact reference modes, and their mass-normalised deflections.

The modal mass of a mode with continuous shape ``(w, psi)`` (each beam's
deflection in m and section rotation in rad, at the solver's scaling) is the
kinetic-energy integral

    m_r = sum over beams  int (rhoA w^2 + rhoI psi^2) dx
          + sum over rigid bodies  m (w + e psi)^2 + J psi^2        (kg)

with ``e`` a body's CG offset from its station and ``J`` its diametral inertia
about its CG (the body's mass matrix ``[[m, m e], [m e, m e^2 + J]]`` on its
station's ``(w, psi)``). The integral is taken member by member with
Gauss-Legendre quadrature of the exact field (:func:`~rotor_id.reference.solver.member_states`):
a member is short enough that its field has growth rate below 3 and at most
half a wave over it (the subdivision rule), so 12 points integrate the squared
field to round-off (measured: no change at 24 points beyond 1e-13, a test checks it).
The shaft and, where there is one, the core beam are integrated separately.
The elastic layer stores strain energy only, so it adds no mass.

``phi = w / sqrt(m_r)`` is then mass-normalised (``int phi M phi = 1``), in
1/sqrt(kg): what a modal superposition of receptances needs.

>>> import math
>>> from rotor_id.reference import Beam, ReferenceRotor, Span, solve_reference
>>> bar = ReferenceRotor("bar", (Span(0.0, 2.0, shaft=Beam(1.0e5, math.inf, 10.0)),))
>>> modes = solve_reference(bar, n_modes=2)
>>> (modal_masses(modes) / (10.0 * 2.0)).round(9).tolist()  # Euler-Bernoulli, |w(0)| = 1: M / 4
[0.25, 0.25]
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from .solver import ReferenceModes, member_states

__all__ = ["modal_masses", "mass_normalised_deflection_at", "QUADRATURE_POINTS"]

#: Gauss-Legendre points per member (see the module docstring).
QUADRATURE_POINTS = 12


def _beam_integrals(modes: ReferenceModes, points: int) -> np.ndarray:
    """int (rhoA w^2 + rhoI psi^2) dx over every beam, per mode, shape (n_modes,), kg."""
    nodes, weights = np.polynomial.legendre.leggauss(points)
    xi, wq = 0.5 * (nodes + 1.0), 0.5 * weights
    total = np.zeros(modes.n_modes)
    for piece in modes.discretisation.pieces:
        span, lp = piece.span, piece.member_length_m
        beams = [(0, span.shaft)] + ([(2, span.core)] if span.core is not None else [])
        for j in range(piece.n_members):
            y = member_states(modes, piece, j, xi)  # (n_xi, n_state, n_modes)
            for offset, beam in beams:
                w, psi = y[:, offset], y[:, offset + 1]
                density = beam.mass_per_length_kg_m * w**2 + beam.rotary_inertia_per_length_kg_m * psi**2
                total += lp * (wq @ density)
    return total


def _body_terms(modes: ReferenceModes) -> np.ndarray:
    """sum of m (w + e psi)^2 + J psi^2 over the rigid bodies, per mode, shape (n_modes,), kg."""
    total = np.zeros(modes.n_modes)
    for body, (iw, ip) in modes.discretisation.body_dofs:
        w, psi = modes.nodal_shapes[iw], modes.nodal_shapes[ip]
        total += body.mass_kg * (w + body.offset_m * psi) ** 2 + body.diametral_inertia_kg_m2 * psi**2
    return total


def modal_masses(modes: ReferenceModes, *, quadrature_points: int = QUADRATURE_POINTS) -> np.ndarray:
    """Modal mass of each mode at the shapes' own scaling (largest nodal shaft deflection +1), shape (n_modes,), kg."""
    if not (isinstance(quadrature_points, int) and quadrature_points >= 2):
        raise ValueError(f"quadrature_points must be an integer of at least 2, got {quadrature_points!r}")
    return _beam_integrals(modes, quadrature_points) + _body_terms(modes)


def mass_normalised_deflection_at(modes: ReferenceModes, positions_m,
                                  beam: Literal["shaft", "core", "surface"] = "surface") -> np.ndarray:
    """Mass-normalised deflection ``w / sqrt(m_r)`` at axial positions, shape (n_positions, n_modes), 1/sqrt(kg).

    ``beam`` as in :meth:`ReferenceModes.deflection_at`; the default ``"surface"``
    is what an accelerometer reads (the core's within the core span, formats.md section 3).
    """
    return modes.deflection_at(positions_m, beam) / np.sqrt(modal_masses(modes))[None, :]
