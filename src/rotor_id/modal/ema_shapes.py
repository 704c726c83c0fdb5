"""Modal constants (sdypy-EMA's LSFD), real-normalised mode shapes and their standard uncertainties.

For fixed poles, sdypy-EMA's least-squares frequency-domain estimator (LSFD,
complex modal constants, lower and upper residuals, accelerance form) fits
every FRF row. The mode shape along the roving axis (the responses, or the
references of a roving-hammer test) is, for each mode, the first singular
vector of its residue matrix (n_resp, n_ref); with one reference (or one
response) that is the residue column itself.

Real normalisation: the complex shape is rotated to its principal real
direction (sdypy-EMA's ``complex_to_normal_mode``, after Ahmadian, Gladwell
and Ismail: the real vector most correlated with the complex one, found as
the rotation that maximises the norm of the real part), then scaled to
max |amplitude| = 1 with that largest entry positive.

``amplitude_std`` (one reference or one response only): LSFD is linear least
squares, so each residue's covariance is sigma^2 (P^T P)^-1 for the LSFD
regressor P (recovered from sdypy-EMA's own LSFD, see
:func:`_residue_covariance`) and the noise variance sigma^2 of each FRF
estimated from its LSFD residual (per real component, sum of squares /
(2 n_f - n_params)). The variance of the rotated real part follows, divided
by the normalisation scale. The rotation angle and the scale are taken as
exact (first order), and the poles as fixed.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

__all__ = ["ModalConstants", "fit_constants", "real_normalise"]


@dataclass(frozen=True, eq=False)
class ModalConstants:
    """LSFD result for fixed poles.

    ``residues`` (n_rows, n_modes) complex; ``synthesised`` (n_rows, n_f) the
    refitted FRFs (accelerance); ``noise_std`` (n_rows,) the residual noise per
    real component (same unit as the FRFs); ``residue_covariance`` (n_rows,
    n_modes, 2, 2) the covariance of (Re, Im) of each residue, or ``None``.
    """

    residues: np.ndarray
    synthesised: np.ndarray
    noise_std: np.ndarray
    residue_covariance: np.ndarray | None


def _lsfd(poles: np.ndarray, rows: np.ndarray, freq: np.ndarray, band: tuple[int, int]):
    from sdypy.EMA.EMA import LSFD

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return LSFD(poles, rows, freq, True, True, band[0], band[1], "accelerance")


def fit_constants(poles: np.ndarray, rows: np.ndarray, freq: np.ndarray, band: tuple[int, int], *,
                  covariance: bool) -> ModalConstants:
    """Residues of ``poles`` (n_modes,) in ``rows`` (n_rows, n_f), fitted over indices ``band`` = [lo, hi)."""
    poles = np.asarray(poles, dtype=complex)
    A, H_rec, _, _ = _lsfd(poles, rows, freq, band)
    lo, hi = band
    n_par = 2 * poles.size + 4
    resid = rows[:, lo:hi] - H_rec[:, lo:hi]
    dof = max(2 * (hi - lo) - n_par, 1)
    noise = np.sqrt(np.sum(np.abs(resid) ** 2, axis=1) / dof)
    cov = None
    if covariance:
        cov = _residue_covariance(poles, freq, band, noise)
    return ModalConstants(A, H_rec, noise, cov)


def _residue_covariance(poles: np.ndarray, freq: np.ndarray, band: tuple[int, int], noise: np.ndarray) -> np.ndarray:
    """Covariance of (Re, Im) of every residue: (n_rows, n_modes, 2, 2).

    LSFD solves min |P a - y| over the band for a regressor P that depends on
    the poles only. P is recovered from sdypy-EMA's own LSFD: for probe FRFs
    G (random, fixed seed) it returns the parameters a = pinv(P) g and the
    resynthesis P a, so P = (P a) pinv(a) exactly when the probes span the
    parameters. Then Cov(a) = sigma^2 (P^T P)^-1 per FRF row.
    """
    lo, hi = band
    m = poles.size
    n_par = 2 * m + 4
    rng = np.random.default_rng(0)
    probes = rng.standard_normal((n_par + 8, freq.size)) + 1j * rng.standard_normal((n_par + 8, freq.size))
    A, H_rec, LR, UR = _lsfd(poles, probes, freq, band)
    params = np.column_stack([A.real, A.imag, LR.real, LR.imag, UR.real, UR.imag]).T  # (n_par, n_probes)
    fitted = np.vstack([H_rec[:, lo:hi].real.T, H_rec[:, lo:hi].imag.T])  # (2 n_b, n_probes)
    P = fitted @ np.linalg.pinv(params)
    scale = np.linalg.norm(P, axis=0)
    scale[scale == 0] = 1.0
    _, s, vh = np.linalg.svd(P / scale, full_matrices=False)
    C = (vh.T / s**2) @ vh / np.outer(scale, scale)  # (P^T P)^-1
    idx = np.stack([np.arange(m), m + np.arange(m)], axis=1)  # (Re, Im) of each mode
    base = C[idx[:, :, None], idx[:, None, :]]  # (n_modes, 2, 2)
    return noise[:, None, None, None] ** 2 * base[None]


def real_normalise(shape: np.ndarray) -> tuple[np.ndarray, complex]:
    """``(u, c)``: the real-normalised shape u (max |u| = 1, largest entry positive) and c with shape ~ c u.

    ``c`` is complex: u = Re(shape e^{-i arg c}) / |c| is the rotated real part, scaled.
    """
    from sdypy.EMA.normal_modes import complex_to_normal_mode

    shape = np.asarray(shape, dtype=complex)
    if shape.size == 1:
        v = np.array([1.0])
    else:
        v = np.asarray(complex_to_normal_mode(shape[:, None]), dtype=float).reshape(-1)
    alpha = complex(v @ shape)  # shape ~ alpha v (v real, unit norm)
    rotated = np.real(shape * np.exp(-1j * np.angle(alpha)))
    k = int(np.argmax(np.abs(rotated)))
    scale = rotated[k]
    c = complex(scale * np.exp(1j * np.angle(alpha)))
    return rotated / scale, c
