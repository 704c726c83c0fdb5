"""Which model mode is each measured mode? A test of pairings by frequency ratios over the core parameter and the geometry.

A rotor's measured frequencies ``f_1 < f_2 < ...`` are paired with model modes ``(i, j, k, ...)``, one per
measured mode, ``0`` for a measured mode set aside; the fleet calibration pairs by order, ``(1, 2, 3[, 4])``.
Alternatives the beam model lacks or mislabels show as other pairings: a model mode the test did not see
(``(1, 2, 4[, 5])``: measured mode 3 is the model's fourth, e.g. the branched core on its layer), a measured
mode the model does not have (a non-bending, suspension or other-plane mode among the measured ones: set
aside, ``(1, 2, 0, 3)``; or a model mode skipped the other way, ``(2, 3, 4)``, when the model has a mode
below the measured first).

The statistic uses the ratios of consecutive paired frequencies, ``log(f_b / f_a)``: they do not move with an
overall stiffness or mass scale (the shaft steel's modulus, the density), the free choices a rescaling would
fix. For each pairing of ``n`` used measured modes, over the core coordinate ``z`` on the rotor's surrogate
(:mod:`.table`; geometry linear, :class:`~.geometry.GeometryPrior` nuisances ``N(0, I)``)

    d2(z) = e(z)^T C(z)^-1 e(z),  e = measured log ratios - model log ratios,
    C = D J J^T D^T + s^2 D D^T + sigma_model^2 D D^T,

minimised over ``z`` and referred to chi-square with ``n - 2`` degrees of freedom (``n - 1`` ratios, ``z``
fitted; a pairing of fewer than three used modes cannot be tested). ``sigma_model = 0`` asks whether the
beam model can hold the ratios exactly up to geometry and noise; a positive ``sigma_model`` (e.g. the fleet
calibration's) how the pairing fares once the model is allowed that relative error per frequency. Strength:
a p-value per pairing, and, between pairings of the same used modes, the difference of ``d2`` (a likelihood
ratio ``exp(-delta d2 / 2)``, same dimension).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
from scipy.stats import chi2

from ..errors import InputError
from .table import RotorTable

__all__ = ["PairingTest", "pairing_tests", "pairings_for", "PAIRINGS", "PAIRINGS_4", "N_Z"]

#: Pairings of the first three measured modes with model modes (1-based).
PAIRINGS = ((1, 2, 3), (1, 2, 4), (1, 3, 4), (2, 3, 4))
#: Pairings of four measured modes: by order; a model mode unseen below measured 3 or between 3 and 4;
#: measured 3 or 4 set aside (0: not a mode of the beam model); a model mode below measured 1.
PAIRINGS_4 = ((1, 2, 3, 4), (1, 2, 4, 5), (1, 2, 3, 5), (1, 2, 0, 3), (1, 2, 3, 0), (2, 3, 4, 5))
#: z points of the minimisation (the surrogate's Hermite interpolant between its nodes).
N_Z = 2000


def pairings_for(n_measured: int) -> tuple[tuple[int, ...], ...]:
    """The default pairings for ``n_measured`` measured modes (3 or 4)."""
    if n_measured == 3:
        return PAIRINGS
    if n_measured == 4:
        return PAIRINGS_4
    raise InputError(f"default pairings exist for three or four measured modes, got {n_measured}", field="frequencies_hz")


def _diff(n: int) -> np.ndarray:
    """The (n - 1, n) operator of consecutive differences."""
    return np.eye(n)[1:] - np.eye(n)[:-1]


@dataclass(frozen=True)
class PairingTest:
    """One pairing on one rotor.

    Attributes
    ----------
    pairing: the model mode (1-based) of each measured mode, 0 for one set aside.
    d2: the minimised statistic; dof: its degrees of freedom (used modes - 2); p_value: its chi-square(dof) upper tail.
    z_best: the core coordinate at the minimum.
    model_ratios, measured_ratios: consecutive ratios of the used modes, of the model at ``z_best`` (nominal geometry) and measured.
    """

    pairing: tuple[int, ...]
    d2: float
    p_value: float
    z_best: float
    model_ratios: tuple[float, ...]
    measured_ratios: tuple[float, ...]
    dof: int = 1


def pairing_tests(table: RotorTable, frequencies_hz, *, relative_std=0.01, sigma_model: float = 0.0,
                  pairings: Sequence[tuple[int, ...]] | None = None) -> tuple[PairingTest, ...]:  # fmt: skip
    """Test each pairing of the measured frequencies (see the module docstring).

    ``frequencies_hz``: ascending, shape (m,); each pairing has ``m`` entries (default :func:`pairings_for`);
    ``relative_std``: the measurement's relative standard uncertainty, a scalar or shape (m,).
    """
    f = np.asarray(frequencies_hz, dtype=float)
    pairings = pairings_for(f.size) if pairings is None else tuple(tuple(int(i) for i in p) for p in pairings)
    if f.size < 3:
        raise InputError(f"{table.rotor}: a pairing test needs three measured modes, got {f.size}", field="frequencies_hz")
    if any(len(p) != f.size for p in pairings):
        raise InputError(f"{table.rotor}: each pairing must name a model mode (or 0) for each of the {f.size} measured modes", field="pairings")
    if max(max(p) for p in pairings) > table.n_modes:
        raise InputError(f"{table.rotor}: the table has {table.n_modes} model modes; a pairing names more", field="pairings")
    rel = np.broadcast_to(np.asarray(relative_std, dtype=float), f.shape)
    zq = np.linspace(table.z[0], table.z[-1], N_Z)
    logf, jac = table.log_frequencies(zq), table.jacobian(zq)
    out = []
    for p in pairings:
        used = [j for j, i in enumerate(p) if i > 0]
        idx = [p[j] - 1 for j in used]
        if len(used) < 3 or sorted(idx) != idx or len(set(idx)) != len(idx):
            raise InputError(f"{table.rotor}: pairing {p} must pair at least three measured modes with distinct, ascending model modes", field="pairings")
        d = _diff(len(used))
        y = d @ np.log(f[used])
        noise = d @ np.diag(rel[used] ** 2 + sigma_model**2) @ d.T
        e = y[None, :] - logf[:, idx] @ d.T
        jr = np.einsum("ij,qjk->qik", d, jac[:, idx, :])
        cov = jr @ jr.transpose(0, 2, 1) + noise[None]
        d2 = np.einsum("qi,qij,qj->q", e, np.linalg.inv(cov), e)
        k = int(np.argmin(d2))
        dof = len(used) - 2
        out.append(PairingTest(tuple(p), float(d2[k]), float(chi2.sf(d2[k], dof)), float(zq[k]),
                               tuple(float(x) for x in np.exp(logf[k, idx] @ d.T)), tuple(float(x) for x in np.exp(y)), dof))  # fmt: skip
    return tuple(out)
