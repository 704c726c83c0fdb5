"""Per-rotor surrogate of the log-frequencies: exact in the core parameter, linear in the geometry.

For one rotor and core model, on a uniform grid of the core coordinate ``z``
(:mod:`.transforms`):

- ``logf[j, i] = log f_i(z_j)`` and its exact slope ``d log f_i / dz`` from
  the FE solve and its exact eigenvalue sensitivities; between grid points a
  cubic Hermite interpolant (values and slopes both exact at the nodes);
  outside the grid the value at the nearer end (a saturated parameter);
- ``jac[j, i, k] = d log f_i / d delta_k`` per standard deviation of
  nuisance ``k``, by central differences of rebuilt rotors at
  ``delta_k = +-1`` (:meth:`GeometryPrior.rebuild` + ``build_model``), linearly
  interpolated in ``z``; ``curvature`` is the second difference (for the
  linearisation check, not used in the likelihood).

So ``log f(z, delta) ~ logf(z) + jac(z) @ delta``. :func:`linearisation_check`
measures how far that is from exact rebuilds at ``+-k_sigma`` and at joint
random draws of all nuisances; :func:`interpolation_check` measures the
Hermite error at grid midpoints.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..modal import refine_modes, solve_modes
from ..modal.sensitivity import frequency_sensitivities
from ..models import build_model
from .geometry import GeometryPrior
from .transforms import CoreTransform, core_transform

__all__ = ["RotorTable", "build_table", "LinearisationCheck", "linearisation_check", "interpolation_check", "Z_STEP", "exact_log_frequencies"]

#: Grid spacing of z: 0.25 decade of E_core / Kc, 0.25 logit unit of pt (interpolation_check measures the error).
Z_STEP = 0.25
#: A cell is halved while its midpoint's Hermite value misses the exact solve by more than this
#: (relative frequency): veering core and shaft modes of the branched model kink the ordered
#: frequencies, 1.4 % midpoint error on 225IIP at the uniform 0.25 step.
REFINE_TOLERANCE = 2e-4
#: Rounds of halving.
REFINE_ROUNDS = 6


@dataclass(frozen=True, eq=False)
class RotorTable:
    """The surrogate of one rotor under one core model (see the module docstring).

    Attributes
    ----------
    rotor: rotor name.
    model: core model name.
    transform: the core parameter's coordinate.
    z: grid, shape (n_z,), ascending: uniform at :data:`Z_STEP`, halved where the Hermite
        interpolant missed an exact midpoint solve by more than :data:`REFINE_TOLERANCE`.
    logf: log of the frequencies (Hz) at the nominal geometry, shape (n_z, n_modes).
    dlogf_dz: exact slope, shape (n_z, n_modes).
    jac: d log f / d delta per nuisance sd, shape (n_z, n_modes, n_nuisances).
    curvature: second central difference per nuisance, shape (n_z, n_modes, n_nuisances).
    nuisances: names of the nuisances, in the order of the last axis.
    """

    rotor: str
    model: str
    transform: CoreTransform
    z: np.ndarray
    logf: np.ndarray
    dlogf_dz: np.ndarray
    jac: np.ndarray
    curvature: np.ndarray
    nuisances: tuple[str, ...]

    @property
    def n_modes(self) -> int:
        return int(self.logf.shape[1])

    def _cell(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        zc = np.clip(np.asarray(z, dtype=float), self.z[0], self.z[-1])
        j = np.clip(np.searchsorted(self.z, zc, side="right") - 1, 0, self.z.size - 2)
        h = self.z[j + 1] - self.z[j]
        return j, (zc - self.z[j]) / h, h

    def log_frequencies(self, z) -> np.ndarray:
        """Hermite-interpolated log f at z, shape (len(z), n_modes); flat outside the grid."""
        j, t, h = self._cell(np.atleast_1d(z))
        t, h = t[:, None], h[:, None]
        h00, h10, h01, h11 = 2 * t**3 - 3 * t**2 + 1, t**3 - 2 * t**2 + t, -2 * t**3 + 3 * t**2, t**3 - t**2
        y0, y1, d0, d1 = self.logf[j], self.logf[j + 1], self.dlogf_dz[j], self.dlogf_dz[j + 1]
        return h00 * y0 + h10 * h * d0 + h01 * y1 + h11 * h * d1

    def jacobian(self, z) -> np.ndarray:
        """d log f / d delta at z, linear in z, shape (len(z), n_modes, n_nuisances)."""
        j, t, _ = self._cell(np.atleast_1d(z))
        t = t[:, None, None]
        return (1.0 - t) * self.jac[j] + t * self.jac[j + 1]

    def curvature_at(self, z) -> np.ndarray:
        """Second central difference per nuisance at z, linear in z, shape (len(z), n_modes, n_nuisances)."""
        j, t, _ = self._cell(np.atleast_1d(z))
        t = t[:, None, None]
        return (1.0 - t) * self.curvature[j] + t * self.curvature[j + 1]

    def frequencies_hz(self, z, delta=None) -> np.ndarray:
        """Surrogate frequencies at z (and standardised geometry ``delta``), shape (len(z), n_modes), Hz."""
        lf = self.log_frequencies(z)
        if delta is not None and self.jac.shape[2]:
            lf = lf + self.jacobian(z) @ np.asarray(delta, dtype=float)
        return np.exp(lf)


def exact_log_frequencies(model, transform: CoreTransform, z: Sequence[float], n_modes: int, *, slope: bool = True
                          ) -> tuple[np.ndarray, np.ndarray | None]:
    """(log f, d log f / dz) of ``model`` at each z, shapes (n_z, n_modes); the value clamped to the bounds.
    ``slope=False``: the log frequencies only (the slope ``None``), without the eigenvalue sensitivities.

    Each point after the first starts from the previous point's modes (:func:`~rotor_id.modal.refine_modes`,
    accepted only with every residual at rounding level and the inertia count confirming the lowest
    modes; else solved from scratch): the same frequencies to rounding at about half a solve's time.
    """
    spec = model.parameters[0]
    logf, slopes = [], []
    modes = None
    for zj in z:
        value = float(np.clip(transform.to_value(zj), spec.lower, spec.upper))
        warm = None if modes is None else refine_modes(model, [value], modes)
        modes = warm if warm is not None else solve_modes(model, [value], n_modes)
        f = modes.frequencies_hz
        logf.append(np.log(f))
        if slope:
            slopes.append(frequency_sensitivities(modes)[:, 0] * transform.dvalue_dz(zj) / f)
    return np.array(logf), (np.array(slopes) if slope else None)


def _z_grid(model, transform: CoreTransform, z_step: float, z_range: tuple[float, float] | None) -> np.ndarray:
    spec = model.parameters[0]
    lo, hi = transform.z_bounds(spec.lower, spec.upper)
    if z_range is not None:  # within the bounds, at least two steps wide
        lo, hi = max(lo, min(z_range[0], hi - 2 * z_step)), min(hi, max(z_range[1], lo + 2 * z_step))
    n = max(2, int(np.ceil((hi - lo) / z_step - 1e-9)) + 1)
    return np.linspace(lo, hi, n)


def _hermite(z, logf, slope, zq):
    j = np.clip(np.searchsorted(z, zq, side="right") - 1, 0, z.size - 2)
    h = (z[j + 1] - z[j])[:, None]
    t = ((zq - z[j]) / (z[j + 1] - z[j]))[:, None]
    return (2 * t**3 - 3 * t**2 + 1) * logf[j] + (t**3 - 2 * t**2 + t) * h * slope[j] + (-2 * t**3 + 3 * t**2) * logf[j + 1] + (t**3 - t**2) * h * slope[j + 1]


def _refined_grid(model, transform, z, n_modes, tolerance: float = REFINE_TOLERANCE, rounds: int = REFINE_ROUNDS):
    """The grid with cells halved where the Hermite midpoint misses the exact solve by more than ``tolerance``.

    Each round tests only the cells the previous round made (the halves of the cells that failed): a cell
    that passed keeps its ends, so its midpoint's test would come out the same again (the solves are
    deterministic). The grid is the one testing every cell every round gives, at fewer solves.
    """
    logf, slope = exact_log_frequencies(model, transform, z, n_modes)
    test = np.ones(z.size - 1, dtype=bool)  # cells (by left node) still to test
    for _ in range(rounds):
        mid = 0.5 * (z[1:] + z[:-1])[test]
        lm, sm = exact_log_frequencies(model, transform, mid, n_modes)
        bad = np.max(np.abs(_hermite(z, logf, slope, mid) - lm), axis=1) > tolerance
        if not bad.any():
            break
        new = np.concatenate([np.zeros(z.size, dtype=bool), np.ones(int(bad.sum()), dtype=bool)])
        z = np.concatenate([z, mid[bad]])
        order = np.argsort(z)
        z, logf, slope = z[order], np.concatenate([logf, lm[bad]])[order], np.concatenate([slope, sm[bad]])[order]
        new = new[order]
        test = new[1:] | new[:-1]  # the two halves of each halved cell
    return z, logf, slope


def _shifted(geometry: GeometryPrior, k: int, step: float, model_name: str, transform, z, n_modes, options) -> np.ndarray:
    delta = np.zeros(geometry.n)
    delta[k] = step
    model = build_model(geometry.rebuild(delta), model_name, **options)
    return exact_log_frequencies(model, transform, z, n_modes, slope=False)[0]


def _pair(args):
    geometry, k, model_name, transform, z, n_modes, options = args
    return tuple(_shifted(geometry, k, s, model_name, transform, z, n_modes, options) for s in (1.0, -1.0))


def _onto(z_coarse: np.ndarray, values: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Linear interpolation of (n_coarse, m) values onto z (n,)."""
    if z_coarse.size == z.size and np.array_equal(z_coarse, z):
        return values
    return np.stack([np.interp(z, z_coarse, values[:, i]) for i in range(values.shape[1])], axis=1)


