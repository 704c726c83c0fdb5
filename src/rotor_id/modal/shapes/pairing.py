"""Pairing measured modes with model modes: by order, or by MAC with measured shapes (at one point, or at every
evaluation of a fit: :class:`MacTracker`).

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
from typing import Protocol

import numpy as np
from scipy.optimize import linear_sum_assignment

from ...errors import InputError
from ...measured import MeasuredModes, MeasuredShapes
from ..eigen import ModalResult
from ..mac import mac_matrix as _mac_matrix
from ..stations import StationsAt, StationStore

__all__ = ["MAC_MIN", "MAC_MARGIN", "Pairing", "mac_matrix", "order_places", "pair_by_order", "pair_by_mac",
           "with_order_notes", "mode_macs", "mac_pairing", "shape_pairing_map", "MacTracker"]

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


def mode_macs(modes: ModalResult, shapes: MeasuredShapes, label: int, *, undefined: float = 0.0,
              stations: StationsAt | None = None) -> np.ndarray:
    """The MAC of measured mode ``label``'s shape with each of ``modes``' surface deflections at its stations,
    shape (n_modes,); an entry with an all-zero shape is ``undefined`` (0, as a pairing needs a number).
    ``stations``: the station matrices at ``modes``' point, if the caller keeps them."""
    x, a = shapes.for_mode(label)
    at = modes.surface_deflection_at(x) if stations is None else stations.matrix(x) @ modes.shapes
    return _mac_matrix(a[:, None], at, undefined=undefined)[0]


def mac_pairing(modes: ModalResult, measured: MeasuredModes, shapes: MeasuredShapes,
                stations: StationStore | None = None) -> Pairing:
    """Pair every measured mode by MAC of its measured shape with the model's surface deflections.

    Measured modes without a shape (while others have one: e.g. a peak whose shape was not
    measured) take, in label order, the model mode left over by the MAC assignment that is
    nearest in frequency. With no shape at all for any measured mode this is an :class:`InputError`.
    The pairing's notes say where it differs from pairing by order (:func:`order_places`). ``stations``:
    the caller's store of station matrices (a fit's, shared with its shape residual at the same point);
    without it they are built once for this call, every mode sharing them.
    """
    shaped = [label for label in measured.labels if label in shapes.labels]
    if not shaped:
        raise InputError(f"no measured shape for any of the modes {list(measured.labels)}", file=shapes.source)
    at = StationsAt(modes.model, modes.parameter_values) if stations is None else stations.at(modes.model, modes.parameter_values)
    mac = np.vstack([mode_macs(modes, shapes, label, stations=at) for label in shaped])
    by_mac = pair_by_mac(mac, tuple(shaped))
    if len(shaped) == len(measured.labels):
        return with_order_notes(by_mac, measured.labels)
    taken = dict(zip(shaped, by_mac.model_modes))
    used = set(taken.values())
    f_model = modes.frequencies_hz
    for label, f in zip(measured.labels, measured.frequencies_hz):
        if label not in taken:
            free = [k for k in range(f_model.size) if k not in used]
            taken[label] = min(free, key=lambda k: abs(f_model[k] - f))
            used.add(taken[label])
    return with_order_notes(Pairing("mac", tuple(taken[label] for label in measured.labels), None, by_mac.warnings),
                            measured.labels)


def shape_pairing_map(measured: MeasuredModes, shapes: MeasuredShapes, pairing: Pairing) -> dict[int, int]:
    """Measured label -> paired 0-based model mode, for the measured modes that have a shape."""
    return {label: int(k) for label, k in zip(measured.labels, pairing.model_modes) if label in shapes.labels}


class ModesAt(Protocol):
    """What :class:`MacTracker` pairs against: the model's modes at a fit variable ``u``
    (the fit's evaluator, :class:`~rotor_id.fit.evaluation.ModalEvaluator`)."""

    def modes(self, u: np.ndarray) -> ModalResult: ...


class MacTracker:
    """The MAC pairing at every evaluation: measured modes re-paired (Hungarian on the MAC) at each ``u``.

    Blocks given a tracker (:class:`~rotor_id.fit.blocks.FrequencyBlock` and
    :class:`~rotor_id.fit.blocks.ShapeBlock`, ``pairer=``) take their model modes from
    :meth:`model_modes` at the point they evaluate, so a crossing of two model modes inside the
    parameter range cannot swap them silently: the residual follows the measured shapes. The
    chi-square is then the minimum over pairings of smooth costs (continuous; its slope may jump
    where the pairing switches). The last pairings are cached by ``u`` (one eigen-solve each,
    shared with the blocks through the evaluator).
    """

    def __init__(self, evaluator: ModesAt, measured: MeasuredModes, shapes: MeasuredShapes, cache_size: int = 64,
                 stations: StationStore | None = None) -> None:
        self.evaluator, self.measured, self.shapes = evaluator, measured, shapes
        #: the station matrices per point: the caller's (the evaluator's, shared with the shape block) or its own
        self.stations = StationStore() if stations is None else stations
        self._cache: dict[tuple[float, ...], Pairing] = {}
        self._cache_size = cache_size

    def pairing(self, u) -> Pairing:
        """The MAC pairing at ``u`` (:func:`mac_pairing`)."""
        key = tuple(float(x) for x in np.atleast_1d(u))
        hit = self._cache.get(key)
        if hit is None:
            hit = mac_pairing(self.evaluator.modes(np.asarray(key)), self.measured, self.shapes, self.stations)
            if len(self._cache) >= self._cache_size:
                self._cache.pop(next(iter(self._cache)))
            self._cache[key] = hit
        return hit

    def model_modes(self, u) -> tuple[int, ...]:
        """0-based model mode of each measured mode at ``u``."""
        return self.pairing(u).model_modes

    def shape_map(self, u) -> dict[int, int]:
        """Measured label (with a shape) -> model mode at ``u``."""
        return shape_pairing_map(self.measured, self.shapes, self.pairing(u))
