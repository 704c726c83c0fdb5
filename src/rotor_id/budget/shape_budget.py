"""The :class:`ShapeErrorBudget` of one rotor's measured mode shapes: per mode, per station, per part.

The shapes' units: each mode's amplitudes in the scale the file gives them (``rotor-id modal``
writes them normalised to 1 at the station of the largest |amplitude|). The parts are those of the
frequencies' budget (:data:`~rotor_id.budget.budget.PARTS`), each a standard uncertainty (1 sigma)
per station; at a mode's normalising station (``amplitude_std`` 0, docs/formats.md section 3) every
part is 0 and the residual has no row. The estimators: :mod:`.shape_parts`, docs/error_budget.md.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from ..io.json_out import finite_or_none
from ..modal.shapes.covariance import StationCovariance, covariance_sigma
from .budget import PARTS

__all__ = ["NOISE_STRUCTURE", "RANK_ONE_TERMS", "ShapeErrorBudget"]

#: How the parts enter a fit: the JSON's ``noise_structure`` and the report's words.
NOISE_STRUCTURE = ("covariance per mode over its stations: measurement, repeatability and geometry independent per "
                   "station (diagonal), each discretisation and model-form term (the Richardson difference, each "
                   "swap) one signed rank-one term d d^T along the stations; the residual whitened by its Cholesky "
                   "factor")

#: The model terms that enter the covariance as rank-one terms (``model_term_names`` prefixes). The
#: geometry paths' signed vectors are kept (``model_terms``) but enter per station, as before the
#: covariance: a path is one number of the rotor, the same in every mode, and a rank-one term per mode
#: gives it a free amplitude in each mode; with a tolerance table of 7 paths (225IIP,
#: tests/test_diagnosis_rules.py) those per-mode amplitudes absorbed a shaft diameter 20 sd outside the
#: table and a core shifted by 5 % of its length (the base model's p-value 0.0064 -> 0.35 and
#: 2.8e-7 -> 0.16, both then `consistent`); per station they are named as before (p 0.0057 and
#: 2.1e-7). The diagnosis's tolerance test frees the drawing within its table with one value per path
#: for all modes, which is the right form of that freedom.
RANK_ONE_TERMS = ("discretisation", "model_form:")


@dataclass(frozen=True, eq=False)
class ShapeErrorBudget:
    """The standard uncertainty of each measured amplitude against the model, split into parts.

    Per measured mode ``labels[i]`` (those with a shape, in the measured modes' order):
    ``positions_m[i]`` its stations (n_i,), m; each part ``<part>[i]`` (n_i,) in the mode's own
    amplitude scale; ``model_modes[i]`` the paired 0-based elastic model mode the model-dependent
    parts were evaluated with (``()`` for a start budget). ``model_form_by_swap[i]`` (n_swaps, n_i)
    each swap's |change|, ``geometry_by_path[i]`` (n_paths, n_i) each path's part. ``total`` is the
    root-sum-square of the parts, 0 exactly at a normalising station (no residual row there).

    ``model_terms[i]`` (n_terms, n_i): the model parts' **signed** station vectors, one row per
    ``model_term_names`` entry (``"discretisation"``, ``"model_form:<swap>"``, ``"geometry:<path>"``;
    none in a start budget); their absolute values are the per-station parts above. A fit under the
    budget takes :meth:`as_noise`: per mode the covariance ``diag(measurement^2 + repeatability^2 +
    geometry^2)`` plus one rank-one term ``d d^T`` per discretisation and model-form term
    (:data:`NOISE_STRUCTURE`, :data:`RANK_ONE_TERMS`), whose diagonal is ``total^2``.
    """

    labels: tuple[int, ...]
    positions_m: tuple[np.ndarray, ...]
    measurement: tuple[np.ndarray, ...]
    repeatability: tuple[np.ndarray, ...]
    repeatability_pct: float
    model_modes: tuple[int, ...] = ()
    model_term_names: tuple[str, ...] = ()
    model_terms: tuple[np.ndarray, ...] = ()
    notes: tuple[str, ...] = field(default=())
    #: :meth:`as_noise`'s covariances by label, each (its Cholesky factor) made on the first call.
    _noise: dict = field(init=False, repr=False, compare=False, default_factory=dict)

    def __post_init__(self) -> None:
        sizes = [np.asarray(x).size for x in self.positions_m]
        if len(sizes) != len(self.labels):
            raise ValueError(f"{len(self.labels)} labels but {len(sizes)} modes of stations")
        for name in ("measurement", "repeatability"):
            arrays = tuple(np.asarray(v, float) for v in getattr(self, name))
            bad = any(np.any(~np.isfinite(a) | (a < 0)) for a in arrays)
            if [a.shape for a in arrays] != [(n,) for n in sizes] or bad:
                raise ValueError(f"shape budget part {name} must be finite non-negative values per station, "
                                 f"stations {sizes}, got {[a.shape for a in arrays]}")
            object.__setattr__(self, name, arrays)
        terms = tuple(np.asarray(d, float).reshape(len(self.model_term_names), n) for d, n in
                      zip(self.model_terms, sizes)) if self.model_terms else ()
        if terms and len(terms) != len(sizes):
            raise ValueError(f"model terms for {len(terms)} modes, stations of {len(sizes)}")
        if any(not np.all(np.isfinite(d)) for d in terms):
            raise ValueError("shape budget model terms must be finite")
        object.__setattr__(self, "model_terms", terms)

    # ------------------------------------------------- the model parts, from the signed terms
    def _names_with(self, prefix: str) -> tuple[str, ...]:
        return tuple(n[len(prefix):] for n in self.model_term_names if n.startswith(prefix))

    def _rows_with(self, prefix: str) -> tuple[np.ndarray, ...]:
        """Per mode the |signed terms| whose name starts with ``prefix``, (n_terms, n_i); ``()`` for a start budget."""
        pick = np.array([n.startswith(prefix) for n in self.model_term_names], bool)
        return tuple(np.abs(d[pick]) for d in self.model_terms)

    def _part_of(self, prefix: str) -> tuple[np.ndarray, ...]:
        """Per mode the root-sum-square over the terms with ``prefix``; zero for a start budget."""
        if not self.model_terms:
            return tuple(np.zeros(np.asarray(x).size) for x in self.positions_m)
        return tuple(np.sqrt(np.sum(r**2, axis=0)) for r in self._rows_with(prefix))

    @property
    def discretisation(self) -> tuple[np.ndarray, ...]:
        """|the signed Richardson term| per station, one array per mode."""
        return self._part_of("discretisation")

    @property
    def model_form(self) -> tuple[np.ndarray, ...]:
        """The swaps' root-sum-square per station, one array per mode."""
        return self._part_of("model_form:")

    @property
    def geometry(self) -> tuple[np.ndarray, ...]:
        """The ``[uncertainty]`` paths' root-sum-square per station, one array per mode."""
        return self._part_of("geometry:")

    @property
    def model_form_swaps(self) -> tuple[str, ...]:
        return self._names_with("model_form:")

    @property
    def model_form_by_swap(self) -> tuple[np.ndarray, ...]:
        """Per mode each swap's |change| per station, (n_swaps, n_i); ``()`` for a start budget."""
        return self._rows_with("model_form:")

    @property
    def geometry_paths(self) -> tuple[str, ...]:
        return self._names_with("geometry:")

    @property
    def geometry_by_path(self) -> tuple[np.ndarray, ...]:
        """Per mode each path's part per station, (n_paths, n_i); ``()`` for a start budget."""
        return self._rows_with("geometry:")

    def part(self, name: str) -> tuple[np.ndarray, ...]:
        """One part by name (:data:`~rotor_id.budget.budget.PARTS`), one array per mode."""
        if name not in PARTS:
            raise KeyError(f"unknown budget part {name!r}; parts: {', '.join(PARTS)}")
        return getattr(self, name)

    @property
    def total(self) -> tuple[np.ndarray, ...]:
        """The root-sum-square of the parts per station, one array per mode (the amplitudes' scale)."""
        return tuple(np.sqrt(sum(self.part(p)[i] ** 2 for p in PARTS)) for i in range(len(self.labels)))

    def _covariance(self, i: int) -> StationCovariance:
        terms = self.model_terms[i] if self.model_terms else np.zeros((0, self.measurement[i].size))
        rank_one = np.array([n.startswith(RANK_ONE_TERMS) for n in self.model_term_names[:terms.shape[0]]], bool)
        independent = np.sqrt(self.measurement[i] ** 2 + self.repeatability[i] ** 2 + np.sum(terms[~rank_one] ** 2, axis=0))
        return StationCovariance(independent, terms[rank_one],
                                 tuple(n for n, r in zip(self.model_term_names, rank_one) if r))

    def as_noise(self) -> dict[int, StationCovariance]:
        """``{label: covariance over the stations}``: the shapes' noise a fit takes
        (``fit_rotor(..., shape_sigma=)``): the independent parts (measurement, repeatability, and the
        geometry paths: :data:`RANK_ONE_TERMS`) on the diagonal, each discretisation and model-form
        term rank one (:data:`NOISE_STRUCTURE`); ``sqrt(diag C)`` is :attr:`total`."""
        if not self._noise:
            self._noise.update({label: self._covariance(i) for i, label in enumerate(self.labels)})
        return dict(self._noise)

    def moved_from(self, sigma: Mapping[int, np.ndarray | StationCovariance]) -> float:
        """The largest relative change of a station's total from ``sigma`` (per station, or a covariance's
        ``sqrt(diag C)``; stations with a residual row)."""
        worst = 0.0
        for label, total in zip(self.labels, self.total):
            used = covariance_sigma(sigma[label])
            rows = used > 0
            if rows.any():
                worst = max(worst, float(np.max(np.abs(total[rows] - used[rows]) / used[rows])))
        return worst

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: per mode, per station, per part and the total (the amplitudes' own scale)."""
        num = finite_or_none
        total = self.total
        modes = []
        for i, label in enumerate(self.labels):
            row = {"label": int(label), "model_mode": int(self.model_modes[i]) + 1 if self.model_modes else None,
                   "positions_m": [num(x) for x in self.positions_m[i]],
                   **{p: [num(v) for v in self.part(p)[i]] for p in PARTS}, "total": [num(v) for v in total[i]]}
            if self.model_form_by_swap:
                row["model_form_swaps"] = _named_rows(self.model_form_swaps, self.model_form_by_swap[i])
            if self.geometry_by_path:
                row["geometry_paths"] = _named_rows(self.geometry_paths, self.geometry_by_path[i])
            if self.model_terms:
                row["model_terms"] = _named_rows(self.model_term_names, self.model_terms[i])
            modes.append(row)
        return {
            "parts": list(PARTS),
            "units": "each mode's amplitude scale (as the shapes file gives it)",
            "modes": modes,
            "repeatability_pct": num(self.repeatability_pct),
            "repeatability_of": "the mode's largest |amplitude| over its stations",
            "model_form_swaps": list(self.model_form_swaps),
            "geometry_paths": list(self.geometry_paths),
            "normalising_station": "every part 0, no residual row (amplitude_std 0: docs/formats.md section 3)",
            "combination": "total per station: root-sum-square of the parts (= sqrt of the covariance's diagonal)",
            "noise_structure": NOISE_STRUCTURE,
            "model_term_names": list(self.model_term_names),
            "notes": list(self.notes),
        }


def _named_rows(names: tuple[str, ...], rows: np.ndarray) -> dict[str, list]:
    return {n: [finite_or_none(v) for v in r] for n, r in zip(names, rows)}