def build_table(
    geometry: GeometryPrior,
    model_name: str,
    n_modes: int,
    *,
    z_step: float = Z_STEP,
    z_range: tuple[float, float] | None = None,
    element_length_m: float | None = None,
    jac_step: float | None = None,
    refine_tolerance: float = REFINE_TOLERANCE,
    refine_rounds: int = REFINE_ROUNDS,
    executor=None,
) -> RotorTable:
    """The surrogate of ``geometry.rotor`` under ``model_name`` for its lowest ``n_modes`` modes.

    Cost: ``1 + 2 n_nuisances`` model builds, each solved at every grid point.
    ``executor`` (anything with ``map``, e.g. a ``concurrent.futures`` executor)
    spreads the nuisances' rebuilds; default serial. ``jac_step`` solves the
    rebuilt rotors on a coarser uniform z grid of that step only, interpolated
    linearly onto the table's (a prediction's shortcut; default: the table's grid).
    ``refine_tolerance``, ``refine_rounds``: see :data:`REFINE_TOLERANCE`, :data:`REFINE_ROUNDS`.
    """
    options = {} if element_length_m is None else {"element_length_m": element_length_m}
    model = build_model(geometry.rotor, model_name, **options)
    transform = core_transform(model.parameters[0].name)
    z, logf, slope = _refined_grid(model, transform, _z_grid(model, transform, z_step, z_range), n_modes, refine_tolerance, refine_rounds)
    zj = z if jac_step is None else np.linspace(z[0], z[-1], max(2, int(np.ceil((z[-1] - z[0]) / jac_step)) + 1))
    base = logf if zj is z else exact_log_frequencies(model, transform, zj, n_modes, slope=False)[0]
    jobs = [(geometry, k, model_name, transform, zj, n_modes, options) for k in range(geometry.n)]
    pairs = list((executor.map if executor is not None else map)(_pair, jobs))
    shape = (z.size, n_modes, geometry.n)
    jac, curv = np.zeros(shape), np.zeros(shape)
    for k, (plus, minus) in enumerate(pairs):
        jac[:, :, k] = _onto(zj, 0.5 * (plus - minus), z)
        curv[:, :, k] = _onto(zj, plus + minus - 2.0 * base, z)
    return RotorTable(geometry.rotor.name, model.name, transform, z, logf, slope, jac, curv, geometry.names)


