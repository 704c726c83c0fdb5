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

__all__ = ["MAC_MIN", "MAC_MARGIN", "Pairing", "mac_matrix", "order_places", "pair_by_order", "pair_by_mac",
           "with_order_notes"]

#: A paired MAC below this makes the pairing ambiguous.
MAC_MIN = 0.8
#: A rival model mode with a MAC within this of the chosen one makes the pairing ambiguous.
MAC_MARGIN = 0.1


@dataclass(frozen=True)
class Pairing:
    """Which model mode (0-based elastic index) each measured mode pairs with.

    ``model_modes[i]`` pairs with the i-th measured mode (in label order);
    ``mac`` is the (n_measured, n_model_candidates) MAC matrix when shapes were
    used, else ``None``; ``warnings`` says which pairs are ambiguous and why; ``notes``, what a
    reader should know that is no doubt about the pairing (a model mode skipped at a gap in the
    labels; where the MAC pairs otherwise than the labels' order).
    """

    method: str
    model_modes: tuple[int, ...]
    mac: np.ndarray | None = None
    warnings: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()

    @property
    def ambiguous(self) -> bool:
        return bool(self.warnings)


def mac_matrix(measured: np.ndarray, model: np.ndarray) -> np.ndarray:
    """MAC between columns of ``measured`` (n_pos, n_a) and ``model`` (n_pos, n_b): (n_a, n_b); an all-zero shape gives 0."""
    return _mac_matrix(measured, model, undefined=0.0)


def order_places(labels) -> tuple[int, ...]:
    """The 0-based elastic model mode of each measured label (ascending) when pairing by order.

    formats.md section 2: labels count the test's modes 1, 2, 3 ...; a gap (a ``-`` row, or label 3
    after label 1) is a mode that was there and not measured, so the model mode at the gap is
    skipped: label k pairs with model mode k.

    >>> order_places((1, 2, 3)), order_places((1, 3, 4))
    ((0, 1, 2), (0, 2, 3))
    """
    return tuple(int(label) - 1 for label in labels)


def _gap_note(labels) -> tuple[str, ...]:
    skipped = sorted(set(range(1, max(labels, default=0) + 1)) - {int(label) for label in labels})
    if not skipped:
        return ()
    which = ", ".join(map(str, skipped))
    return (f"measured labels {', '.join(map(str, labels))}: mode(s) {which} of the test not measured, so pairing by "
            f"order skips model mode(s) {which} (label k pairs with model mode k)",)


def pair_by_order(labels) -> Pairing:
    """The measured modes (their labels, ascending) paired by order, skipping the model mode at a gap
    (:func:`order_places`; a note says which were skipped).

    >>> pair_by_order((1, 3)).model_modes, pair_by_order((1, 3)).notes[0][:31]
    ((0, 2), 'measured labels 1, 3: mode(s) 2')
    """
    labels = tuple(int(label) for label in labels)
    return Pairing("order", order_places(labels), notes=_gap_note(labels))


def with_order_notes(pairing: Pairing, labels) -> Pairing:
    """``pairing`` (by MAC) with a note for each measured mode it pairs otherwise than by order."""
    labels = tuple(int(label) for label in labels)
    notes = [f"measured mode {lab}: the MAC pairs it with model mode {k + 1}, by order it would be model mode {o + 1}"
             for lab, k, o in zip(labels, pairing.model_modes, order_places(labels)) if k != o]
    if not notes:
        return pairing
    return Pairing(pairing.method, pairing.model_modes, pairing.mac, pairing.warnings, pairing.notes + tuple(notes))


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
