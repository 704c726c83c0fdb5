"""What was measured on one rotor, as the fits and the modal identification consume it.

The exchange formats' readers (:mod:`rotor_id.io`) build these; so do the
synthetic data (:mod:`rotor_id.synthetic`) and a user's own code, e.g.
measurements typed in or taken from another program. Each class checks its
fields on construction (an :class:`~rotor_id.errors.InputError` naming the
``source``) and holds read-only arrays.

- :class:`MeasuredModes`: natural frequencies (Hz), their standard
  uncertainty and damping ratio, by test mode label;
- :class:`MeasuredShapes`: mode shapes, amplitudes at axial positions (m),
  by test mode label, with the amplitudes' standard uncertainty;
- :class:`FRFSet`: impact-test FRFs (accelerance) on a full response x
  reference grid, the input of :func:`rotor_id.modal.ema.identify_modes`.

Data flow: after :mod:`rotor_id.geometry`, before :mod:`rotor_id.io`; it
imports neither.

>>> import numpy as np
>>> modes = MeasuredModes(rotor="R1", labels=(1, 2), frequencies_hz=np.array([688.0, 1203.0]))
>>> modes.std_hz.tolist(), modes.frequencies_hz.flags.writeable
([nan, nan], False)
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .errors import InputError

__all__ = ["MeasuredModes", "MeasuredShapes", "FRFSet", "read_only", "misplaced_zero_std"]

#: |amplitude - 1| up to which a station is a mode's normalising one (a written ``1``, ``1.0`` or ``1.000000``)
NORMALISING_TOLERANCE = 1e-6


def read_only(values) -> np.ndarray:
    """A read-only 1-D float copy of ``values``."""
    arr = np.array(values, dtype=float, copy=True).reshape(-1)
    arr.setflags(write=False)
    return arr


def misplaced_zero_std(amplitudes, std) -> int | None:
    """The first station whose zero ``amplitude_std`` is not allowed, else ``None``.

    formats.md section 3: zero is allowed at one station of the mode whose amplitude is 1
    (within :data:`NORMALISING_TOLERANCE`), the station it was normalised by (its amplitude is
    1 by construction; the normalisation's uncertainty is in the other stations' std, as
    ``rotor-id modal`` writes them); the fits leave it out of the shape residual
    (:mod:`rotor_id.modal.shapes.residual`). A second zero, or a zero at any other amplitude, is
    misplaced. ``amplitudes`` and ``std``: shape (n_stations,).

    >>> misplaced_zero_std([1.0, 0.4], [0.0, 0.01]), misplaced_zero_std([1.0, 0.4], [0.01, 0.0])
    (None, 1)
    >>> misplaced_zero_std([1.0, 1.0], [0.0, 0.0])
    1
    """
    a, s = np.asarray(amplitudes, float), np.asarray(std, float)
    seen = False
    for j in np.flatnonzero(s == 0.0):
        if seen or abs(a[j] - 1.0) > NORMALISING_TOLERANCE:
            return int(j)
        seen = True
    return None


@dataclass(frozen=True, eq=False)
class MeasuredModes:
    """The measured natural frequencies of one rotor.

    ``labels`` are the test's mode labels (positive integers, not a promise of
    pairing with the model's mode of that number); ``frequencies_hz`` and
    ``std_hz`` (Hz) are read-only arrays aligned with them. ``std_hz`` is NaN
    where the file gives no uncertainty: the documented default is applied by
    the fitting code, not here. ``damping_ratio`` (fraction, NaN where not
    given) is carried along. ``notes`` records rows skipped as not measured.
    """

    rotor: str | None
    labels: tuple[int, ...]
    frequencies_hz: np.ndarray
    std_hz: np.ndarray | None = None
    source: str | None = None
    notes: tuple[str, ...] = ()
    damping_ratio: np.ndarray | None = None

    def __post_init__(self) -> None:
        labels = tuple(int(label) for label in self.labels)
        freqs = read_only(self.frequencies_hz)
        std = read_only(np.full(len(labels), np.nan) if self.std_hz is None else self.std_hz)
        zeta = read_only(np.full(len(labels), np.nan) if self.damping_ratio is None else self.damping_ratio)
        if zeta.size != len(labels) or not np.all(np.isnan(zeta) | ((zeta >= 0) & (zeta < 1))):
            raise InputError("damping_ratio must be NaN (not given) or 0 <= value < 1, one per mode", file=self.source)
        object.__setattr__(self, "damping_ratio", zeta)
        if not len(labels) == freqs.size == std.size:
            raise InputError(
                f"labels, frequencies_hz and std_hz differ in length ({len(labels)}, {freqs.size}, {std.size})",
                file=self.source,
            )
        if len(set(labels)) != len(labels) or any(label <= 0 for label in labels):
            raise InputError(f"mode labels must be distinct positive integers, got {labels}", file=self.source)
        if not np.all(np.isfinite(freqs) & (freqs > 0)):
            raise InputError("frequencies_hz must be finite and positive", file=self.source)
        if not np.all(np.isnan(std) | (np.isfinite(std) & (std > 0))):
            raise InputError("std_hz must be NaN (not given) or finite and positive", file=self.source)
        object.__setattr__(self, "labels", labels)
        object.__setattr__(self, "frequencies_hz", freqs)
        object.__setattr__(self, "std_hz", std)
        object.__setattr__(self, "notes", tuple(self.notes))

    def __len__(self) -> int:
        return len(self.labels)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, MeasuredModes):
            return NotImplemented
        return (
            (self.rotor, self.labels, self.source, self.notes) == (other.rotor, other.labels, other.source, other.notes)
            and np.array_equal(self.frequencies_hz, other.frequencies_hz)
            and np.array_equal(self.std_hz, other.std_hz, equal_nan=True)
            and np.array_equal(self.damping_ratio, other.damping_ratio, equal_nan=True)
        )

    __hash__ = None  # type: ignore[assignment]  # holds arrays

    def with_rotor(self, name: str) -> "MeasuredModes":
        """The same measurements attributed to rotor ``name``."""
        return dataclasses.replace(self, rotor=name)


@dataclass(frozen=True, eq=False)
class MeasuredShapes:
    """The measured mode shapes of one rotor.

    For the ``i``-th label, ``positions_m[i]`` (m, ascending) and
    ``amplitudes[i]`` (dimensionless, any scale and sign) are read-only arrays
    of equal length; ``amplitude_std[i]`` (same shape, in mode ``i``'s own
    scale) is the amplitudes' standard uncertainty, NaN throughout where it was
    not given (``None`` at construction: not given for any mode), 0 at most at
    the station the mode was normalised by (:func:`misplaced_zero_std`).
    """

    rotor: str | None
    labels: tuple[int, ...]
    positions_m: tuple[np.ndarray, ...]
    amplitudes: tuple[np.ndarray, ...]
    source: str | None = None
    amplitude_std: tuple[np.ndarray, ...] | None = None

    def __post_init__(self) -> None:
        labels = tuple(int(label) for label in self.labels)
        positions = tuple(read_only(p) for p in self.positions_m)
        amplitudes = tuple(read_only(a) for a in self.amplitudes)
        if not len(labels) == len(positions) == len(amplitudes):
            raise InputError("labels, positions_m and amplitudes differ in length", file=self.source)
        if len(set(labels)) != len(labels):
            raise InputError(f"mode labels must be distinct, got {labels}", file=self.source)
        for label, x, a in zip(labels, positions, amplitudes):
            if x.shape != a.shape:
                raise InputError(f"mode {label}: {x.size} positions but {a.size} amplitudes", file=self.source)
        object.__setattr__(self, "labels", labels)
        object.__setattr__(self, "positions_m", positions)
        object.__setattr__(self, "amplitudes", amplitudes)
        object.__setattr__(self, "amplitude_std", _checked_std(self.amplitude_std, labels, amplitudes, self.source))

    def __len__(self) -> int:
        return len(self.labels)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, MeasuredShapes):
            return NotImplemented
        return (
            (self.rotor, self.labels, self.source) == (other.rotor, other.labels, other.source)
            and all(np.array_equal(a, b) for a, b in zip(self.positions_m, other.positions_m))
            and all(np.array_equal(a, b) for a, b in zip(self.amplitudes, other.amplitudes))
            and all(np.array_equal(a, b, equal_nan=True) for a, b in zip(self.amplitude_std, other.amplitude_std))
        )

    __hash__ = None  # type: ignore[assignment]  # holds arrays

    def for_mode(self, label: int) -> tuple[np.ndarray, np.ndarray]:
        """``(positions_m, amplitudes)`` of mode ``label``; ``KeyError`` if it was not measured."""
        try:
            i = self.labels.index(label)
        except ValueError:
            raise KeyError(f"no measured shape for mode {label} (measured: {self.labels})") from None
        return self.positions_m[i], self.amplitudes[i]

    def std_for_mode(self, label: int) -> np.ndarray:
        """``amplitude_std`` of mode ``label`` (NaN throughout if not given); ``KeyError`` if it was not measured."""
        self.for_mode(label)
        return self.amplitude_std[self.labels.index(label)]

    def has_std(self, label: int) -> bool:
        """Whether mode ``label``'s file gave its ``amplitude_std``."""
        return bool(np.all(np.isfinite(self.std_for_mode(label))))


