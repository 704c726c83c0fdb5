"""Free-free natural frequencies and mode shapes of a :class:`ReferenceRotor`, exactly.

Root counting (Wittrick & Williams 1971): the number of natural frequencies
below ``omega`` is ``J(omega) = J0 + s{D(omega)}``, with ``s`` the number of
negative eigenvalues of the symmetric exact dynamic stiffness and ``J0`` the
members' own clamped-clamped frequencies below ``omega``. The members are cut
short enough that ``J0 = 0`` up to the top of the band (a proven lower bound,
:func:`~rotor_id.reference.dynamic_stiffness.clamped_lower_bound_rad_s`), so
``J = s{D}``. A free-free rotor's two rigid-body modes (at 0) are counted too:
elastic mode ``k`` (1-based) is root ``k + 2`` of ``J``.

Every sorted eigenvalue of ``D`` decreases strictly with ``omega`` (``dD/domega``
is negative definite for an exact dynamic stiffness) and has no pole in the
band, so eigenvalue number ``j`` (0-based, ascending) crosses zero exactly at
root ``j + 1`` of ``J``. Each root is first isolated by bisection on ``J`` and
then found by Brent's method on that one eigenvalue (on large systems, on the
determinant, which has no pole in the band and, in a bracket holding one
simple root, changes sign there only): it can be neither missed nor doubled,
and two equal roots (exactly crossing modes) are found as two. On large
systems the count comes from the signs of the pivots of one elimination along
the band (Sylvester's law of inertia), checked by a dense eigen-solve whenever
a pivot is too small to trust its sign.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
import scipy.linalg
import scipy.linalg.lapack
from scipy.optimize import brentq
from threadpoolctl import threadpool_limits

from ..errors import SolverError
from .description import POSITION_TOLERANCE_M, ReferenceRotor
from .discretise import Discretisation, Piece, discretise
from .dynamic_stiffness import member_transfer, scaling

__all__ = ["ReferenceModes", "solve_reference", "count_roots", "N_RIGID"]

N_RIGID = 2
#: Brackets narrower than this (relative) with two or more roots are a multiple root.
MULTIPLE_ROOT_RTOL = 1e-12
_MAX_DOUBLINGS = 60


#: Above this many DOFs, counts and roots come from one symmetric Gaussian elimination along
#: the band (half-bandwidth at most 7; O(n) work) instead of a dense eigen-solve (O(n^3)).
BANDED_MIN_DOF = 160
#: An elimination pivot smaller than this times the largest diagonal entry is not trusted for
#: its sign: that count is redone by a dense eigen-solve.
PIVOT_RTOL = 1e-10


def band_pivots(matrix: np.ndarray, half_bandwidth: int) -> np.ndarray:
    """Pivots of the symmetric Gaussian elimination (no interchanges) of a banded matrix, shape (n,).

    By Sylvester's law of inertia, the number of negative pivots is the number of negative
    eigenvalues, and their product is the determinant.
    """
    a = np.array(matrix, dtype=float)
    n, kd = a.shape[0], half_bandwidth
    piv = np.empty(n)
    for i in range(n):
        p = a[i, i]
        piv[i] = p
        j = min(n, i + kd + 1)
        if j > i + 1 and p != 0.0:
            r = a[i, i + 1:j]
            a[i + 1:j, i + 1:j] -= np.outer(r, r) / p
    return piv


def _pivots_trusted(disc: Discretisation, omega_rad_s: float) -> tuple[np.ndarray, bool]:
    d = disc.matrix(omega_rad_s)
    piv = band_pivots(d, disc.half_bandwidth)
    return piv, bool(np.min(np.abs(piv)) > PIVOT_RTOL * np.max(np.abs(np.diag(d))))


def count_roots(disc: Discretisation, omega_rad_s: float, *, banded: bool | None = None) -> int:
    """J(omega): natural frequencies (rigid modes included) strictly below ``omega_rad_s``."""
    if banded if banded is not None else disc.n_dof > BANDED_MIN_DOF:
        piv, trusted = _pivots_trusted(disc, omega_rad_s)
        if trusted:
            return int(np.count_nonzero(piv < 0.0))
    lam = scipy.linalg.eigvalsh(disc.matrix(omega_rad_s), check_finite=False)
    return int(np.count_nonzero(lam < 0.0))


def _eigenvalue(disc: Discretisation, omega_rad_s: float, index: int) -> float:
    """Eigenvalue number ``index`` (ascending, 0-based) of the scaled D."""
    return float(scipy.linalg.eigvalsh(disc.matrix(omega_rad_s), subset_by_index=[index, index], check_finite=False)[0])


def _slogdet(disc: Discretisation, omega_rad_s: float) -> tuple[float, float]:
    """(sign, log|det|) of the scaled D by banded LU with partial pivoting (LAPACK dgbtrf), O(n)."""
    d, kd = disc.matrix(omega_rad_s), disc.half_bandwidth
    n = d.shape[0]
    ab = np.zeros((3 * kd + 1, n))
    for k in range(-kd, kd + 1):  # entry (i, j) in row 2 kd + i - j of column j
        ab[2 * kd - k, max(k, 0):n + min(k, 0)] = np.diagonal(d, k)
    lu, ipiv, info = scipy.linalg.lapack.dgbtrf(ab, kd, kd)
    diag = lu[2 * kd]
    if info > 0 or np.any(diag == 0.0):
        return 0.0, -np.inf
    swaps = np.count_nonzero(ipiv != np.arange(n))
    return float(np.prod(np.sign(diag)) * (-1.0) ** swaps), float(np.sum(np.log(np.abs(diag))))


def _det_function(disc: Discretisation, lo: float, hi: float):
    """det D scaled by its size at the bracket's ends: continuous, no poles in the band, and with one
    simple root in ``[lo, hi]`` (isolated by the count) it changes sign there only."""
    c = 0.5 * (_slogdet(disc, lo)[1] + _slogdet(disc, hi)[1])

    def g(omega: float) -> float:
        sign, logdet = _slogdet(disc, omega)
        return sign * math.exp(min(max(logdet - c, -700.0), 700.0)) if sign else 0.0

    return g


def _first_guess_rad_s(rotor: ReferenceRotor, n_roots: int) -> float:
    """Free-free Euler-Bernoulli estimate of root ``n_roots`` for the rotor's mean shaft (a start only)."""
    length = rotor.length_m
    ei = max(s.shaft.bending_stiffness_n_m2 for s in rotor.spans)
    beta_l = (n_roots - N_RIGID + 0.5) * math.pi
    return beta_l**2 * math.sqrt(ei / (rotor.mass_kg / length)) / length**2


