"""Synthetic hammer-test data from a *truth* model unlike the one that will be fitted.

To avoid the inverse crime, the truth differs from any model a fit builds
with default options: it is meshed :data:`TRUTH_REFINEMENT` times finer
(optionally it also uses the other shear-coefficient formula, a physics
difference of 0.2 to 0.4 % in the frequencies, which a one-parameter fit
absorbs as a bias comparable to 0.5 % noise), and the "measured" values carry
Gaussian noise of a stated level. Hidden effects go in through ``truth_model``. Callers
choose the truth's parameter values; the generator never returns them with
the data, so a test must hand the fit only the measured data.

>>> from rotor_id.geometry import Core, Material, Rotor, ShaftSegment
>>> rotor = Rotor("demo", Material(2.05e11, 0.29, 7850.0),
...               (ShaftSegment(0.3, 0.07), ShaftSegment(0.2, 0.09), ShaftSegment(0.3, 0.07)),
...               core=Core(start_m=0.3, length_m=0.2, outer_diameter_m=0.22, mass_kg=40.0))
>>> data = synthesize(rotor, "branched", {"Kc": 5e10}, n_modes=3, relative_noise=0.005, seed=1)
>>> len(data.modes), data.modes.std_hz.tolist() == (0.005 * data.exact_hz).tolist()
(3, True)
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np

from .fe.mesh import DEFAULT_ELEMENTS_ALONG_SHAFT
from .geometry import Rotor
from .io.modes_csv import MeasuredModes
from .io.shapes_csv import MeasuredShapes
from .models import build_model
from .models.base import FEModel, ModelOptions
from .modal.eigen import solve_modes

__all__ = ["SyntheticTest", "synthesize", "truth_options", "TRUTH_REFINEMENT"]

#: The truth's mesh is this many times finer than the fitted models' default.
TRUTH_REFINEMENT = 4


@dataclass(frozen=True, eq=False)
class SyntheticTest:
    """A generated hammer test: what a fit may see (``modes``, ``shapes``) and the noise-free truth.

    ``exact_hz`` are the truth model's frequencies before noise; tests may use
    them to check a fit's residuals, never to feed the fit.
    """

    modes: MeasuredModes
    shapes: MeasuredShapes | None
    exact_hz: np.ndarray
    truth: FEModel


def truth_options(rotor: Rotor, base: ModelOptions | None = None, other_shear_formula: bool = False) -> ModelOptions:
    """Options of a truth model: a mesh :data:`TRUTH_REFINEMENT` times finer (and optionally the other shear formula)."""
    base = base or ModelOptions()
    h = rotor.shaft_length_m / (DEFAULT_ELEMENTS_ALONG_SHAFT * TRUTH_REFINEMENT)
    if base.element_length_m is not None:
        h = min(h, base.element_length_m / TRUTH_REFINEMENT)
    if not other_shear_formula:
        return replace(base, element_length_m=h)
    other = "cowper" if base.shear_formula == "hutchinson" else "hutchinson"
    return replace(base, element_length_m=h, shear_formula=other)


def synthesize(
    rotor: Rotor,
    model: str,
    values: dict[str, float] | None = None,
    *,
    n_modes: int = 4,
    relative_noise: float = 0.005,
    seed: int | None = None,
    positions_m: Sequence[float] | None = None,
    shape_noise: float = 0.02,
    options: ModelOptions | None = None,
    truth_model: FEModel | None = None,
    other_shear_formula: bool = False,
) -> SyntheticTest:
    """Measured frequencies (and shapes at ``positions_m``) of ``rotor`` under a truth model.

    ``values`` sets the truth's parameters by name (others at their defaults).
    Frequencies get independent Gaussian noise of standard deviation
    ``relative_noise`` x f, recorded as ``std_hz``; shapes get noise of
    ``shape_noise`` x the largest amplitude. ``truth_model`` may be passed
    (e.g. one with an effect no fitted model contains); it must be of ``rotor``.
    """
    rng = np.random.default_rng(seed)
    truth = truth_model if truth_model is not None else build_model(rotor, model, truth_options(rotor, options, other_shear_formula))
    p = truth.default_values()
    for name, v in (values or {}).items():
        p[truth.parameter_names.index(name)] = v
    modes = solve_modes(truth, p, n_modes)
    exact = modes.frequencies_hz.copy()
    std = relative_noise * exact
    noisy = exact + std * rng.standard_normal(exact.size)
    measured = MeasuredModes(
        rotor=rotor.name,
        labels=tuple(range(1, n_modes + 1)),
        frequencies_hz=noisy,
        std_hz=std if relative_noise > 0 else None,
        source=f"synthetic ({truth.name} truth, seed {seed})",
    )
    shapes = None
    if positions_m is not None:
        x = np.asarray(positions_m, dtype=float)
        w = modes.deflection_at(x)
        amps = []
        for j in range(n_modes):
            a = w[:, j] / np.max(np.abs(w[:, j]))
            amps.append(a + shape_noise * rng.standard_normal(a.size))
        shapes = MeasuredShapes(
            rotor=rotor.name,
            labels=tuple(range(1, n_modes + 1)),
            positions_m=tuple(x.copy() for _ in range(n_modes)),
            amplitudes=tuple(amps),
            source=measured.source,
        )
    return SyntheticTest(modes=measured, shapes=shapes, exact_hz=exact, truth=truth)
