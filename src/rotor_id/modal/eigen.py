"""Free-free modal analysis: ``K phi = lambda M phi``, rigid-body modes removed.

Rigid-body modes are found by their shapes, not by a count: an eigenvector
whose mass-weighted projection on the rigid motions (translation and
rotation of the whole rotor) exceeds one half is rigid. The solve then checks
that exactly the two planar rigid-body modes were found and that they are
separated from the first elastic mode by a clear gap.

>>> from rotor_id.geometry import Material, Rotor, ShaftSegment
>>> from rotor_id.models import build_model
>>> rotor = Rotor("bar", Material(2.1e11, 0.3, 7800.0), (ShaftSegment(1.0, 0.05),))
>>> modes = solve_modes(build_model(rotor, "shaft"), n_modes=2)
>>> modes.frequencies_hz.round(1).tolist()
[229.5, 625.2]
"""

from __future__ import annotations

import contextlib
import threading
from dataclasses import dataclass
from typing import Any, Iterator

import numpy as np
import scipy.linalg
import scipy.sparse.linalg
from threadpoolctl import ThreadpoolController

from ..errors import SolverError
from ..models.base import FEModel
from .shift_invert import SEED, lowest_eigenpairs
from .stations import station_matrix

__all__ = [
    "ModalResult",
    "solve_modes",
    "solve_eigenproblem",
    "solve_eigenproblem_sparse",
    "modes_from_pairs",
    "single_blas_thread",
    "elastic_result",
    "RIGID_PROJECTION_THRESHOLD",
    "RIGID_GAP_RATIO",
    "DENSE_MAX_DOF",
    "EIGEN_SOLVERS",
    "SIGN_TIE_RTOL",
]

#: A mode whose mass-weighted fraction in the rigid-body subspace exceeds this is rigid.
RIGID_PROJECTION_THRESHOLD = 0.5
#: The rigid modes' |lambda| must lie below this fraction of the first elastic lambda.
RIGID_GAP_RATIO = 1e-3
N_RIGID_PLANAR = 2
#: Below this many DOFs the dense solve runs on one BLAS thread: threading a
#: small factorisation costs more than it gains, and oversubscribes shared cores.
SINGLE_THREAD_MAX_DOF = 2000
_THREADPOOLS = ThreadpoolController()
#: Up to this many DOFs the dense LAPACK solve is used; above, the banded shift-invert
#: block Krylov solve (:mod:`rotor_id.modal.shift_invert`; ARPACK if it does not converge).
#: Measured on the bundled rotors (10 and 12 pairs, one thread, under a load of 5 to 9 on
#: 2 cores, so the times are high; benchmarks/bench_kernels.py): at 108 DOFs dense 2.0-2.5
#: ms, banded 3.5-4.3 ms; at 148 DOFs about equal; at 208-228 DOFs banded 1.1-1.8x faster
#: (dense 5.9-8.2 ms, banded 4.0-7.5 ms); at 404-428 DOFs dense 28-31 ms, banded 6-9 ms
#: and ARPACK 1.2-1.4x slower than banded. Every default mesh (at most 144 DOFs) stays dense.
DENSE_MAX_DOF = 180
#: The eigen-solvers :func:`solve_modes` takes (``solver=``).
EIGEN_SOLVERS = ("auto", "dense", "sparse")
#: Shaft deflections within this (relative) of a mode's largest count as equally large
#: when the sign is fixed: solvers differ by rounding (~1e-12) between the equal peaks
#: of a symmetric rotor's antisymmetric mode, so "the largest" alone would pick either.
SIGN_TIE_RTOL = 1e-6
#: The sparse solve shifts to -SHIFT_FRACTION x a Rayleigh-quotient estimate of the
#: first elastic eigenvalue: far enough from zero that K - sigma M is well
#: conditioned (a shift of -1 rad^2/s^2 loses 4e-7 relative accuracy), close
#: enough that the lowest modes converge first.
SHIFT_FRACTION = 0.05


@dataclass(frozen=True, eq=False)
class ModalResult:
    """Elastic free-free modes of a model at given parameter values.

    Attributes
    ----------
    model: the :class:`FEModel` solved.
    parameter_values: the parameters used, shape (n_parameters,).
    eigenvalues: lambda = omega^2 of the elastic modes, ascending, shape (n_modes,), rad^2/s^2.
    frequencies_hz: natural frequencies, shape (n_modes,), Hz.
    shapes: mass-normalised eigenvectors (phi^T M phi = 1), shape (n_dof, n_modes);
        sign fixed so the largest shaft deflection is positive (of several equal within
        :data:`SIGN_TIE_RTOL`, e.g. both ends of an antisymmetric mode of a symmetric rotor,
        the leftmost), the same whichever solver ran.
    rigid_eigenvalues: the two rigid-body eigenvalues found (numerically ~0), rad^2/s^2.
    """

    model: FEModel
    parameter_values: np.ndarray
    eigenvalues: np.ndarray
    frequencies_hz: np.ndarray
    shapes: np.ndarray
    rigid_eigenvalues: np.ndarray

    @property
    def n_modes(self) -> int:
        return int(self.eigenvalues.size)

    def deflection_at(self, positions_m: Any) -> np.ndarray:
        """Shaft deflection of each mode at axial positions, shape (n_positions, n_modes).

        Interpolated with each shaft element's own (Timoshenko) shape functions.
        """
        return station_matrix(self.model, positions_m, self.parameter_values, surface="shaft") @ self.shapes

    def surface_deflection_at(self, positions_m: Any) -> np.ndarray:
        """Deflection where an accelerometer measures it, shape (n_positions, n_modes).

        The core's within its axial span (faces included), the shaft's elsewhere
        (formats.md section 3; :mod:`rotor_id.modal.stations`).
        """
        return station_matrix(self.model, positions_m, self.parameter_values) @ self.shapes


