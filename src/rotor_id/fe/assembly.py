"""Assembly of element matrices into global stiffness and mass matrices.

Elements expose ``dofs()`` and ``matrices()`` -> ``(K_e, M_e)``, each a NumPy
array, a CasADi ``SX`` matrix (when the element depends on model parameters)
or ``None``. Numeric blocks are summed as plain sparse triplets; symbolic
blocks are stacked into one vector and scattered by a constant sparse matrix,
so assembling a large model costs a handful of CasADi operations, not one per
matrix entry. The result is a pair of sparse ``SX`` matrices.

>>> from rotor_id.fe.elements import TranslationalSpring
>>> k, m = assemble([TranslationalSpring(0, 1, 2.0)], n_dof=4)
>>> import casadi as ca
>>> ca.DM(k).full()[[0, 2]][:, [0, 2]].tolist()
[[2.0, -2.0], [-2.0, 2.0]]
"""

from __future__ import annotations

from typing import Any, Iterable

import casadi as ca
import numpy as np
import scipy.sparse as sp

__all__ = ["assemble", "GlobalMatrixBuilder"]


def _to_casadi_sparse(mat: sp.spmatrix) -> ca.DM:
    coo = mat.tocoo()
    return ca.DM(ca.Sparsity.triplet(mat.shape[0], mat.shape[1], coo.row.tolist(), coo.col.tolist()), coo.data.tolist())


class GlobalMatrixBuilder:
    """Accumulates element blocks of one global matrix (numeric and symbolic)."""

    def __init__(self, n_dof: int):
        self.n_dof = n_dof
        self._rows: list[np.ndarray] = []
        self._cols: list[np.ndarray] = []
        self._vals: list[np.ndarray] = []
        self._sym_blocks: list[ca.SX] = []
        self._sym_rows: list[np.ndarray] = []
        self._sym_cols: list[np.ndarray] = []

    def add(self, dofs: tuple[int, ...], block: Any) -> None:
        if block is None:
            return
        if max(dofs) >= self.n_dof or min(dofs) < 0:
            raise ValueError(f"an element uses DOFs {dofs} outside 0..{self.n_dof - 1}")
        d = np.asarray(dofs, dtype=np.int64)
        rows = np.repeat(d, d.size)  # row-major pairs (i, j)
        cols = np.broadcast_to(d, (d.size, d.size)).ravel()  # np.tile(d, d.size), without its overhead
        if isinstance(block, (ca.SX, ca.MX)):
            # ca.vec is column-major: entry (i, j) at j * n + i
            self._sym_blocks.append(ca.vec(ca.densify(block)))
            self._sym_rows.append(cols)
            self._sym_cols.append(rows)
        else:
            self._rows.append(rows)
            self._cols.append(cols)
            self._vals.append(np.asarray(block, dtype=float).ravel())

    def build(self) -> ca.SX:
        n = self.n_dof
        if self._vals:
            numeric = sp.coo_matrix(
                (np.concatenate(self._vals), (np.concatenate(self._rows), np.concatenate(self._cols))), shape=(n, n)
            ).tocsc()
            numeric.sum_duplicates()
        else:
            numeric = sp.csc_matrix((n, n))
        total = ca.SX(_to_casadi_sparse(numeric))
        if self._sym_blocks:
            v = ca.vertcat(*self._sym_blocks)
            rows, cols = np.concatenate(self._sym_rows), np.concatenate(self._sym_cols)
            pairs, inverse = np.unique(rows * n + cols, return_inverse=True)
            scatter = sp.csc_matrix((np.ones(rows.size), (inverse, np.arange(rows.size))), shape=(pairs.size, rows.size))
            nz = ca.mtimes(ca.SX(_to_casadi_sparse(scatter)), v)
            sparsity = ca.Sparsity.triplet(n, n, (pairs // n).tolist(), (pairs % n).tolist())
            # Sparsity.triplet orders entries column-major; order the values the same way
            order = np.lexsort((pairs // n, pairs % n))
            total = total + ca.SX(sparsity, nz[order.tolist()])
        return total


def assemble(elements: Iterable[Any], n_dof: int) -> tuple[ca.SX, ca.SX]:
    """Global ``(K, M)`` as sparse ``SX`` matrices of shape (n_dof, n_dof)."""
    k_builder, m_builder = GlobalMatrixBuilder(n_dof), GlobalMatrixBuilder(n_dof)
    for element in elements:
        dofs = element.dofs()
        k_e, m_e = element.matrices()
        k_builder.add(dofs, k_e)
        m_builder.add(dofs, m_e)
    return k_builder.build(), m_builder.build()
