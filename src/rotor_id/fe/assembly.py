"""Assembly of element matrices into global stiffness and mass matrices.

Elements expose ``dofs()``, ``stiffness_entries()`` and ``mass_entries()``
(``None`` where they contribute nothing). Entries may be floats or CasADi
expressions; :func:`assemble` returns CasADi sparse ``SX`` matrices, which
become NumPy arrays via ``casadi.Function``.

>>> from rotor_id.fe.elements import TranslationalSpring
>>> k, m = assemble([TranslationalSpring(0, 1, 2.0)], n_dof=4)
>>> import casadi as ca
>>> ca.DM(k).full()[[0, 2]][:, [0, 2]].tolist()
[[2.0, -2.0], [-2.0, 2.0]]
"""

from __future__ import annotations

from typing import Any, Iterable

import casadi as ca

__all__ = ["assemble", "sparse_sx"]


def sparse_sx(entries: dict[tuple[int, int], Any], n: int) -> ca.SX:
    """An ``n x n`` sparse SX matrix from ``{(row, col): value}``."""
    keys = sorted(entries, key=lambda rc: (rc[1], rc[0]))  # column-major, as CasADi stores
    sp = ca.Sparsity.triplet(n, n, [r for r, _ in keys], [c for _, c in keys])
    values = [entries[k] for k in keys]
    nz = ca.vertcat(*[ca.SX(v) if not isinstance(v, ca.SX) else v for v in values]) if values else ca.SX(0, 1)
    return ca.SX(sp, nz)


def _accumulate(target: dict[tuple[int, int], Any], dofs: tuple[int, ...], block: list[list[Any]]) -> None:
    for i, gi in enumerate(dofs):
        for j, gj in enumerate(dofs):
            v = block[i][j]
            if isinstance(v, float) and v == 0.0:
                continue
            key = (gi, gj)
            target[key] = target[key] + v if key in target else v


def assemble(elements: Iterable[Any], n_dof: int) -> tuple[ca.SX, ca.SX]:
    """Global ``(K, M)`` as sparse ``SX`` matrices of shape (n_dof, n_dof)."""
    k_entries: dict[tuple[int, int], Any] = {}
    m_entries: dict[tuple[int, int], Any] = {}
    for element in elements:
        dofs = element.dofs()
        if max(dofs) >= n_dof or min(dofs) < 0:
            raise ValueError(f"{type(element).__name__} uses DOFs {dofs} outside 0..{n_dof - 1}")
        k = element.stiffness_entries()
        if k is not None:
            _accumulate(k_entries, dofs, k)
        m = element.mass_entries()
        if m is not None:
            _accumulate(m_entries, dofs, m)
    return sparse_sx(k_entries, n_dof), sparse_sx(m_entries, n_dof)