def _band(rotor: ReferenceRotor, n_roots: int, refine: int = 1) -> tuple[Discretisation, int]:
    omega = _first_guess_rad_s(rotor, n_roots)
    for _ in range(_MAX_DOUBLINGS):
        disc = discretise(rotor, omega, refine=refine)
        j = count_roots(disc, omega)
        if j >= n_roots:
            return disc, j
        omega *= 2.0
    raise SolverError(f"reference rotor {rotor.name!r}: fewer than {n_roots} roots below {omega:.3g} rad/s")


def _isolate(disc: Discretisation, n_roots: int, j_hi: int) -> list[tuple[float, float, int, int]]:
    """Brackets ``(lo, hi, J(lo), J(hi))`` holding each root up to ``n_roots``: one root each, or a multiple one."""
    out = []
    stack = [(0.0, disc.omega_max_rad_s, N_RIGID, j_hi)]
    while stack:
        lo, hi, jl, jh = stack.pop()
        if jh <= jl or jl >= n_roots:
            continue
        if jh - jl == 1 or hi - lo <= MULTIPLE_ROOT_RTOL * hi:
            out.append((lo, hi, jl, jh))
            continue
        mid = 0.5 * (lo + hi)
        jm = count_roots(disc, mid)
        stack += [(mid, hi, jm, jh), (lo, mid, jl, jm)]
    return sorted(out)


def _roots(disc: Discretisation, n_roots: int, j_hi: int) -> list[float]:
    roots: list[float] = []
    for lo, hi, jl, jh in _isolate(disc, n_roots, j_hi):
        for index in range(jl, min(jh, n_roots)):
            if hi - lo <= MULTIPLE_ROOT_RTOL * hi:
                roots.append(0.5 * (lo + hi))
                continue
            if disc.n_dof > BANDED_MIN_DOF and jh - jl == 1 and lo > 0.0:  # one simple root, D(lo) regular
                fn = _det_function(disc, lo, hi)
            else:
                fn = lambda w, i=index: _eigenvalue(disc, w, i)  # noqa: E731
            roots.append(brentq(fn, lo, hi, xtol=1e-14 * hi, rtol=1e-15, maxiter=200))
    return roots