_BLAS_STATE = threading.local()


@contextlib.contextmanager
def single_blas_thread(n_dof: int) -> Iterator[None]:
    """Within the block, BLAS runs on one thread when the matrices have at most
    :data:`SINGLE_THREAD_MAX_DOF` rows (``n_dof``); re-entrant: a nested block costs nothing.

    For loops of small solves (a fit's): limiting the thread pool costs about 15 us each time,
    so a fit enters it once around all its solves instead of once per solve.
    """
    depth = getattr(_BLAS_STATE, "depth", 0)  # blocks open inside a limit, in this thread
    if not depth and n_dof > SINGLE_THREAD_MAX_DOF:
        yield
        return
    _BLAS_STATE.depth = depth + 1
    try:
        if depth:
            yield
        else:
            with _THREADPOOLS.limit(limits=1, user_api="blas"):
                yield
    finally:
        _BLAS_STATE.depth = depth


def solve_eigenproblem(k: np.ndarray, m: np.ndarray, n_lowest: int) -> tuple[np.ndarray, np.ndarray]:
    """The ``n_lowest`` eigenpairs of the symmetric-definite pencil (K, M), dense LAPACK."""
    n = k.shape[0]
    hi = min(n_lowest, n) - 1
    try:
        with single_blas_thread(n):
            lam, vec = scipy.linalg.eigh(k, m, subset_by_index=[0, hi], driver="gvx")
    except (np.linalg.LinAlgError, ValueError) as err:
        raise SolverError(f"generalised eigenproblem failed: {err} (is the mass matrix positive definite?)") from err
    return lam, vec


def _first_eigenvalue_estimate(k, m, x_m: np.ndarray, n_dof: int) -> float:
    """An upper-bound estimate of the first elastic eigenvalue: the Rayleigh quotient of a bow shape."""
    v = np.zeros(n_dof)
    xc = (x_m - x_m.mean()) / max(np.ptp(x_m), 1e-300)
    v[0::2] = xc**2 - np.mean(xc**2)
    v[1::2] = 2.0 * xc / max(np.ptp(x_m), 1e-300)
    return float(v @ (k @ v)) / float(v @ (m @ v))


def solve_eigenproblem_sparse(k, m, n_lowest: int, shift: float) -> tuple[np.ndarray, np.ndarray]:
    """The ``n_lowest`` eigenpairs nearest ``shift`` (below the spectrum) by shift-invert Krylov.

    The banded block Krylov solve of :func:`rotor_id.modal.shift_invert.lowest_eigenpairs`
    (every pair's residual checked); ARPACK's shift-invert Lanczos when that one does not converge,
    from a seeded start vector: ARPACK's own random start changes from one call to the next (the
    same pencil's eigenvalues differed by 1e-10 relative between two calls), so the result is a
    function of (K, M) alone either way.
    """
    found = lowest_eigenpairs(k, m, n_lowest, shift)
    if found is not None:
        return found
    start = np.random.default_rng(SEED).uniform(-1.0, 1.0, k.shape[0])  # as ARPACK's own: uniform on [-1, 1]
    try:
        lam, vec = scipy.sparse.linalg.eigsh(k.tocsc(), k=n_lowest, M=m.tocsc(), sigma=shift, which="LM", v0=start)
    except (RuntimeError, ValueError, scipy.sparse.linalg.ArpackError) as err:
        raise SolverError(f"sparse eigen-solve failed: {err}") from err
    order = np.argsort(lam)
    return lam[order], vec[:, order]


def _rigid_fraction(vec: np.ndarray, m: np.ndarray, rigid: np.ndarray) -> np.ndarray:
    """Mass-weighted fraction of each column of ``vec`` lying in span(rigid), shape (n_vec,)."""
    mr = m @ rigid
    gram = rigid.T @ mr
    coeff = np.linalg.solve(gram, mr.T @ vec)
    proj_norm = np.einsum("ij,ij->j", coeff, gram @ coeff)
    total = np.einsum("ij,ij->j", vec, m @ vec)
    return proj_norm / total


