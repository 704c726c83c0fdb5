"""Evaluating a model inside a fit: cached eigen-solves, fit variables, counting.

A fit works on *fit variables* ``u``: the parameter itself, or its base-10
logarithm for parameters that span decades (``ParameterSpec.log_scale``; the spec owns the map, :meth:`~rotor_id.parameter.ParameterSpec.to_internal`).
:class:`ModalEvaluator` maps ``u`` to parameter values, solves the model once
per distinct point (frequencies and exact sensitivities come from the same
solve), and counts the solves in ``evaluations``.

A point close to one already solved is solved *warm*
(:func:`rotor_id.modal.warm.refine_modes`: Rayleigh-quotient iteration from that
point's shapes, about half a dense solve's time) when every frequency's first-order
change predicted from that point's exact sensitivities is small against the mode's
separation from its neighbours (:data:`WARM_START_SHIFT`) and the step is a small part
of the range (:data:`WARM_START_MAX_STEP`). With one fit variable and solved points on
either side it starts instead from the union of the shapes at the nearest one on each side
(an interpolating subspace: fewer rounds than either alone; on the 27 paper fits the first
interior point, between the two bounds, was accepted from it in 26 of 27). The warm solve checks its own result (residuals, an inertia count) and a
refused one falls back to the dense solve. The two
agree to rounding in the eigenvalues and to about 1e-8 in the shapes and sensitivities,
so a fit's result depends on its sequence of points only at that level (deterministic:
the same fit gives the same result). ``warm_solves`` counts the solves done warm. With a
:class:`~rotor_id.modal.solve_cache.SolveCache` (``solve_cache=``) every solve is from scratch, a
function of the parameter values alone, taken from the cache when an evaluator sharing it solved
the same model there.

What an evaluator keeps: its own ``_cache`` (fit-variable point -> (modes, Jacobian in the fit
variables or ``None``), the last ``cache_size`` points used, the oldest dropped first; read by the
warm start), never shared; and the ``solve_cache`` it was given, shared with whoever holds it.
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Sequence

import numpy as np

from ..errors import InputError
from ..models.base import FEModel
from ..parameter import ParameterSpec
from ..modal.eigen import ModalResult, solve_modes
from ..modal.sensitivity import frequency_sensitivities
from ..modal.solve_cache import SolveCache
from ..modal.stations import StationStore
from ..modal.warm import refine_modes

__all__ = ["ModalEvaluator", "WARM_START_SHIFT", "WARM_START_MAX_STEP"]

#: A point is solved warm from a solved one when the first-order frequency change |df_i/du . du|
#: is at most this fraction of mode i's distance to its nearest neighbour (0 Hz for the first)
WARM_START_SHIFT = 0.5
#: ... and the step in every fit variable at most this fraction of its range: the first-order
#: prediction from a bound where the frequencies are flat (E_core = 1e7 Pa: the core adds nothing)
#: says nothing of the other bound (measured: every such attempt refused, 0.6-0.8 ms lost each).
WARM_START_MAX_STEP = 0.3


class ModalEvaluator:
    """Solves ``model`` for the lowest ``n_modes`` elastic modes at fit-variable points.

    ``varied`` names the parameters the fit varies (default: all); the others
    stay at ``fixed_values`` (default: the model's defaults). ``evaluations``
    counts eigen-solves; a small cache makes a value-then-Jacobian request at
    the same point cost one solve. ``warm=False``: every solve from scratch (see the
    module docstring; the calibrations across rotors, whose tasks share solves).

    ``solve_cache``: a :class:`~rotor_id.modal.solve_cache.SolveCache` shared with other
    evaluators (batches whose tasks solve the same rotors at the same points: the leave-one-out
    calibrations evaluate every rotor at the same bounds and grid points). Every solve is then
    from scratch and taken from the cache when there (its sensitivities too); a solve taken from
    it still counts in ``evaluations`` (the solves the fit asked for), so results and counts are
    the same with or without it.

    ``stations``: a :class:`~rotor_id.modal.stations.StationStore` of this evaluator's own, the station
    matrices at its last points, which its shape block and MAC pairing take (each built once per point).
    """

    def __init__(
        self,
        model: FEModel,
        n_modes: int,
        varied: Sequence[str] | None = None,
        fixed_values: dict[str, float] | None = None,
        cache_size: int = 64,
        *,
        warm: bool = True,
        solve_cache: SolveCache | None = None,
    ):
        if solve_cache is not None and not isinstance(solve_cache, SolveCache):
            raise InputError(f"solve_cache must be a SolveCache or None, got {type(solve_cache).__name__}",
                             field="solve_cache")
        self.model = model
        self.solve_cache = solve_cache
        self.warm = bool(warm)
        self.n_modes = int(n_modes)
        names = model.parameter_names
        self.varied = tuple(names if varied is None else varied)
        unknown = [v for v in self.varied if v not in names] + [k for k in (fixed_values or {}) if k not in names]
        if unknown:
            raise InputError(f"model {model.name!r} has no parameter(s) {unknown}; valid names: {', '.join(names)}")
        self._index = [names.index(v) for v in self.varied]
        base = model.default_values()
        for key, val in (fixed_values or {}).items():
            base[names.index(key)] = val
        self._base = model.check_values(base)
        lo, hi = self.bounds()
        self._span = hi - lo
        self._lower = np.array([s.lower for s in model.parameters])  # the model's bounds (SI), every parameter
        self._upper = np.array([s.upper for s in model.parameters])
        self.evaluations = 0
        self.warm_solves = 0
        self._cache: OrderedDict[tuple[float, ...], tuple[ModalResult, np.ndarray | None]] = OrderedDict()
        self._cache_size = cache_size
        #: the station matrices at the last points (the fit's shape block and its MAC pairing share them)
        self.stations = StationStore()

    @property
    def indices(self) -> tuple[int, ...]:
        """Model parameter index of each varied parameter."""
        return tuple(self._index)

    def chain(self, u: Sequence[float]) -> np.ndarray:
        """d p / d u of each varied parameter at ``u``, shape (n_varied,) (ln 10 x p for log-scale ones)."""
        return np.array([s.scale_gradient(x) for s, x in zip(self.specs, u)])

    @property
    def specs(self) -> tuple[ParameterSpec, ...]:
        return tuple(self.model.parameters[i] for i in self._index)

    def values(self, u: Sequence[float]) -> np.ndarray:
        """Full parameter vector at fit variables ``u``."""
        p = self._base.copy()
        for k, (i, spec) in enumerate(zip(self._index, self.specs)):
            p[i] = spec.from_internal(float(u[k]))
        return p

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of the fit variables."""
        lo, hi = zip(*(s.internal_bounds for s in self.specs))
        return np.array(lo), np.array(hi)

    def _solve(self, u: Sequence[float], with_jacobian: bool) -> tuple[ModalResult, np.ndarray | None]:
        key = tuple(np.asarray(u, dtype=float).ravel().tolist())
        hit = self._cache.get(key)
        if hit is not None and (hit[1] is not None or not with_jacobian):
            self._cache.move_to_end(key)
            return hit
        p = np.clip(self.values(u), self._lower, self._upper)
        if hit is None:
            modes = self._solve_at(p, key)
            self.evaluations += 1
        else:
            modes = hit[0]
        jac = None
        if with_jacobian:
            if self.solve_cache is None:
                dfdp = frequency_sensitivities(modes)[:, self._index]
            else:
                dfdp = self.solve_cache.sensitivities(self.model, p, self.n_modes)[:, self._index]
            jac = dfdp * self.chain(u)[None, :]
        self._cache[key] = (modes, jac)
        if len(self._cache) > self._cache_size:
            self._cache.popitem(last=False)
        return modes, jac

    def _solve_at(self, p: np.ndarray, key: tuple[float, ...]) -> ModalResult:
        """The modes at ``p``: from the shared ``solve_cache`` when given (solved there from scratch when
        missing), else warm from a close solved point, else ``solve_modes``."""
        if self.solve_cache is not None:
            return self.solve_cache.modes(self.model, p, self.n_modes)
        start = self._warm_start(key) if self.warm else None
        modes = None if start is None else refine_modes(self.model, p, start)
        if modes is not None:
            self.warm_solves += 1
            return modes
        return solve_modes(self.model, p, self.n_modes)

    def _warm_start(self, key: tuple[float, ...]) -> ModalResult | tuple[ModalResult, ModalResult] | None:
        """Where a warm solve of ``key`` starts (see the module docstring): for one fit variable, the nearest
        solved point on each side where there are such; else the nearest solved point when its predicted
        frequency changes are small; else ``None``."""
        solved = [(other, modes, jac) for other, (modes, jac) in self._cache.items() if jac is not None]
        if not solved:
            return None
        if len(key) == 1:  # plain floats: most fits have one variable
            x = key[0]
            below = [s for s in solved if s[0][0] < x]
            above = [s for s in solved if s[0][0] > x]
            if below and above:
                return max(below, key=lambda s: s[0][0])[1], min(above, key=lambda s: s[0][0])[1]
            other, modes, jac = min(solved, key=lambda s: abs(x - s[0][0]))
        else:
            other, modes, jac = min(solved, key=lambda s: max(abs(a - b) for a, b in zip(key, s[0])))
        step = np.subtract(key, other)
        if np.all(np.abs(step) <= WARM_START_MAX_STEP * self._span):
            gaps = np.diff(modes.frequencies_hz, prepend=0.0)
            gap = np.minimum(gaps, np.append(gaps[1:], gaps[-1]))
            if np.all(np.abs(jac @ step) <= WARM_START_SHIFT * gap):
                return modes
        return None

    def modes(self, u: Sequence[float]) -> ModalResult:
        return self._solve(u, False)[0]

    def frequencies(self, u: Sequence[float]) -> np.ndarray:
        """Model frequencies (n_modes,), Hz."""
        return self._solve(u, False)[0].frequencies_hz

    def jacobian(self, u: Sequence[float]) -> np.ndarray:
        """d f / d u, shape (n_modes, n_varied), Hz per fit-variable unit."""
        return self._solve(u, True)[1]