def _checked_std(std, labels, amplitudes, source) -> tuple[np.ndarray, ...]:
    """Per-mode read-only std arrays: NaN where not given; finite and >= 0, or NaN on the whole mode."""
    if std is None:
        return tuple(read_only(np.full(a.shape, np.nan)) for a in amplitudes)
    out = tuple(read_only(s) for s in std)
    if len(out) != len(amplitudes):
        raise InputError(f"amplitude_std has {len(out)} modes, amplitudes {len(amplitudes)}", file=source)
    for label, s, a in zip(labels, out, amplitudes):
        given = np.isfinite(s)
        if s.shape != a.shape or np.any(np.isinf(s)) or np.any(s[given] < 0) or 0 < given.sum() < given.size:
            raise InputError(
                f"mode {label}: amplitude_std must be finite, non-negative and given on all {a.size} "
                "amplitudes or none (NaN)",
                file=source,
                field="amplitude_std",
            )
        j = misplaced_zero_std(a, s)
        if j is not None:
            raise InputError(
                f"mode {label}: amplitude_std is 0 at station {j + 1} (amplitude {a[j]:.6g}); zero is allowed "
                "only at the one station the mode was normalised by (amplitude 1)",
                file=source,
                field="amplitude_std",
            )
    return out


@dataclass(frozen=True, eq=False)
class FRFSet:
    """Measured FRFs on a full response x reference grid, as accelerance.

    Attributes
    ----------
    frequencies_hz: frequency axis, shape (n_f,), Hz, ascending.
    H: accelerance, shape (n_f, n_resp, n_ref), complex, (m/s^2)/N (in the file's units).
    response_nodes, reference_nodes: UFF node numbers, lengths n_resp and n_ref.
    response_positions_m, reference_positions_m: their axial positions, m.
    direction: the bending direction used (2 = Y, 3 = Z).
    kind: always ``"accelerance"``; ``source_kinds`` the kinds the file held.
    source: the file; notes: what was left out and why.
    """

    frequencies_hz: np.ndarray
    H: np.ndarray
    response_nodes: tuple[int, ...]
    reference_nodes: tuple[int, ...]
    response_positions_m: np.ndarray
    reference_positions_m: np.ndarray
    direction: int
    kind: str = "accelerance"
    source_kinds: tuple[str, ...] = ()
    source: str | None = None
    notes: tuple[str, ...] = ()

    @property
    def n_frequencies(self) -> int:
        return int(self.frequencies_hz.size)

    def shape_axis(self) -> str:
        """``"response"`` when the responses rove (n_resp >= n_ref), else ``"reference"`` (roving hammer)."""
        return "response" if len(self.response_nodes) >= len(self.reference_nodes) else "reference"

    def shape_nodes(self) -> tuple[tuple[int, ...], np.ndarray]:
        """The nodes (and positions, m) along the roving axis, where mode shapes are reported."""
        if self.shape_axis() == "response":
            return self.response_nodes, self.response_positions_m
        return self.reference_nodes, self.reference_positions_m

    def rows(self) -> np.ndarray:
        """Every FRF as a row, shape (n_resp * n_ref, n_f), response-major."""
        n_f = self.n_frequencies
        return self.H.reshape(n_f, -1).T