@dataclass(frozen=True)
class LinearisationCheck:
    """The surrogate against exact rebuilds (relative frequency errors, fractions).

    Attributes
    ----------
    rotor, model: what was checked.
    k_sigma: the one-at-a-time deviation checked, in sds.
    per_nuisance_max_error: per nuisance, max |surrogate/exact - 1| over z points, modes and both signs.
    per_nuisance_max_shift: per nuisance, max |exact/nominal - 1|: how much the nuisance moves the frequencies.
    per_nuisance_max_error_quadratic: as ``per_nuisance_max_error`` with the diagonal curvature added
        (``+ curvature delta^2 / 2``: what the likelihood's moment correction and the predictions use).
    joint_max_error: max error over joint draws of all nuisances from their prior (``n_joint`` draws).
    joint_max_error_quadratic: the same with the diagonal curvature.
    joint_max_shift: max |exact/nominal - 1| over those draws.
    n_joint: joint draws checked.
    """

    rotor: str
    model: str
    k_sigma: float
    per_nuisance_max_error: dict[str, float]
    per_nuisance_max_shift: dict[str, float]
    joint_max_error: float
    joint_max_shift: float
    n_joint: int
    per_nuisance_max_error_quadratic: dict[str, float]
    joint_max_error_quadratic: float

    @property
    def max_error(self) -> float:
        return max([self.joint_max_error, *self.per_nuisance_max_error.values()])


