"""The probability that a measured frequency lies above the physical ceiling, over a geometry prior.

The ceiling (:mod:`.ceiling`: the core bonded and as stiff as the shaft's steel) bounds every core
model's frequencies on one geometry; a measured frequency above it says the geometry is wrong, not
the core parameter. When the geometry is itself uncertain, one nominal verdict depends on values
nobody measured exactly, so the verdict is given as a probability:

    P_j = E_delta[ Phi((f_j - c_k(j)(delta)) / sigma_j) ],

over standardised nuisances ``delta ~ N(0, I)`` (a rotor file's ``[uncertainty]`` table,
``docs/formats.md`` section 4: each path ``Normal(file value, stated sd)``, or any other prior
whose ``rebuild`` gives the rotor at ``delta``), each draw rebuilt exactly (no linearisation: the
ceiling is far from linear in some choices), with the measured frequency's own standard
uncertainty ``sigma_j`` (Hz, given by the caller). Measured mode ``j`` is compared with ceiling mode
``k(j)`` (``model_modes``, 0-based; by order unless told). Monte Carlo over ``n`` valid draws; each draw's
term lies in [0, 1] with mean ``P``, so its variance is at most ``P (1 - P)`` and the standard error is
reported as that bound, ``sqrt(p (1 - p) / n)`` with ``p = (sum of terms + 0.5) / (n + 1)``: the shrinkage
keeps a side that no draw reached from reading as certain (a sample sd would give 0 there, however few
the draws); at most ``0.5 / sqrt(n)``. Draws whose rebuild is invalid (a value the rotor refuses) are
counted and left out.

The per-rotor computation lives here, below ``fit``, so that ``rotor-id fit`` can report it;
:mod:`rotor_id.fleet.ceiling_prior` calls it with the fleet's geometry priors.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
from scipy.special import ndtr

from ..errors import InputError, ModelError
from ..geometry import Rotor
from ..geometry_prior import uncertainty_geometry
from .ceiling import ceiling_hz

__all__ = ["CeilingProbability", "ceiling_probability_over", "file_ceiling_probability", "N_FILE_CEILING_DRAWS"]

#: Draws of ``rotor-id fit``'s ceiling probability over the file's ``[uncertainty]`` table. Each is one
#: model build and one eigen-solve (about 0.1 s on the shared machine, almost all of it the build), so
#: the draws decide what the probability adds to a fit: benchmarks/bench_fit_ceiling.py measured 40 draws
#: at 62 % of the CLI's time (load 10). Ten keep it to about a third; the Monte Carlo standard error is then
#: at most 0.5 / sqrt(10) = 0.16, and 0.066 where no draw fell on one side (the bound of the module
#: docstring, printed beside each P): ``--ceiling-draws`` asks for more.
N_FILE_CEILING_DRAWS = 10

#: ``rebuild(delta)``: the rotor at standardised nuisance deviations ``delta`` (shape (n,)).
Rebuild = Callable[[np.ndarray], Rotor]


@dataclass(frozen=True)
class CeilingProbability:
    """One rotor's measured frequencies against its ceiling over a geometry prior; arrays shape (m,).

    Attributes
    ----------
    rotor: rotor name.
    source: the prior's source (``"paper"``, ``"uncertainty"`` or ``"none"``: no prior, no probability).
    measured_hz: the measured frequencies; sigma_hz: their standard uncertainties.
    model_modes: the ceiling mode (0-based) each measured mode is compared with.
    nominal_ceiling_hz: the ceiling at the prior means (the file's values).
    ceiling_q_hz: the ceiling's 2.5 %, 50 % and 97.5 % quantiles over the prior, shape (3, m) (NaN without a prior).
    p_above: probability that the measured frequency is above the ceiling (prior and measurement uncertainty).
    p_above_se: its Monte Carlo standard error, the bound of the module docstring (0 when the prior has no nuisance: nothing drawn).
    p_above_geometry_only: the share of valid draws whose ceiling is below the measured value.
    n_draws, n_invalid: draws made, and those whose rebuild was invalid (left out); seed: the generator's seed.
    note: what the reader must know (e.g. that there is no prior), else ``""``.
    """

    rotor: str
    source: str
    measured_hz: np.ndarray
    sigma_hz: np.ndarray
    model_modes: tuple[int, ...]
    nominal_ceiling_hz: np.ndarray
    ceiling_q_hz: np.ndarray
    p_above: np.ndarray
    p_above_se: np.ndarray
    p_above_geometry_only: np.ndarray
    n_draws: int
    n_invalid: int
    seed: int = 0
    note: str = ""

    @property
    def n_valid(self) -> int:
        """Draws that entered the probability."""
        return self.n_draws - self.n_invalid

    @property
    def nominal_above(self) -> np.ndarray:
        """The single nominal verdict: measured above the ceiling at the prior means."""
        return self.measured_hz > self.nominal_ceiling_hz

    def to_dict(self) -> dict:
        """JSON-ready: NaN (no prior) as ``None``."""

        def num(a) -> list:
            return [None if not np.isfinite(x) else float(x) for x in np.asarray(a, dtype=float).ravel()]

        return {
            "rotor": self.rotor, "source": self.source, "measured_hz": num(self.measured_hz), "sigma_hz": num(self.sigma_hz),
            "model_modes": [k + 1 for k in self.model_modes], "nominal_ceiling_hz": num(self.nominal_ceiling_hz),
            "nominal_above": [bool(a) for a in self.nominal_above], "ceiling_q_hz": [num(q) for q in self.ceiling_q_hz],
            "p_above": num(self.p_above), "p_above_se": num(self.p_above_se), "p_above_geometry_only": num(self.p_above_geometry_only),
            "n_draws": self.n_draws, "n_invalid": self.n_invalid, "n_valid": self.n_valid, "seed": self.seed, "note": self.note,
        }  # fmt: skip


def ceiling_probability_over(rotor: Rotor, rebuild: Rebuild, n_nuisances: int, source: str, measured_hz: Sequence[float],
                             sigma_hz: Sequence[float], *, model_modes: Sequence[int] | None = None, n_draws: int,
                             seed: int = 0, element_length_m: float | None = None,
                             nominal_ceiling_hz: Sequence[float] | None = None) -> CeilingProbability:  # fmt: skip
    """``P(measured above ceiling)`` per measured mode over ``delta ~ N(0, I_n)`` (module docstring).

    ``rotor``: at the prior means; ``rebuild``: the rotor at ``delta`` (a ModelError/InputError marks the draw
    invalid); ``n_nuisances = 0``: the nominal ceiling alone, the measurement uncertainty the only one
    (one "draw", exact). ``model_modes`` (0-based, default by order) pairs measured with ceiling modes.
    ``nominal_ceiling_hz``: the ceiling of ``rotor`` if already solved (ascending, at least ``max(model_modes) + 1``).
    """
    f, sigma, modes = _checked(rotor, measured_hz, sigma_hz, model_modes, n_draws)
    n_modes = max(modes) + 1
    nominal = _nominal(rotor, n_modes, element_length_m, nominal_ceiling_hz)[list(modes)]
    rng = np.random.default_rng(seed)
    rows, invalid = [], 0
    for _ in range(n_draws if n_nuisances else 1):
        delta = rng.standard_normal(n_nuisances)
        try:
            rows.append(ceiling_hz(rebuild(delta) if n_nuisances else rotor, n_modes, element_length_m=element_length_m)[list(modes)])
        except (ModelError, InputError):
            invalid += 1
    if not rows:
        raise ModelError(f"{rotor.name}: every one of {n_draws} geometry draws was invalid; no ceiling probability")
    c = np.array(rows)
    terms = ndtr((f[None, :] - c) / sigma[None, :])
    n = len(rows)
    shrunk = (terms.sum(axis=0) + 0.5) / (n + 1.0)
    se = np.sqrt(shrunk * (1.0 - shrunk) / n) if n_nuisances else np.zeros(f.size)
    return CeilingProbability(
        rotor=rotor.name, source=source, measured_hz=f, sigma_hz=sigma, model_modes=modes, nominal_ceiling_hz=nominal,
        ceiling_q_hz=np.quantile(c, [0.025, 0.5, 0.975], axis=0), p_above=terms.mean(axis=0), p_above_se=se,
        p_above_geometry_only=np.mean(c < f[None, :], axis=0), n_draws=n_draws if n_nuisances else 1, n_invalid=invalid, seed=seed,
    )  # fmt: skip


def _nominal(rotor: Rotor, n_modes: int, element_length_m: float | None, given: Sequence[float] | None) -> np.ndarray:
    if given is not None and len(given) >= n_modes:
        return np.asarray(given, dtype=float)[:n_modes]
    return ceiling_hz(rotor, n_modes, element_length_m=element_length_m)


def _checked(rotor: Rotor, measured_hz, sigma_hz, model_modes, n_draws: int) -> tuple[np.ndarray, np.ndarray, tuple[int, ...]]:
    """The frequencies, their uncertainties (Hz) and the pairing, checked."""
    f = np.asarray(measured_hz, dtype=float)
    sigma = np.asarray(sigma_hz, dtype=float)
    modes = tuple(range(f.size)) if model_modes is None else tuple(int(k) for k in model_modes)
    if n_draws < 1:
        raise InputError(f"the ceiling probability needs at least one draw, got {n_draws}", field="n_draws")
    if f.size == 0 or len(modes) != f.size or sigma.shape != f.shape or not np.all(sigma > 0) or min(modes) < 0:
        raise InputError(f"{rotor.name}: {f.size} measured frequencies need as many model modes (0-based) and positive "
                         f"uncertainties (got {list(modes)} and {sigma.tolist()})", field="model_modes")  # fmt: skip
    return f, sigma, modes


def file_ceiling_probability(rotor: Rotor, measured_hz: Sequence[float], sigma_hz: Sequence[float], *,
                             model_modes: Sequence[int] | None = None, n_draws: int = N_FILE_CEILING_DRAWS, seed: int = 0,
                             element_length_m: float | None = None, nominal_ceiling_hz: Sequence[float] | None = None,
                             ) -> CeilingProbability:  # fmt: skip
    """The ceiling probability over the rotor file's ``[uncertainty]`` table.

    Without a table (or with every uncertainty zero) there is no prior: the result carries the nominal
    ceiling and verdict only, its probabilities NaN and ``note`` saying so (nothing is defaulted).
    """
    prior = uncertainty_geometry(rotor)
    if prior.n:
        return ceiling_probability_over(rotor, prior.rebuild, prior.n, prior.source, measured_hz, sigma_hz,
                                        model_modes=model_modes, n_draws=n_draws, seed=seed, element_length_m=element_length_m,
                                        nominal_ceiling_hz=nominal_ceiling_hz)  # fmt: skip
    f, sigma, modes = _checked(rotor, measured_hz, sigma_hz, model_modes, n_draws)
    nominal = _nominal(rotor, max(modes) + 1, element_length_m, nominal_ceiling_hz)[list(modes)]
    nan = np.full(f.size, np.nan)
    why = "has no [uncertainty] table" if not rotor.uncertainty_map else "states every uncertainty as zero"
    return CeilingProbability(
        rotor=rotor.name, source="none", measured_hz=f, sigma_hz=sigma, model_modes=modes,
        nominal_ceiling_hz=nominal, ceiling_q_hz=np.full((3, f.size), np.nan), p_above=nan, p_above_se=nan,
        p_above_geometry_only=nan, n_draws=0, n_invalid=0, seed=seed,
        note=f"the rotor file {why}: no geometry prior, so no probability; the verdict is the nominal ceiling's",
    )  # fmt: skip