def solve_modes(model: FEModel, values: Any = None, n_modes: int = 4, *, solver: str = "auto") -> ModalResult:
    """The ``n_modes`` lowest elastic free-free modes at parameter ``values`` (default: the defaults).

    ``solver`` (one of :data:`EIGEN_SOLVERS`): ``"dense"`` LAPACK on the full matrices, ``"sparse"`` the banded
    shift-invert block Krylov solve (ARPACK where it does not converge), ``"auto"`` dense up to
    :data:`DENSE_MAX_DOF` DOFs and sparse above. They agree to rounding (tests/test_modal_shift_invert.py).
    """
    if n_modes < 1:
        raise ValueError(f"n_modes must be at least 1, got {n_modes!r}")
    if solver not in EIGEN_SOLVERS:
        raise ValueError(f"solver must be one of {', '.join(EIGEN_SOLVERS)}, got {solver!r}")
    p = model.check_values(values)
    n_want = n_modes + N_RIGID_PLANAR + 2  # a margin in case a rigid mode sorts above an elastic one
    if n_want > model.n_dof:
        raise SolverError(f"model has {model.n_dof} DOFs: too few for {n_modes} elastic modes; refine the mesh")
    if solver == "dense" or (solver == "auto" and model.n_dof <= DENSE_MAX_DOF):
        k, m = model.matrices(p)
        lam, vec = solve_eigenproblem(k, m, n_want)
    else:
        k, m = model.sparse_matrices(p)
        estimate = _first_eigenvalue_estimate(k, m, model.node_x_m, model.n_dof)
        lam, vec = solve_eigenproblem_sparse(k, m, n_want, -SHIFT_FRACTION * estimate)
    return modes_from_pairs(model, p, k, m, lam, vec, n_modes)


def modes_from_pairs(model: FEModel, p: np.ndarray, k, m, lam: np.ndarray, vec: np.ndarray, n_modes: int) -> ModalResult:
    """The :class:`ModalResult` of eigenpairs ``lam`` (n_pairs,), ``vec`` (n_dof, n_pairs) of (K, M) at ``p``:
    the rigid-body pairs told apart by shape and checked, the ``n_modes`` lowest elastic ones
    M-normalised with their signs fixed (:data:`SIGN_TIE_RTOL`)."""
    rigid_mask = _rigid_fraction(vec, m, model.rigid_body_modes()) > RIGID_PROJECTION_THRESHOLD
    if int(rigid_mask.sum()) != N_RIGID_PLANAR:
        raise SolverError(
            f"found {int(rigid_mask.sum())} rigid-body modes by shape, expected {N_RIGID_PLANAR} "
            f"(eigenvalues {lam[:4]}): the model is not a single free-free body"
        )
    lam_rigid, lam_el, vec_el = lam[rigid_mask], lam[~rigid_mask], vec[:, ~rigid_mask]
    if lam_el.size < n_modes:
        raise SolverError(f"only {lam_el.size} elastic modes available, {n_modes} asked")
    return elastic_result(model, p, m, lam_rigid, lam_el[:n_modes], vec_el[:, :n_modes])


def elastic_result(model: FEModel, p: np.ndarray, m, lam_rigid: np.ndarray, lam_el: np.ndarray,
                   vec_el: np.ndarray) -> ModalResult:
    """The :class:`ModalResult` of the elastic pairs ``lam_el`` (n_modes,), ``vec_el`` (n_dof, n_modes),
    ascending, with the rigid-body eigenvalues ``lam_rigid`` (2,): the gap checked, the shapes
    M-normalised, their signs fixed."""
    lowest = float(lam_el[0])
    if max(abs(float(v)) for v in lam_rigid) > RIGID_GAP_RATIO * lowest:
        raise SolverError(
            f"rigid-body eigenvalues {lam_rigid} are not separated from the first elastic one {lowest:.6g}: "
            "the model has a near-mechanism (e.g. a link stiffness close to zero)"
        )
    if lowest <= 0:  # ascending: the lowest decides
        raise SolverError(f"non-positive elastic eigenvalue {lowest:.6g}")
    # mass-normalise (eigh already does, but be explicit) and fix signs deterministically
    vec_el = vec_el / np.sqrt(np.einsum("ij,ij->j", vec_el, m @ vec_el))
    w = vec_el[model.shaft_dofs()]
    size = np.abs(w)
    peak = size >= (1.0 - SIGN_TIE_RTOL) * size.max(axis=0)
    signs = np.sign(w[np.argmax(peak, axis=0), np.arange(w.shape[1])])  # argmax: the first (leftmost) peak
    vec_el = vec_el * np.where(signs == 0, 1.0, signs)
    return ModalResult(
        model=model,
        parameter_values=p,
        eigenvalues=lam_el,
        frequencies_hz=np.sqrt(lam_el) / (2.0 * np.pi),
        shapes=vec_el,
        rigid_eigenvalues=lam_rigid,
    )