def _exact_at(geometry, delta, table: RotorTable, z, element_length_m) -> np.ndarray:
    options = {} if element_length_m is None else {"element_length_m": element_length_m}
    model = build_model(geometry.rebuild(delta), table.model, **options)
    return exact_log_frequencies(model, table.transform, z, table.n_modes, slope=False)[0]


def linearisation_check(
    table: RotorTable,
    geometry: GeometryPrior,
    z_points: Sequence[float],
    *,
    k_sigma: float = 2.0,
    n_joint: int = 4,
    seed: int = 0,
    element_length_m: float | None = None,
) -> LinearisationCheck:
    """Compare the linear surrogate with exact rebuilds at ``+-k_sigma`` (one nuisance at a time) and at joint draws."""
    z = np.asarray(z_points, dtype=float)
    nominal, jac, curv = table.log_frequencies(z), table.jacobian(z), table.curvature_at(z)

    def misses(delta):
        exact = _exact_at(geometry, delta, table, z, element_length_m)
        linear = nominal + jac @ delta
        quadratic = linear + 0.5 * curv @ delta**2
        return tuple(float(np.max(np.abs(np.expm1(x - exact)))) for x in (linear, quadratic, nominal))

    err, quad, shift = {}, {}, {}
    for k, name in enumerate(table.nuisances):
        rows = []
        for sign in (1.0, -1.0):
            delta = np.zeros(geometry.n)
            delta[k] = sign * k_sigma
            rows.append(misses(delta))
        err[name], quad[name], shift[name] = (max(r[i] for r in rows) for i in range(3))
    rng = np.random.default_rng(seed)
    joint = [misses(rng.standard_normal(geometry.n)) for _ in range(n_joint if geometry.n else 0)] or [(0.0, 0.0, 0.0)]
    je, jq, js = (max(r[i] for r in joint) for i in range(3))
    return LinearisationCheck(table.rotor, table.model, k_sigma, err, shift, je, js, n_joint if geometry.n else 0, quad, jq)


def interpolation_check(table: RotorTable, geometry: GeometryPrior, *, element_length_m: float | None = None) -> float:
    """Max |Hermite/exact - 1| of the nominal frequencies at the grid midpoints (a fraction)."""
    mid = 0.5 * (table.z[1:] + table.z[:-1])
    exact = _exact_at(geometry, np.zeros(geometry.n), table, mid, element_length_m)
    return float(np.max(np.abs(np.expm1(table.log_frequencies(mid) - exact))))
