"""An explicit store of eigen-solves shared by the evaluators that solve the same model at the same points.

A :class:`SolveCache` is passed as an argument where solves are shared (the evaluators of one
calibration, the leave-one-out calibrations' tasks of one process, a benchmark's repeated fit);
nothing looks one up from hidden state. An entry is keyed by the model object itself (an
:class:`~rotor_id.models.base.FEModel` hashes by identity and the key holds it, so a freed
model's identity cannot be reused for another while its entries live; two models, even built
alike, never share an entry), the mode count and the parameter vector (SI, every parameter, as
floats). Its value is the :class:`~rotor_id.modal.eigen.ModalResult` and, once someone asked for
them, its exact frequency sensitivities (``frequency_sensitivities``, (n_modes, n_parameters)).

A solve is deterministic, so a result is the same with or without a cache: a hit returns the
very object stored. The oldest used entry goes first beyond ``maxsize``. A cache pickled (sent
to a worker process with a task) arrives there empty, with the same ``maxsize``.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..errors import InputError
from ..models.base import FEModel
from .eigen import ModalResult, solve_modes
from .sensitivity import frequency_sensitivities

__all__ = ["SolveCache", "SolveEntry", "SolveKey", "DEFAULT_SOLVE_CACHE_SIZE"]

#: Entries a cache keeps by default: a few MB at ~100 DOFs.
DEFAULT_SOLVE_CACHE_SIZE = 4096

#: (model, n_modes, parameter values): the model by identity (and kept alive by the key).
SolveKey = tuple[FEModel, int, tuple[float, ...]]


@dataclass(frozen=True)
class SolveEntry:
    """One solve: the modes and, when computed, d f_i / d p_j of every model parameter (n_modes, n_parameters), Hz per unit."""

    modes: ModalResult
    sensitivities: np.ndarray | None = None


class SolveCache:
    """Solves by (model, mode count, parameter values), least recently used dropped beyond ``maxsize``.

    ``hits`` and ``misses`` count the look-ups of :meth:`modes` and :meth:`sensitivities`
    (for tests and benchmarks). Threads may share one: its bookkeeping is under a lock, a missing
    solve is computed outside it (two threads missing the same key both solve it, the same floats).
    """

    def __init__(self, maxsize: int = DEFAULT_SOLVE_CACHE_SIZE):
        if isinstance(maxsize, bool) or not isinstance(maxsize, int) or maxsize < 1:
            raise InputError(f"SolveCache maxsize must be a positive integer, got {maxsize!r}", field="maxsize")
        self.maxsize = maxsize
        self.hits = 0
        self.misses = 0
        self._entries: OrderedDict[SolveKey, SolveEntry] = OrderedDict()
        self._lock = threading.Lock()

    def __len__(self) -> int:
        return len(self._entries)

    def __reduce__(self):
        # sent to another process (with a task), a cache arrives empty there: its keys hold models by
        # identity, which mean nothing in another process; the solves are the same floats either way
        return (SolveCache, (self.maxsize,))

    def __contains__(self, key: SolveKey) -> bool:
        return key in self._entries

    def __repr__(self) -> str:
        return f"SolveCache({len(self)}/{self.maxsize} entries, {self.hits} hits, {self.misses} misses)"

    @staticmethod
    def key(model: FEModel, n_modes: int, values: np.ndarray) -> SolveKey:
        """The key of a solve of ``model`` for ``n_modes`` modes at the full parameter vector ``values`` (SI)."""
        return (model, int(n_modes), tuple(np.asarray(values, dtype=float).ravel().tolist()))

    def clear(self) -> None:
        """Drop every entry (the counters too)."""
        with self._lock:
            self._entries.clear()
            self.hits = self.misses = 0

    def _lookup(self, key: SolveKey, complete: Callable[[SolveEntry], bool],
                compute: Callable[[SolveEntry | None], SolveEntry]) -> SolveEntry:
        """The entry at ``key`` when ``complete(entry)``; else ``compute(entry or None)`` stored (a miss)."""
        with self._lock:
            entry = self._entries.get(key)
            if entry is not None and complete(entry):
                self.hits += 1
                self._entries.move_to_end(key)
                return entry
            self.misses += 1
        entry = compute(entry)
        with self._lock:
            self._entries[key] = entry
            self._entries.move_to_end(key)
            if len(self._entries) > self.maxsize:
                self._entries.popitem(last=False)
        return entry

    def modes(self, model: FEModel, values: np.ndarray, n_modes: int) -> ModalResult:
        """The lowest ``n_modes`` elastic modes of ``model`` at the full parameter vector ``values`` (SI):
        the stored object, else :func:`~rotor_id.modal.eigen.solve_modes`'s, stored."""
        return self._lookup(self.key(model, n_modes, values), lambda e: True,
                            lambda _: SolveEntry(solve_modes(model, values, n_modes))).modes

    def sensitivities(self, model: FEModel, values: np.ndarray, n_modes: int) -> np.ndarray:
        """``frequency_sensitivities`` of :meth:`modes`' result (stored with it once computed),
        shape (n_modes, n_parameters), Hz per parameter unit."""
        def compute(entry: SolveEntry | None) -> SolveEntry:
            modes = entry.modes if entry is not None else solve_modes(model, values, n_modes)
            found = frequency_sensitivities(modes)
            found.flags.writeable = False  # shared: read-only
            return SolveEntry(modes, found)
        return self._lookup(self.key(model, n_modes, values), lambda e: e.sensitivities is not None, compute).sensitivities
