"""Pairing measured modes with model modes: by order, or by MAC with measured shapes.

The modal assurance criterion of a measured shape ``a`` and a model shape
``b`` (both at the accelerometer stations) is
``MAC = (a.b)^2 / ((a.a)(b.b))``, 1 for proportional shapes, 0 for orthogonal ones.
Pairing by MAC solves the assignment problem that maximises the summed MAC;
a pair is **ambiguous** when its MAC is below :data:`MAC_MIN` or when another
model mode matches the same measured mode within :data:`MAC_MARGIN`.

>>> a = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
>>> mac_matrix(a, a).round(3).tolist()
[[1.0, 0.25], [0.25, 1.0]]
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from ..modal.mac import mac_matrix as _mac_matrix

__all__ = ["MAC_MIN", "MAC_MARGIN", "Pairing", "mac_matrix", "pair_by_order", "pair_by_mac"]

#: A paired MAC below this makes the pairing ambiguous.
MAC_MIN = 0.8
#: A rival model mode with a MAC within this of the chosen one makes the pairing ambiguous.
MAC_MARGIN = 0.1


@dataclass(frozen=True)
class Pairing:
    """Which model mode (0-based elastic index) each measured mode pairs with.

    ``model_modes[i]`` pairs with the i-th measured mode (in label order);
    ``mac`` is the (n_measured, n_model_candidates) MAC matrix when shapes were
    used, else ``None``; ``warnings`` says which pairs are ambiguous and why.
    """

    method: str
    model_modes: tuple[int, ...]
    mac: np.ndarray | None = None
    warnings: tuple[str, ...] = ()

    @property
    def ambiguous(self) -> bool:
        return bool(self.warnings)

    @property
    def n_model_modes(self) -> int:
        """How many model modes must be computed to cover the pairing."""
        return max(self.model_modes) + 1


def mac_matrix(measured: np.ndarray, model: np.ndarray) -> np.ndarray:
    """MAC between columns of ``measured`` (n_pos, n_a) and ``model`` (n_pos, n_b): (n_a, n_b); an all-zero shape gives 0."""
    return _mac_matrix(measured, model, undefined=0.0)


def pair_by_order(n_measured: int) -> Pairing:
    """The i-th measured mode (by label) pairs with the i-th elastic model mode."""
    return Pairing("order", tuple(range(n_measured)))


def pair_by_mac(mac: np.ndarray, labels: tuple[int, ...]) -> Pairing:
    """Pair by maximum summed MAC; flag weak or rivalled pairs."""
    rows, cols = linear_sum_assignment(-mac)
    order = np.argsort(rows)
    chosen = cols[order]
    warnings = []
    for i, j in enumerate(chosen):
        best = mac[i, j]
        rivals = np.delete(mac[i], j)
        if best < MAC_MIN:
            warnings.append(f"measured mode {labels[i]}: best MAC {best:.2f} with model mode {j + 1} is below {MAC_MIN}")
        elif rivals.size and rivals.max() > best - MAC_MARGIN:
            k = int(np.argmax(np.where(np.arange(mac.shape[1]) == j, -np.inf, mac[i])))
            warnings.append(
                f"measured mode {labels[i]}: model modes {j + 1} (MAC {best:.2f}) and {k + 1} "
                f"(MAC {mac[i, k]:.2f}) match within {MAC_MARGIN}"
            )
    return Pairing("mac", tuple(int(j) for j in chosen), mac, tuple(warnings))
