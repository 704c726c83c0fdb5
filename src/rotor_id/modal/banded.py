"""A model's sparse K and M as LAPACK band matrices after a reverse Cuthill-McKee permutation.

The FE matrices of a beam model are banded in node order, except that the
branched model's core nodes couple to shaft nodes far away in the numbering.
Renumbering the DOFs by reverse Cuthill-McKee (RCM) of the union pattern of
K and M brings every model to a narrow band (7 at 208 DOFs for the branched
225IIP), so ``K - sigma M`` factorises in O(n b^2) by LAPACK's banded
Cholesky (``dpbtrf``) or LU (``dgbtrf``), instead of O(n^3) dense.

The permutation depends on the sparsity pattern only, so it is computed once
per pattern and cached (keyed by the patterns' index arrays). Vectors are
moved between the two numberings by ``x_band = x[perm]`` and
``x[perm] = x_band``.

>>> import scipy.sparse as sp
>>> a = sp.csc_matrix(np.array([[2.0, 0, 1], [0, 3, 0], [1, 0, 4]]))
>>> s = band_structure(a)
>>> s.bandwidth
1
>>> renumbered = a.toarray()[np.ix_(s.perm, s.perm)]  # entry (q, r) is a[perm[q], perm[r]]
>>> bool(np.all(np.triu(renumbered, 2) == 0)), bool(np.all(s.perm[s.inverse] == np.arange(3)))
(True, True)
>>> s.perm.tolist()  # DOFs 2 and 0 now adjacent
[2, 0, 1]
>>> upper_band(a, s).tolist()  # superdiagonal over diagonal, by banded column
[[0.0, 1.0, 0.0], [4.0, 2.0, 3.0]]
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg.lapack as lapack
import scipy.sparse as sp
from scipy.sparse.csgraph import reverse_cuthill_mckee

__all__ = ["BandStructure", "band_structure", "upper_band", "general_band", "inverse_steps"]

#: Patterns kept in the cache (a fit or a diagnosis uses a few models at a time).
_CACHE_SIZE = 64
_CACHE: dict[bytes, "BandStructure"] = {}


@dataclass(frozen=True, eq=False)
class BandStructure:
    """The RCM renumbering of a pattern and its half-bandwidth.

    Attributes
    ----------
    perm: ``perm[q]`` is the original DOF at banded position ``q``, shape (n,).
    inverse: ``inverse[i]`` is the banded position of original DOF ``i``, shape (n,).
    bandwidth: the half-bandwidth ``b`` (``|q_row - q_col| <= b`` for every entry).
    """

    perm: np.ndarray
    inverse: np.ndarray
    bandwidth: int
    _positions: dict = field(default_factory=dict, repr=False)

    @property
    def n(self) -> int:
        return int(self.perm.size)

    def positions(self, a: sp.csc_matrix) -> tuple[np.ndarray, np.ndarray]:
        """Banded (row, column) of the stored entries of canonical CSC ``a``, in ``a.data`` order (cached per pattern)."""
        key = _key((a,))
        found = self._positions.get(key)
        if found is None:
            cols = np.repeat(np.arange(a.shape[1]), np.diff(a.indptr))
            found = (self.inverse[a.indices], self.inverse[cols])
            self._positions[key] = found
        return found


def _key(matrices: tuple[sp.csc_matrix, ...]) -> bytes:
    parts = [repr(matrices[0].shape).encode()]
    for a in matrices:
        parts += [a.indptr.dtype.str.encode(), a.indptr.tobytes(), a.indices.dtype.str.encode(), a.indices.tobytes()]
    return b"|".join(parts)


def _canonical(a) -> sp.csc_matrix:
    """``a`` as CSC with each entry stored once (the input is not modified)."""
    a = a if isinstance(a, sp.csc_matrix) else sp.csc_matrix(a)
    if not a.has_canonical_format:
        a = a.copy()
        a.sum_duplicates()
    return a


def band_structure(*matrices: sp.csc_matrix) -> BandStructure:
    """The RCM renumbering of the union pattern of square CSC ``matrices`` (cached per pattern)."""
    mats = tuple(_canonical(a) for a in matrices)
    key = _key(mats)
    found = _CACHE.get(key)
    if found is not None:
        return found
    union = sum((abs(a) for a in mats[1:]), abs(mats[0])).tocsr()
    perm = np.asarray(reverse_cuthill_mckee(union, symmetric_mode=True), dtype=np.int64)
    inverse = np.empty_like(perm)
    inverse[perm] = np.arange(perm.size)
    structure = BandStructure(perm=perm, inverse=inverse, bandwidth=0)
    rows, cols = zip(*(structure.positions(a) for a in mats))
    bandwidth = int(max(np.abs(r - c).max(initial=0) for r, c in zip(rows, cols)))
    object.__setattr__(structure, "bandwidth", bandwidth)
    if len(_CACHE) >= _CACHE_SIZE:
        _CACHE.pop(next(iter(_CACHE)))
    _CACHE[key] = structure
    return structure


def upper_band(a: sp.csc_matrix, structure: BandStructure) -> np.ndarray:
    """The upper triangle of the renumbered symmetric ``a`` in LAPACK ``dpbtrf`` storage, (b + 1, n).

    Entry (q, r), q <= r, of the renumbered matrix sits at row ``b + q - r`` of column ``r``.
    """
    a = _canonical(a)
    b = structure.bandwidth
    q, r = structure.positions(a)
    upper = q <= r
    out = np.zeros((b + 1, structure.n), order="F")
    out[b + q[upper] - r[upper], r[upper]] = a.data[upper]
    return out


def general_band(a: sp.csc_matrix, structure: BandStructure) -> np.ndarray:
    """The renumbered ``a`` in LAPACK ``dgbtrf`` storage with kl = ku = b, shape (3 b + 1, n).

    Entry (q, r) sits at row ``2 b + q - r`` of column ``r`` (the top b rows are LU's fill-in space).
    """
    a = _canonical(a)
    b = structure.bandwidth
    q, r = structure.positions(a)
    out = np.zeros((3 * b + 1, structure.n), order="F")
    out[2 * b + q - r, r] = a.data
    return out


def inverse_steps(structure: BandStructure, k_band: np.ndarray, m_band: np.ndarray, x: np.ndarray, mx: np.ndarray,
                  theta: np.ndarray, todo: np.ndarray) -> np.ndarray | None:
    """One inverse-iteration step per column ``i`` in ``todo``: ``x_i <- (K - theta_i M)^-1 (M x)_i``.

    ``k_band``, ``m_band``: K and M renumbered in ``dgbtrf`` storage (:func:`general_band`), (3 b + 1, n);
    ``x``, ``mx`` (= M x): (n, p) in the original numbering; ``theta`` (p,). One banded LU (``dgbtrf``) per
    shift. Returns the new ``x`` (the other columns as they were), or ``None`` if a ``K - theta_i M`` is
    singular or a step not finite.
    """
    b, perm = structure.bandwidth, structure.perm
    rhs = mx[perm]  # in the band numbering, every column at once
    step = x[perm]
    for i in todo:
        lu, ipiv, info = lapack.dgbtrf(k_band - theta[i] * m_band, b, b, overwrite_ab=1)
        if info != 0:
            return None
        sol, info = lapack.dgbtrs(lu, b, b, rhs[:, i], ipiv)
        if info != 0:
            return None
        step[:, i] = sol
    out = np.empty_like(step)
    out[perm] = step
    return out if np.all(np.isfinite(out)) else None
