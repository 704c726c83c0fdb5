"""Exact dynamic stiffness of a uniform span, from its first-order state-space form.

States of one beam: deflection ``w`` (m), section rotation ``psi`` (rad), shear
force ``Q = kGA (w' - psi)`` (N) and bending moment ``M = EI psi'`` (N m). With
time dependence ``exp(i omega t)`` the Timoshenko equations are::

    w'   = psi + Q / kGA            Q' = -omega^2 rhoA w   + layer force
    psi' = M / EI                   M' = -Q - omega^2 rhoI psi + layer moment

A span with a core beam stacks both beams, ``u = (w_s, psi_s, w_c, psi_c)`` and
``f = (Q_s, M_s, Q_c, M_c)``; the layer of stiffness ``k`` (N/m^2) adds
``k (w_s - w_c)`` to ``Q_s'`` and ``k (w_c - w_s)`` to ``Q_c'`` (``k_r`` likewise
on the moments). In Hamiltonian form ``y' = [[B, C], [K, -B^T]] y``.

The transfer matrix of a member of length ``L`` is ``T = expm(A L)``. Its end
loads are ``P = (-f(0), f(L))`` (virtual work ``[Q dw + M dpsi]_0^L``), so with
``T`` split into 2x2 blocks the member's dynamic stiffness is::

    D = [[T12^-1 T11,             -T12^-1    ],
         [T21 - T22 T12^-1 T11,    T22 T12^-1]]

exact for every ``omega``, singular only at the member's clamped-clamped
natural frequencies. Everything is computed in dimensionless variables
(lengths over ``L``, forces over ``EI/L^2``), which keeps ``expm`` and the
inversion well scaled. The member is short enough (see :func:`subdivisions`)
that ``T`` stays well conditioned and that it has no clamped-clamped natural
frequency below the highest frequency searched (so the Wittrick-Williams
count needs no member term ``J0``).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from .description import Beam, Span

__all__ = [
    "state_matrix",
    "scaling",
    "member_transfer",
    "member_dynamic_stiffness",
    "clamped_lower_bound_rad_s",
    "subdivisions",
    "CONDITIONING_LIMIT",
]

#: A member's length times the largest |real part| of an eigenvalue of its state matrix
#: stays below this, so no growing exponential in its transfer matrix exceeds e^3 (about 20);
#: oscillating ones (imaginary eigenvalues) do not harm the conditioning.
CONDITIONING_LIMIT = 3.0


def _beams(span: Span) -> tuple[Beam, ...]:
    return (span.shaft,) if span.core is None else (span.shaft, span.core)


def state_matrix(span: Span, omega_rad_s: float) -> np.ndarray:
    """``A`` of ``y' = A y`` in physical units, shape (4, 4) or (8, 8); states (u, f) as above."""
    beams = _beams(span)
    nb = len(beams)
    n = 2 * nb
    w2 = omega_rad_s * omega_rad_s
    b = np.zeros((n, n))
    c = np.zeros((n, n))
    k = np.zeros((n, n))
    for i, beam in enumerate(beams):
        b[2 * i, 2 * i + 1] = 1.0
        c[2 * i, 2 * i] = beam.shear_flexibility_per_n
        c[2 * i + 1, 2 * i + 1] = 1.0 / beam.bending_stiffness_n_m2
        k[2 * i, 2 * i] = -w2 * beam.mass_per_length_kg_m
        k[2 * i + 1, 2 * i + 1] = -w2 * beam.rotary_inertia_per_length_kg_m
    if nb == 2:
        for j, stiff in ((0, span.layer_n_m2), (1, span.layer_rot_n)):
            k[j, j] += stiff
            k[2 + j, 2 + j] += stiff
            k[j, 2 + j] -= stiff
            k[2 + j, j] -= stiff
    a = np.empty((2 * n, 2 * n))  # [[B, C], [K, -B^T]], filled in place (np.block costs more than the rest here)
    a[:n, :n], a[:n, n:], a[n:, :n], a[n:, n:] = b, c, k, -b.T
    return a


def scaling(span: Span, length_m: float) -> np.ndarray:
    """Diagonal ``S`` with ``y = S z``: w = L z, psi = z, Q = EI/L^2 z, M = EI/L z (EI of the shaft)."""
    nb = len(_beams(span))
    ei = span.shaft.bending_stiffness_n_m2
    u = [length_m, 1.0] * nb
    f = [ei / length_m**2, ei / length_m] * nb
    return np.array(u + f)


def member_transfer(span: Span, length_m: float, omega_rad_s: float, xi: np.ndarray | float = 1.0) -> np.ndarray:
    """Dimensionless transfer matrices ``expm(A_z xi)`` of a member of length ``length_m``.

    ``A_z = S^-1 A S L``; ``xi`` (a float or an array of positions over ``L``) gives
    shape (n, n) or (len(xi), n, n). Physical ``T = S expm(A_z xi) S^-1``.
    """
    s = scaling(span, length_m)
    a_z = (state_matrix(span, omega_rad_s) * s[None, :] / s[:, None]) * length_m
    xi_arr = np.asarray(xi, dtype=float)
    return scipy.linalg.expm(a_z * xi_arr[..., None, None])


