"""The modal assurance criterion (MAC), the one implementation of the package.

For two real shapes ``a`` and ``b`` sampled at the same stations::

    MAC(a, b) = (a . b)^2 / ((a . a) (b . b))

1 for proportional shapes (any scale and sign), 0 for orthogonal ones, in
[0, 1] by Cauchy-Schwarz. It is undefined when either shape is all zero;
the caller says what that gives (``undefined``: NaN by default, 0 where a
pairing needs a number).

>>> a = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
>>> mac_matrix(a, a).round(3).tolist()
[[1.0, 0.25], [0.25, 1.0]]
>>> mac(np.array([1.0, 0.5, -1.0]), np.array([-2.0, -1.0, 2.0]))
1.0
"""

from __future__ import annotations

import numpy as np

__all__ = ["mac_matrix", "mac"]


def mac_matrix(measured: np.ndarray, model: np.ndarray, *, undefined: float = float("nan")) -> np.ndarray:
    """MAC between the columns of ``measured`` (n_stations, n_a) and ``model`` (n_stations, n_b), shape (n_a, n_b).

    An entry whose shapes include an all-zero one is ``undefined``.
    """
    a, b = np.asarray(measured, float), np.asarray(model, float)
    num = (a.T @ b) ** 2
    den = np.outer(np.einsum("ij,ij->j", a, a), np.einsum("ij,ij->j", b, b))
    out = np.full(num.shape, float(undefined))
    np.divide(num, den, out=out, where=den > 0)
    return np.minimum(out, 1.0, where=den > 0, out=out)  # rounding can push (a.b)^2 past (a.a)(b.b)


def mac(a: np.ndarray, b: np.ndarray, *, undefined: float = float("nan")) -> float:
    """MAC of two shapes of shape (n_stations,); ``undefined`` when either is all zero."""
    a, b = np.asarray(a, float).reshape(-1, 1), np.asarray(b, float).reshape(-1, 1)
    return float(mac_matrix(a, b, undefined=undefined)[0, 0])
