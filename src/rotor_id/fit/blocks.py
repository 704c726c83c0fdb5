"""Residual blocks: the pieces a fit's weighted residual vector is stacked from.

A block maps the fit variables ``u`` (shape (k,); log10 for log-scale
parameters, see :mod:`rotor_id.fit.evaluation`) to weighted residuals
``residual(u)`` (shape (size,), dimensionless: in standard uncertainties) and
their Jacobian ``jacobian(u)`` (shape (size, k)). The engine
(:mod:`rotor_id.fit.engine`) only stacks blocks; it never knows what they
measure. Every block that needs modes gets them from a
:class:`~rotor_id.fit.evaluation.ModalEvaluator`, which solves each model
once per point and caches the solve, so a residual-then-Jacobian request, or
two blocks on the same model (frequencies and shapes of one rotor), cost one
eigen-solve per model per point.

Adding a block (e.g. mode-shape residuals): write a frozen dataclass with
``name``, ``size``, ``evaluator``, ``residual(u)`` and ``jacobian(u)`` that
takes its modes from ``evaluator.modes(u)`` (the chain factors of the fit
variables are ``evaluator.chain(u)``, the varied parameters' model indices
``evaluator.indices``), and pass it to
:class:`~rotor_id.fit.engine.FitProblem` beside the frequency block.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from ..errors import RepeatedEigenvalueError
from .evaluation import ModalEvaluator
from ..modal.shapes import ShapeResidual, residual_stations, shape_residuals

__all__ = ["ResidualBlock", "FrequencyBlock", "ShapeBlock", "REPEATED_FD_STEP"]

#: Central-difference step in the fit variables (log10 for log-scale parameters) of a shape
#: block's Jacobian where two modes are repeated (Nelson undefined): 1e-6 decades of Kc.
REPEATED_FD_STEP = 1e-6


@runtime_checkable
class ResidualBlock(Protocol):
    """What the engine needs of a block (see the module docstring)."""

    name: str
    evaluator: ModalEvaluator

    @property
    def size(self) -> int: ...

    def residual(self, u: np.ndarray) -> np.ndarray: ...

    def jacobian(self, u: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True, eq=False)
class FrequencyBlock:
    """Weighted frequency residuals of one rotor: ``(f_model[model_modes] - measured_hz) / sigma_hz``.

    ``model_modes[i]`` is the 0-based elastic model mode paired with measured mode ``i``;
    ``measured_hz`` and ``sigma_hz`` have shape (n,), Hz; ``labels`` the measured mode labels.
    """

    name: str
    evaluator: ModalEvaluator
    measured_hz: np.ndarray
    sigma_hz: np.ndarray
    model_modes: tuple[int, ...]
    labels: tuple[int, ...] = ()
    pairer: object | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "_idx", np.asarray(self.model_modes, dtype=int))

    def index(self, u: np.ndarray) -> np.ndarray:
        """The paired model modes at ``u``: ``model_modes``, or the ``pairer``'s (``.model_modes(u)``,
        e.g. :class:`~rotor_id.modal.shapes.pairing.MacTracker`, re-pairing by MAC at every point)."""
        return self._idx if self.pairer is None else np.asarray(self.pairer.model_modes(u), dtype=int)

    @property
    def size(self) -> int:
        return int(self.measured_hz.size)

    def model_hz(self, u: np.ndarray) -> np.ndarray:
        """Paired model frequencies at ``u``, shape (n,), Hz."""
        return self.evaluator.frequencies(u)[self.index(u)]

    def residual(self, u: np.ndarray) -> np.ndarray:
        return (self.model_hz(u) - self.measured_hz) / self.sigma_hz

    def jacobian(self, u: np.ndarray) -> np.ndarray:
        return self.evaluator.jacobian(u)[self.index(u)] / self.sigma_hz[:, None]

    def relative_errors(self, u: np.ndarray) -> np.ndarray:
        """(model - measured) / measured per mode, shape (n,) (a fraction, not percent)."""
        return (self.model_hz(u) - self.measured_hz) / self.measured_hz

    def relative_error_jacobian(self, u: np.ndarray) -> np.ndarray:
        """d relative_errors / d u, shape (n, k)."""
        return self.evaluator.jacobian(u)[self.index(u)] / self.measured_hz[:, None]


@dataclass(frozen=True, eq=False)
class ShapeBlock:
    """Weighted mode-shape residuals of one rotor (:func:`rotor_id.modal.shapes.residual.shape_residuals`).

    ``shapes``: the measured shapes; ``pairing``: measured label -> 0-based elastic model mode;
    ``sigma``: measured label -> amplitude standard uncertainties per station, or their covariance
    over the stations (:class:`~rotor_id.modal.shapes.StationCovariance`: the residual whitened by its
    Cholesky factor, :func:`~rotor_id.modal.shapes.residual.mode_shape_residual`); ``pairer``
    (optional, e.g. :class:`~rotor_id.modal.shapes.pairing.MacTracker`): re-pairs at every ``u``
    (``.shape_map(u)``) instead of the fixed ``pairing``. The modes come
    from ``evaluator`` (shared with the rotor's :class:`FrequencyBlock`: no second eigen-solve);
    the Jacobian is the exact one (Nelson's eigenvector derivatives) in the fit variables.
    The last point's residual and Jacobian are cached.
    """

    name: str
    evaluator: ModalEvaluator
    shapes: object
    pairing: dict
    sigma: dict
    pairer: object | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "_cache", {})

    def _at(self, u: np.ndarray, with_jacobian: bool) -> ShapeResidual:
        key = (tuple(float(x) for x in u), with_jacobian)
        cache = self._cache
        hit = cache.get(key) or (cache.get((key[0], True)) if not with_jacobian else None)
        if hit is None:
            pairing = self.pairing if self.pairer is None else self.pairer.shape_map(u)
            hit = shape_residuals(self.evaluator.modes(u), self.shapes, pairing, self.sigma, jacobian=with_jacobian,
                                  parameters=self.evaluator.indices, stations=self.evaluator.stations)
            cache.clear()
            cache[key] = hit
        return hit

    @property
    def size(self) -> int:
        """Residual rows: every station of each paired mode but one whose sigma is 0 (the normalising
        station, left out by :func:`~rotor_id.modal.shapes.residual.mode_shape_residual`)."""
        return int(sum(np.count_nonzero(residual_stations(self.sigma[lab]))
                       for lab in self.shapes.labels if lab in self.pairing))

    @property
    def nuisance(self) -> int:
        """One fitted scale per mode used: off the fit's degrees of freedom."""
        return sum(1 for lab in self.shapes.labels if lab in self.pairing)

    def at(self, u: np.ndarray) -> ShapeResidual:
        """The full :class:`~rotor_id.modal.shapes.residual.ShapeResidual` at ``u`` (MAC and scale per mode)."""
        return self._at(u, False)

    def residual(self, u: np.ndarray) -> np.ndarray:
        return self._at(u, False).residual

    def jacobian(self, u: np.ndarray) -> np.ndarray:
        """Exact (Nelson); where two solved modes are (nearly) repeated, as at a crossing, the
        eigenvector derivatives are undefined and central differences of :data:`REPEATED_FD_STEP`
        in the fit variables are used instead (the residual there follows the MAC pairing)."""
        try:
            jac = self._at(u, True).jacobian  # per SI unit of each varied parameter (the evaluator's indices)
        except RepeatedEigenvalueError:
            return self._central_differences(np.asarray(u, float))
        return jac * self.evaluator.chain(u)[None, :]

    def _central_differences(self, u: np.ndarray) -> np.ndarray:
        cols = []
        for j in range(u.size):
            step = np.zeros(u.size)
            step[j] = REPEATED_FD_STEP
            cols.append((self.residual(u + step) - self.residual(u - step)) / (2.0 * REPEATED_FD_STEP))
        return np.column_stack(cols)