@dataclass(frozen=True, eq=False)
class ReferenceModes:
    """Elastic free-free modes of a :class:`ReferenceRotor` from the exact solver.

    Attributes
    ----------
    rotor: the description solved.
    frequencies_hz: natural frequencies, ascending, shape (n_modes,), Hz.
    nodal_shapes: each mode's physical DOFs (w in m, psi in rad, per node: shaft
        then core), scaled so the largest shaft deflection at a node is +1 (the
        leftmost of equal extremes, to within 1e-6),
        shape (n_dof, n_modes).
    discretisation: the nodes and members used (for evaluating the shapes).
    """

    rotor: ReferenceRotor
    frequencies_hz: np.ndarray
    nodal_shapes: np.ndarray
    discretisation: Discretisation

    @property
    def n_modes(self) -> int:
        return int(self.frequencies_hz.size)

    def deflection_at(self, positions_m, beam: Literal["shaft", "core", "surface"] = "shaft") -> np.ndarray:
        """Deflection of each mode at axial positions, shape (n_positions, n_modes).

        ``"shaft"``: the shaft's; ``"core"``: the core's (inside the core region
        only; where the core is not a separate beam it moves with the shaft);
        ``"surface"``: the core's inside the core region, the shaft's elsewhere
        (where an accelerometer sits, formats.md section 3).
        """
        return self._field(positions_m, beam, component=0)

    def rotation_at(self, positions_m, beam: Literal["shaft", "core", "surface"] = "shaft") -> np.ndarray:
        """Section rotation psi of each mode at axial positions, shape (n_positions, n_modes), rad."""
        return self._field(positions_m, beam, component=1)

    def _field(self, positions_m, beam: str, component: int) -> np.ndarray:
        if beam not in ("shaft", "core", "surface"):
            raise ValueError(f"beam must be 'shaft', 'core' or 'surface', got {beam!r}")
        x = np.atleast_1d(np.asarray(positions_m, dtype=float))
        rotor = self.rotor
        tol = POSITION_TOLERANCE_M
        if np.any(x < rotor.x_start_m - tol) or np.any(x > rotor.x_end_m + tol):
            raise ValueError(f"positions must lie on the rotor, {rotor.x_start_m!r} to {rotor.x_end_m!r} m")
        region = rotor.core_region_m
        in_core = np.zeros(x.shape, bool) if region is None else (x >= region[0] - tol) & (x <= region[1] + tol)
        if beam == "core" and not np.all(in_core):
            raise ValueError(f"core deflection asked outside the core region {region!r} m")
        want_core = in_core if beam in ("core", "surface") else np.zeros(x.shape, bool)
        out = np.empty((x.size, self.n_modes))
        for k, (xk, core) in enumerate(zip(x, want_core)):
            piece = _piece_at(self.discretisation, xk, prefer_core=bool(core))
            y = _state(self, piece, xk)
            offset = 2 if (core and piece.span.core is not None) else 0
            out[k] = y[offset + component]
        return out


def _piece_at(disc: Discretisation, x_m: float, prefer_core: bool) -> Piece:
    tol = POSITION_TOLERANCE_M
    hits = [p for p in disc.pieces if p.x_start_m - tol <= x_m <= p.x_end_m + tol]
    if prefer_core:
        cored = [p for p in hits if p.span.core is not None]
        hits = cored or hits
    return hits[0]


