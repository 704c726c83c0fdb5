"""Calibration across a product line: geometry as an unknown, a multilevel core model, prediction of the next rotor.

Modules, each owning one idea:

- :mod:`.transforms` — the core parameter's unconstrained coordinate ``z``
  (log10 for ``E_core`` and ``Kc``, logit for ``pt``);
- :mod:`.geometry` — geometry nuisance parameters with normal priors (a rotor
  file's ``[uncertainty]`` table, or the paper reconstruction's free choices);
- :mod:`.table` — per-rotor surrogate: log-frequencies exact in ``z`` (FE with
  exact sensitivities, cubic Hermite) and linear in the standardised geometry
  nuisances (central differences of rebuilt rotors), with its measured
  linearisation error;
- :mod:`.likelihood` — one rotor's likelihood on a ``z`` grid, geometry
  integrated out analytically under the linearisation;
- :mod:`.population` — the multilevel posterior over the population's
  hyperparameters (each rotor's ``z`` integrated by quadrature), its Laplace
  approximation and its emcee sampler with ArviZ diagnostics;
- :mod:`.predict` — predictive draws and bands for a rotor;
- :mod:`.calibration` — :func:`calibrate_fleet`, its result and JSON schema;
- :mod:`.profile` — profile-likelihood intervals of single-rotor fits;
- :mod:`.scores` — proper scores (95 % interval score, CRPS), coverages and their bootstrap-over-rotors intervals;
- :mod:`.baselines` — simpler predictions on the same folds (bare shaft, fixed value, one least-squares value);
- :mod:`.ceiling_prior` — the probability that a measured frequency is above the physical ceiling over the geometry prior;
- :mod:`.mode_identity` — which model mode each measured mode can be (pairings tested by frequency ratios);
- :mod:`.mode_identity_study` — each paper rotor's pairing hypotheses through the ratio test and the diagnosis;
- :mod:`.product_line` — a synthetic product line whose truth is the exact reference solver;
- :mod:`.paper_study` — the paper's nine rotors.
"""

from .transforms import CoreTransform, core_transform
from .geometry import GeometryPrior, NuisancePrior, paper_geometry, uncertainty_geometry, no_geometry

__all__ = [
    "CoreTransform",
    "core_transform",
    "GeometryPrior",
    "NuisancePrior",
    "paper_geometry",
    "uncertainty_geometry",
    "no_geometry",
]
