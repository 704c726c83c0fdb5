"""The objective a station set is chosen by: information on the core parameter and power to tell mechanisms apart.

For a set ``S`` of stations the test's weighted residual (the fit's own,
:mod:`rotor_id.modal.shapes.residual`: frequencies over their sigma; per mode the
measured shape minus the model's scaled optimally onto it, over the amplitude
sigma) is linearised at the planning value. Its Jacobian column in the core
parameter's fit variable ``u`` is::

    b = [ df_du / sigma_hz ;  per mode k:  P_k dphi_k / shape_std ]

with ``P_k = I - phi_k phi_k^T / |phi_k|^2`` over ``S`` (the fitted scale takes
the component along the shape). Its **Fisher information** is ``I(S) = b . b``
and the expected standard deviation of ``u`` is ``1 / sqrt(I)`` (of the SI
value ``dp/du`` times that).

Each mechanism ``i`` moves the residual by its secant column ``m_i`` (the same
rows, :class:`~rotor_id.plan.information.Mechanism`). With the base parameter
refitted, the expected likelihood-ratio statistic of the mechanism against the
base (its noncentrality) is ``lambda_i(S) = |(I - Pi_b) m_i|^2`` at the probe
strength. Linear in the strength, the **detection strength** is the fraction
``sqrt(LAMBDA_DETECT / lambda_i)`` of the probe: there the likelihood-ratio test
of one added parameter at the 5 % level (``chi2.ppf(0.95, 1)`` = 3.84) fires in
about half of the tests. Telling ``i`` from ``j``: with ``i`` present at its
reference strength (the one the densest test, every candidate, just detects)
and ``j`` fitted in its place (with the base), the expected statistic left is::

    D_ij(S) = t_i^2 |(I - Pi_[b, m_j]) m_i|^2,      t_i^2 = LAMBDA_DETECT / lambda_i(all candidates).

**The objective** (maximised)::

    J(S) = log I(S) + MECHANISM_WEIGHT x mean_{i != j} log(1 + D_ij(S))
           - AUTOMAC_PENALTY x max(0, max AutoMAC off-diagonal - AUTOMAC_MAX)

the second term at most log(1 + 3.84) = 1.58, of the order of the first's
changes between good and poor layouts; the third keeps the modes
distinguishable by shape where the station count allows (it is 0 once they are).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.special  # not scipy.stats: about 1 s of every plan's start

from ..modal import mac_matrix
from .information import PlanData

__all__ = ["LAMBDA_DETECT", "MECHANISM_WEIGHT", "AUTOMAC_MAX", "AUTOMAC_PENALTY", "Columns", "columns", "automac",
           "fisher_information", "noncentralities", "separation", "reference_strength_sq", "objective"]

#: Noncentrality at which a 1-parameter likelihood-ratio test at 5 % fires in about half of the tests.
LAMBDA_DETECT = float(scipy.special.chdtri(1, 1.0 - 0.95))  # scipy.stats.chi2.ppf(0.95, 1), the same bits
MECHANISM_WEIGHT = 1.0
#: AutoMAC off-diagonals wanted at most this; above it the objective is penalised.
AUTOMAC_MAX = 0.1
AUTOMAC_PENALTY = 10.0


@dataclass(frozen=True, eq=False)
class Columns:
    """The linearised residual at stations ``S``: base column ``b`` (n_rows,) and mechanism columns ``m`` (n_mech, n_rows)."""

    b: np.ndarray
    m: np.ndarray


def _project_out(shapes: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``P_k v_k`` per mode: ``v`` (n_S, n_modes [, extra]) without its component along each mode's shape."""
    norm = np.einsum("sk,sk->k", shapes, shapes)
    if v.ndim == 2:
        return v - shapes * (np.einsum("sk,sk->k", shapes, v) / norm)[None, :]
    return v - shapes[None] * (np.einsum("sk,msk->mk", shapes, v) / norm)[:, None, :]