def member_dynamic_stiffness(span: Span, length_m: float, omega_rad_s: float) -> np.ndarray:
    """Dimensionless dynamic stiffness ``D_z`` on (u_z(0), u_z(L)), symmetric, shape (4, 4) or (8, 8).

    Physical ``D = (EI/L^3) H D_z H`` with ``H = diag(1, L)`` per beam (w, psi):
    a congruence, so both have the same inertia.
    """
    t = member_transfer(span, length_m, omega_rad_s)
    n = t.shape[0] // 2
    t11, t12, t21, t22 = t[:n, :n], t[:n, n:], t[n:, :n], t[n:, n:]
    inv12 = np.linalg.inv(t12)
    a = inv12 @ t11
    d = np.empty_like(t)
    d[:n, :n], d[:n, n:], d[n:, :n], d[n:, n:] = a, -inv12, t21 - t22 @ a, t22 @ inv12
    return 0.5 * (d + d.T)


def clamped_lower_bound_rad_s(beam: Beam, length_m: float) -> float:
    """A proven lower bound on the first clamped-clamped natural frequency of a uniform Timoshenko beam, rad/s.

    With ``w(0) = w(L) = psi(0) = psi(L) = 0`` and ``c = L / pi``, Wirtinger's
    inequality gives ``int psi^2 <= c^2 int psi'^2`` and ``int w^2 <= c^2 int w'^2``;
    writing ``w' = gamma + psi`` (gamma the shear strain) and Cauchy-Schwarz,
    ``int w^2 <= c^2 (kGA g + EI a) (1/kGA + c^2/EI)`` with ``a = int psi'^2``,
    ``g = int gamma^2``. So the kinetic-energy integral ``T <= U (rhoA c^4/EI +
    rhoA c^2/kGA + rhoI c^2/EI)`` for the strain-energy integral ``U``, and the
    Rayleigh quotient ``U / T`` is at least the inverse of that bracket. (For
    Euler-Bernoulli this is the pinned-pinned value pi^4 EI/(rhoA L^4), about a
    fifth of the clamped one.) An elastic layer only adds strain energy, so the
    least of the two beams' bounds bounds a coupled member too.
    """
    c2 = (length_m / math.pi) ** 2
    ei, ra, ri = beam.bending_stiffness_n_m2, beam.mass_per_length_kg_m, beam.rotary_inertia_per_length_kg_m
    return 1.0 / math.sqrt(ra * c2 * c2 / ei + ra * c2 * beam.shear_flexibility_per_n + ri * c2 / ei)


def _wirtinger_max_length_m(beam: Beam, omega_rad_s: float) -> float:
    """Longest L whose :func:`clamped_lower_bound_rad_s` still exceeds ``omega_rad_s`` (a quadratic in c^2)."""
    a = beam.mass_per_length_kg_m / beam.bending_stiffness_n_m2
    b = beam.mass_per_length_kg_m * beam.shear_flexibility_per_n + beam.rotary_inertia_per_length_kg_m / beam.bending_stiffness_n_m2
    rhs = 1.0 / (omega_rad_s * omega_rad_s)
    c2 = 2.0 * rhs / (b + math.sqrt(b * b + 4.0 * a * rhs))  # positive root of a y^2 + b y = rhs, cancellation-free
    return math.pi * math.sqrt(c2)


def subdivisions(span: Span, length_m: float, omega_max_rad_s: float) -> int:
    """Number of equal members for a piece of ``span`` of length ``length_m``, valid up to ``omega_max_rad_s``.

    Rule (tested): every member's proven clamped-clamped lower bound exceeds
    ``omega_max_rad_s`` (so ``J0 = 0`` in the Wittrick-Williams count for all
    omega up to it), and its length times the spectral radius of the state
    matrix's growth rate (largest |Re eig|) at 0 and at ``omega_max_rad_s`` is at
    most :data:`CONDITIONING_LIMIT`.
    """
    n = 1
    for beam in _beams(span):
        n = max(n, math.floor(length_m / _wirtinger_max_length_m(beam, omega_max_rad_s)) + 1)
    rho = max(np.abs(np.linalg.eigvals(state_matrix(span, w)).real).max() for w in (0.0, omega_max_rad_s))
    n = max(n, math.ceil(rho * length_m / CONDITIONING_LIMIT))
    while any(clamped_lower_bound_rad_s(b, length_m / n) <= omega_max_rad_s for b in _beams(span)):
        n += 1  # guards the floor above against round-off at the boundary
    return n
