"""Predictive draws and bands of a rotor's frequencies from a population's posterior draws.

For each posterior draw ``phi_s = (a, b, log tau, log sigma_model)``:
``z ~ N(a + b . x, tau^2)`` (a new rotor of the population), geometry
``delta ~ N(0, I)`` through the rotor's surrogate, then a model error and a
measurement error, ``log f = mu(z) + J(z) delta + C(z) delta^2 / 2 + bias + N(0, sigma_model^2 + s^2)``
(``bias``: the product line's mode-wise discrepancy, where calibrated; modes beyond those calibrated get none):
what a test of that rotor would measure. ``s`` is the measurement's relative
uncertainty (default :data:`rotor_id.fit.noise.DEFAULT_RELATIVE_STD`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..fit.noise import DEFAULT_RELATIVE_STD
from .table import RotorTable

__all__ = ["Prediction", "predictive_draws", "summarise", "predict_rotor", "QUANTILES"]

#: z step of the geometry Jacobian in a prediction (two decades of Kc/E_core): J is smooth in z, and
#: the rebuilt rotors' solves are most of a prediction's time. Measured on 355IIP(B) with the paper
#: nuisances: against a 1-decade step the medians moved < 0.1 % and the 95 % bands < 0.3 %; 1.5 -> 1.1 s
#: under load 10.
PREDICT_JAC_STEP = 2.0
#: z step and refinement tolerance of a prediction's table: the predictive bands are several per cent
#: wide, so 0.5 decade and 0.2 % (log f) at the midpoints are ample and halve the solves.
PREDICT_Z_STEP = 0.5
PREDICT_REFINE_TOLERANCE = 2e-3
#: One round of halving only: each round costs a solve per cell.
PREDICT_REFINE_ROUNDS = 1
#: Quantiles reported: median, 50 % band, 95 % band.
QUANTILES = (0.025, 0.25, 0.5, 0.75, 0.975)


@dataclass(frozen=True)
class Prediction:
    """Predicted frequencies of one rotor, Hz, shape (n_modes,) each.

    Attributes
    ----------
    rotor: its name.
    median_hz: predictive median.
    band50_hz, band95_hz: (lower, upper) of the central 50 % and 95 % predictive intervals.
    """

    rotor: str
    median_hz: np.ndarray
    band50_hz: tuple[np.ndarray, np.ndarray]
    band95_hz: tuple[np.ndarray, np.ndarray]

    def to_dict(self) -> dict:
        return {
            "rotor": self.rotor,
            "frequencies_hz": self.median_hz.tolist(),
            "band50_hz": [list(x) for x in zip(self.band50_hz[0].tolist(), self.band50_hz[1].tolist())],
            "band95_hz": [list(x) for x in zip(self.band95_hz[0].tolist(), self.band95_hz[1].tolist())],
        }


def predictive_draws(
    table: RotorTable,
    phi_draws: np.ndarray,
    *,
    covariates_std=(),
    n_modes: int | None = None,
    relative_std: float | np.ndarray = DEFAULT_RELATIVE_STD,
    seed: int = 0,
) -> np.ndarray:
    """Draws of log f, shape (S, n_modes), one per row of ``phi_draws`` (S, P) (layout of ``FleetData.parameter_names``)."""
    phi = np.atleast_2d(phi_draws)
    rng = np.random.default_rng(seed)
    c = len(covariates_std)
    m = table.n_modes if n_modes is None else n_modes
    mean = phi[:, 0] + (phi[:, 1 : 1 + c] @ np.asarray(covariates_std, float) if c else 0.0)
    tau, sm = np.exp(phi[:, 1 + c]), np.exp(phi[:, 2 + c])
    z = mean + tau * rng.standard_normal(mean.size)
    logf = table.log_frequencies(z)[:, :m]
    if table.jac.shape[2]:
        delta = rng.standard_normal((mean.size, table.jac.shape[2]))
        logf = logf + np.einsum("smk,sk->sm", table.jacobian(z)[:, :m, :], delta)
        logf = logf + 0.5 * np.einsum("smk,sk->sm", table.curvature_at(z)[:, :m, :], delta**2)
    nb = min(phi.shape[1] - 3 - c, m)
    if nb > 0:
        logf[:, :nb] = logf[:, :nb] + phi[:, 3 + c : 3 + c + nb]
    noise = np.sqrt(sm[:, None] ** 2 + np.broadcast_to(np.asarray(relative_std, float), (m,))[None, :] ** 2)
    return logf + noise * rng.standard_normal((mean.size, m))


def summarise(rotor: str, log_draws: np.ndarray) -> Prediction:
    """Median and 50 % / 95 % bands of draws of log f (S, m)."""
    q = np.exp(np.quantile(log_draws, QUANTILES, axis=0))
    return Prediction(rotor, q[2], (q[1], q[3]), (q[0], q[4]))


def predict_rotor(geometry, stored, *, n_modes: int | None = None, relative_std: float = DEFAULT_RELATIVE_STD, seed: int = 0, executor=None) -> Prediction:
    """Predict ``geometry.rotor`` from a stored calibration (:class:`~.calibration_json.StoredCalibration`).

    The rotor's surrogate is tabulated only over the z range its population
    draws reach (0.05 % to 99.95 %), which keeps a prediction to a few model builds.
    """
    from .covariates import covariate_values
    from .table import build_table

    m = stored.n_modes if n_modes is None else n_modes
    c = len(stored.covariate_names)
    xs = (np.asarray(covariate_values(geometry.rotor, stored.covariate_names)) - stored.covariate_centre) / stored.covariate_scale if c else np.zeros(0)
    d = stored.draws
    mean = d[:, 0] + (d[:, 1 : 1 + c] @ xs if c else 0.0)
    spread = mean[:, None] + np.exp(d[:, 1 + c])[:, None] * np.array([-3.3, 3.3])[None, :]
    z_range = (float(spread.min()), float(spread.max()))
    table = build_table(geometry, stored.model, m, z_range=z_range, element_length_m=stored.element_length_m, jac_step=PREDICT_JAC_STEP,
                        z_step=PREDICT_Z_STEP, refine_tolerance=PREDICT_REFINE_TOLERANCE,
                        refine_rounds=PREDICT_REFINE_ROUNDS, executor=executor)
    return summarise(geometry.rotor.name, predictive_draws(table, d, covariates_std=xs, n_modes=m, relative_std=relative_std, seed=seed))