def _state(modes: ReferenceModes, piece: Piece, x_m: float) -> np.ndarray:
    """Physical state (w_s, psi_s[, w_c, psi_c], Q_s, M_s[, Q_c, M_c]) of every mode at ``x_m``, shape (n_state, n_modes)."""
    lp = piece.member_length_m
    j = min(max(int((x_m - piece.x_start_m) // lp), 0), piece.n_members - 1)
    xi = (x_m - piece.x_start_m - j * lp) / lp
    return member_states(modes, piece, j, np.array([xi]))[0]


def member_states(modes: ReferenceModes, piece: Piece, member: int, xi: np.ndarray) -> np.ndarray:
    """Physical states of every mode along member ``member`` of ``piece``, shape (n_xi, n_state, n_modes).

    ``xi`` (shape (n_xi,)) are positions over the member's length (0 at its left
    node, 1 at its right). Exact: the member's end deflections and rotations
    (the nodal shape) fix its end forces, and its transfer matrix carries them
    to ``xi``. States as in :func:`_state`.
    """
    lp = piece.member_length_m
    s = scaling(piece.span, lp)
    n = s.size // 2
    dofs = piece.dofs[member]
    xi = np.asarray(xi, dtype=float)
    out = np.empty((xi.size, 2 * n, modes.n_modes))
    for m, f_hz in enumerate(modes.frequencies_hz):
        omega = 2.0 * math.pi * f_hz
        u = modes.nodal_shapes[dofs, m]
        z0, zl = u[:n] / s[:n], u[n:] / s[:n]
        e = member_transfer(piece.span, lp, omega)
        zf = np.linalg.solve(e[:n, n:], zl - e[:n, :n] @ z0)
        out[:, :, m] = s[None, :] * (member_transfer(piece.span, lp, omega, xi) @ np.concatenate([z0, zf]))
    return out


def _null_vector(disc: Discretisation, omega_rad_s: float, index: int) -> np.ndarray:
    """Eigenvector ``index`` of the scaled D at a root (its eigenvalue ~0), in physical DOFs.

    Scaled so that the leftmost shaft node whose |w| is within 1e-6 of the largest has w = +1
    (a symmetric rotor has equal extremes at both ends: the leftmost decides the sign).
    """
    _, vec = scipy.linalg.eigh(disc.matrix(omega_rad_s), subset_by_index=[index, index], check_finite=False)
    u = vec[:, 0] * disc.physical_factor()
    w = np.abs(u[disc.shaft_dofs[:, 0]])
    first = int(np.argmax(w >= (1.0 - 1e-6) * w.max()))
    return u / u[disc.shaft_dofs[first, 0]]


def solve_reference(rotor: ReferenceRotor, n_modes: int = 4, *, subdivision_factor: int = 1) -> ReferenceModes:
    """The first ``n_modes`` elastic free-free modes of ``rotor``, exact to round-off.

    >>> from rotor_id.reference import Beam, ReferenceRotor, Span
    >>> bar = Beam(bending_stiffness_n_m2=1.0, shear_stiffness_n=math.inf, mass_per_length_kg_m=1.0)
    >>> modes = solve_reference(ReferenceRotor("bar", (Span(0.0, 1.0, shaft=bar),)), n_modes=2)
    >>> (2 * math.pi * modes.frequencies_hz).round(6).tolist()    # (beta L)^2: 4.73004^2, 7.85320^2
    [22.373285, 61.672823]

    ``subdivision_factor`` multiplies every piece's member count (the result must
    not change but by round-off; a test checks it).
    """
    if not (isinstance(n_modes, int) and n_modes >= 1):
        raise ValueError(f"n_modes must be a positive integer, got {n_modes!r}")
    n_roots = n_modes + N_RIGID
    # One BLAS thread: the solve is thousands of 4x4 to 16x16 (or banded) operations, where threaded BLAS
    # only adds its threads' hand-over (measured on a loaded 2-core machine: scipy's expm of an 8x8
    # matrix 14 ms with the default threads, 0.06 ms with one; `rotor-id modes --method exact` 5.7 s
    # against 2.0 s). The limit costs about 1.5 ms per solve.
    with threadpool_limits(limits=1, user_api="blas"):
        disc, j_hi = _band(rotor, n_roots, subdivision_factor)
        roots = _roots(disc, n_roots, j_hi)
        if len(roots) != n_modes:
            raise SolverError(f"reference rotor {rotor.name!r}: found {len(roots)} elastic roots, expected {n_modes}")
        omegas = np.array(roots)
        shapes = np.column_stack([_null_vector(disc, w, N_RIGID + k) for k, w in enumerate(omegas)])
    return ReferenceModes(rotor=rotor, frequencies_hz=omegas / (2.0 * math.pi), nodal_shapes=shapes, discretisation=disc)