def columns(data: PlanData, stations: Sequence[int] | None, *, shapes: bool = True) -> Columns:
    """The columns at the candidate indices ``stations`` (``None`` or ``shapes=False``: frequencies only)."""
    fb = data.df_du / data.sigma_hz
    fm = np.array([m.df_hz / data.sigma_hz for m in data.mechanisms]).reshape(len(data.mechanisms), data.n_modes)
    if stations is None or not shapes or len(stations) == 0:
        return Columns(fb, fm)
    idx = np.asarray(list(stations), dtype=int)
    phi = data.shapes[idx]
    sb = _project_out(phi, data.dshapes_du[idx]) / data.shape_std
    if data.mechanisms:
        dm = np.array([m.dshapes[idx] for m in data.mechanisms])
        sm = _project_out(phi, dm) / data.shape_std
    else:
        sm = np.zeros((0,) + phi.shape)
    return Columns(np.concatenate([fb, sb.T.ravel()]),
                   np.concatenate([fm, sm.transpose(0, 2, 1).reshape(len(data.mechanisms), phi.size)], axis=1))


def automac(data: PlanData, stations: Sequence[int]) -> np.ndarray:
    """The AutoMAC of the modes at ``stations``, shape (n_modes, n_modes)."""
    phi = data.shapes[np.asarray(list(stations), dtype=int)]
    return mac_matrix(phi, phi, undefined=0.0)


def fisher_information(cols: Columns) -> float:
    """``I = b . b`` in the fit variable (per unit of u squared)."""
    return float(cols.b @ cols.b)


def _orthogonal(cols: Columns) -> np.ndarray:
    """The mechanism columns with the base column projected out, (n_mech, n_rows)."""
    bb = float(cols.b @ cols.b)
    return cols.m - np.outer(cols.m @ cols.b / bb, cols.b) if bb > 0 else cols.m


def noncentralities(cols: Columns) -> np.ndarray:
    """``lambda_i`` at the probe strength, the base refitted, shape (n_mech,)."""
    mt = _orthogonal(cols)
    return np.einsum("ij,ij->i", mt, mt)


def reference_strength_sq(data: PlanData) -> np.ndarray:
    """``t_i^2``: the squared fraction of the probe that every candidate just detects (0 where nothing does)."""
    lam = noncentralities(columns(data, range(data.candidates_m.size)))
    return np.divide(LAMBDA_DETECT, lam, out=np.zeros_like(lam), where=lam > 1e-300)


def separation(cols: Columns, t_sq: np.ndarray) -> np.ndarray:
    """``D_ij`` (n_mech, n_mech): the statistic left when ``j`` is fitted to ``i`` present at ``t_i``; diagonal 0."""
    mt = _orthogonal(cols)
    g = mt @ mt.T
    d = np.diag(g)
    safe = np.where(d > 1e-300, d, np.inf)
    left = d[:, None] - g**2 / safe[None, :]
    out = t_sq[:, None] * np.maximum(left, 0.0)
    np.fill_diagonal(out, 0.0)
    return out


def objective(data: PlanData, stations: Sequence[int], t_sq: np.ndarray) -> float:
    """``J(S)`` of the module docstring."""
    cols = columns(data, stations)
    info = fisher_information(cols)
    value = np.log(info) if info > 0 else -np.inf
    n = len(data.mechanisms)
    if n > 1:
        mask = ~np.eye(n, dtype=bool) & (t_sq[:, None] > 0)
        if mask.any():
            value += MECHANISM_WEIGHT * float(np.mean(np.log1p(separation(cols, t_sq)[mask])))
    am = automac(data, stations)
    off = am[~np.eye(am.shape[0], dtype=bool)]
    if off.size:
        value -= AUTOMAC_PENALTY * max(0.0, float(off.max()) - AUTOMAC_MAX)
    return float(value)
