"""The covariance of one measured mode's amplitudes over its stations, and its whitening.

A per-station sigma treats every station's error as independent. A model's own error in a shape
(the mesh's, an idealisation's, a drawing's tolerance) is not: it is one smooth curve along the
stations, the same in every test, and counted as independent at ``n`` stations it averages down by
about ``sqrt(n)``. :class:`StationCovariance` carries it as it is, per mode::

    C = diag(s_j^2) + sum_k d_k d_k^T

``s_j`` (n_stations,) the independent standard uncertainties (the identification's
``amplitude_std`` and the test-to-test floor, root-sum-square), ``d_k`` (n_stations,) each model
term's **signed** station vector in the amplitudes' own scale (rank one each: the term is a bias of
unknown size along a known curve, one standard uncertainty ``d_k``). ``diag(C)`` is the
root-sum-square per station of every part, so :attr:`StationCovariance.sigma` is the per-station
total a diagonal sigma would be.

The residual is whitened by the lower Cholesky factor ``L`` of ``C`` (``C = L L^T``) over the
stations with a residual row (all but the normalising station, ``s_j = 0``: docs/formats.md
section 3, where every term is 0 too): ``r = L^-1 (a - c phi)``, so ``r^T r = (a - c phi)^T C^-1
(a - c phi)``. A diagonal sigma is the case ``L = diag(s)``. The diagonal is positive wherever a row
exists, so ``C`` is positive definite however many terms are rank-deficient; its condition number
is checked (:data:`MAX_CONDITION`).

>>> cov = StationCovariance(np.array([0.1, 0.1, 0.0]), np.array([[0.3, -0.3, 0.0]]))
>>> r = np.array([0.3, -0.3, 0.0])            # exactly along the term
>>> w = cov.whiten(r)
>>> round(float(w @ w), 6)                     # d^T C^-1 d = delta / (1 + delta), delta = 18
0.947368
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ...errors import InputError, ModelError

__all__ = ["MAX_CONDITION", "StationCovariance", "covariance_sigma"]

#: Refused above this condition number of ``C`` (2-norm): its Cholesky solves would lose more than
#: about 12 of the 16 digits. With a positive diagonal it is at most ``1 + sum_k |d_k|^2 / min s^2``.
MAX_CONDITION = 1e12


@dataclass(frozen=True, eq=False)
class StationCovariance:
    """The covariance ``C`` of one mode's amplitudes over its stations (module docstring).

    ``independent_std`` (n_stations,): the independent standard uncertainty per station, in the
    mode's amplitude scale, 0 exactly at the normalising station; ``terms`` (n_terms, n_stations):
    the signed rank-one terms (0 at the normalising station); ``names`` (n_terms,): what each term is
    (e.g. ``"discretisation"``, ``"model_form:shear_formula"``, ``"geometry:core.mass_kg"``).
    """

    independent_std: np.ndarray
    terms: np.ndarray
    names: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        s = np.asarray(self.independent_std, float)
        d = np.asarray(self.terms, float)
        d = d.reshape(0, s.size) if d.size == 0 and s.ndim == 1 else d
        if s.ndim != 1 or d.ndim != 2 or d.shape[1] != s.size or not (np.all(np.isfinite(s)) and np.all(s >= 0)
                                                                       and np.all(np.isfinite(d))):
            raise InputError(f"a station covariance needs finite independent sigmas >= 0 (n_stations,) and finite "
                             f"terms (n_terms, n_stations); got {s.shape} and {np.shape(self.terms)}", field="shape_sigma")
        if self.names and len(self.names) != d.shape[0]:
            raise InputError(f"{d.shape[0]} covariance terms but {len(self.names)} names", field="shape_sigma")
        rows = s > 0
        if np.any(d[:, ~rows] != 0):
            raise InputError("a covariance term is non-zero at the normalising station (independent sigma 0), which "
                             "has no residual row", field="shape_sigma")
        kept = d[:, rows]
        c = np.diag(s[rows] ** 2) + kept.T @ kept
        condition = float(np.linalg.cond(c)) if c.size else 1.0
        if not condition <= MAX_CONDITION:
            raise ModelError(f"the shapes' covariance is ill-conditioned (condition number {condition:.3g} > "
                             f"{MAX_CONDITION:g}): an independent sigma is too small against the model's terms")
        factor = np.linalg.cholesky(c) if c.size else c
        # L^-1 once (triangular, n_rows <= ~50): every whitening is then one product, not a solve
        inverse = (scipy.linalg.solve_triangular(factor, np.eye(factor.shape[0]), lower=True, check_finite=False)
                   if c.size else c)
        for name, value in (("independent_std", s), ("terms", d), ("_rows", rows), ("_matrix", c),
                            ("_inverse_factor", inverse), ("condition", condition)):
            object.__setattr__(self, name, value)

    @property
    def rows(self) -> np.ndarray:
        """The stations with a residual row (all but the normalising station), boolean (n_stations,)."""
        return self._rows

    @property
    def sigma(self) -> np.ndarray:
        """``sqrt(diag(C))`` per station (n_stations,): the root-sum-square of every part, 0 at the
        normalising station."""
        return np.sqrt(self.independent_std**2 + np.sum(self.terms**2, axis=0))

    @property
    def matrix(self) -> np.ndarray:
        """``C`` over the residual rows, (n_rows, n_rows)."""
        return self._matrix

    def whiten(self, x: np.ndarray) -> np.ndarray:
        """``L^-1 x[rows]``: ``x`` (n_stations,) or (n_stations, k) over every station, the result over
        the residual rows, (n_rows,) or (n_rows, k)."""
        kept = np.asarray(x, float)[self._rows]
        return self._inverse_factor @ kept if kept.shape[0] else kept


def covariance_sigma(sigma: np.ndarray | StationCovariance) -> np.ndarray:
    """The per-station sigma (n_stations,) of a diagonal sigma or a :class:`StationCovariance`."""
    return sigma.sigma if isinstance(sigma, StationCovariance) else np.asarray(sigma, float)
