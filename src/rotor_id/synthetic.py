"""Synthetic hammer-test data from a *truth* that shares no code with the fitted model.

By default the truth is the exact, mesh-free reference solver
(:mod:`rotor_id.reference`) for the same physics as the named core model at
the caller's parameter value: no FE code, no mesh, so the fitted FE model sees
its own discretisation bias (0.1 to 0.3 % at the default mesh, see
tests/test_reference_convergence.py) as a code-to-code difference, as it would
against any other program. Hidden effects are written in the reference's own
terms (:mod:`rotor_id.reference.mechanisms`, or a changed geometry through
:func:`reference_truth`) and passed as ``truth``. There is deliberately no FE
truth: data made by the fitted model's own code would hide what a different code
exposes (the inverse crime). The "measured" values carry Gaussian
noise of a stated level. Callers choose the truth's parameter values; the
generator never returns them with the data, so a test must hand the fit only
the measured data.

>>> from rotor_id.geometry import Core, Material, Rotor, ShaftSegment
>>> rotor = Rotor("demo", Material(2.05e11, 0.29, 7850.0),
...               (ShaftSegment(0.3, 0.07), ShaftSegment(0.2, 0.09), ShaftSegment(0.3, 0.07)),
...               core=Core(start_m=0.3, length_m=0.2, outer_diameter_m=0.22, mass_kg=40.0))
>>> data = synthesize(rotor, "branched", {"Kc": 5e10}, n_modes=3, relative_noise=0.005, seed=1)
>>> len(data.modes), data.modes.std_hz.tolist() == (0.005 * data.exact_hz).tolist(), data.method
(3, True, 'exact')
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .geometry import Rotor
from .measured import MeasuredModes, MeasuredShapes
from .core_models import core_model
from .errors import ModelError
from .models.base import ModelOptions
from .reference import REFERENCE_MODELS, ReferenceRotor, from_rotor, solve_reference

__all__ = ["SyntheticTest", "synthesize", "reference_truth"]

@dataclass(frozen=True, eq=False)
class SyntheticTest:
    """A generated hammer test: what a fit may see (``modes``, ``shapes``) and the noise-free truth.

    ``exact_hz`` are the truth model's frequencies before noise; tests may use
    them to check a fit's residuals, never to feed the fit. ``truth`` is the
    reference description; ``method`` is always ``"exact"`` (the exact reference solver).
    """

    modes: MeasuredModes
    shapes: MeasuredShapes | None
    exact_hz: np.ndarray
    truth: ReferenceRotor
    method: str = "exact"


def reference_truth(
    rotor: Rotor,
    model: str,
    values: dict[str, float] | None = None,
    *,
    options: ModelOptions | None = None,
    other_shear_formula: bool = False,
) -> ReferenceRotor:
    """The exact reference description of ``rotor`` under ``model`` at ``values``.

    ``values`` names the model's parameter (``pt``, ``E_core``, ``Kc``; for a model whose
    reference physics takes an interface rotation, the branched one, also ``Kr``, a rotational layer); ``options`` carries the
    physics switches of :class:`ModelOptions` (shear formula, core section,
    shear and rotary inertia flags, equivalent formula; its mesh is ignored).
    """
    opts = options or ModelOptions()
    values = dict(values or {})
    parameter = core_model(model).parameter
    takes_kr = model in REFERENCE_MODELS and REFERENCE_MODELS[model].takes_interface_rotation  # the branched model's
    allowed = [n for n in (parameter, "Kr" if takes_kr else None) if n]
    unknown = sorted(set(values) - set(allowed))
    if unknown:
        raise ModelError(f"the {model!r} truth has no parameter {', '.join(unknown)}; valid: {', '.join(allowed) or 'none'}")
    formula = opts.shear_formula
    if other_shear_formula:
        formula = "cowper" if formula == "hutchinson" else "hutchinson"
    return from_rotor(
        rotor, model, values.get(parameter or "", None),
        shear_formula=formula, core_section=opts.core_section, equivalent_formula=opts.equivalent_formula,
        shaft_shear=opts.shaft_shear, core_shear=opts.core_shear, rotary_inertia=opts.rotary_inertia,
        interface_rotation_n_m_rad=values.get("Kr", 0.0),
    )


def _truth_modes(rotor, model, values, *, n_modes, options, truth, other_shear_formula):
    """(frequencies, shape function of positions, truth, label) of the exact reference truth."""
    ref = truth if truth is not None else reference_truth(rotor, model, values, options=options, other_shear_formula=other_shear_formula)
    modes = solve_reference(ref, n_modes)
    return modes.frequencies_hz.copy(), (lambda x: modes.deflection_at(x, "surface")), ref, f"exact {ref.name}"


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
    truth: ReferenceRotor | None = None,
    other_shear_formula: bool = False,
) -> SyntheticTest:
    """Measured frequencies (and shapes at ``positions_m``) of ``rotor`` under a truth.

    The truth is ``truth`` (a :class:`ReferenceRotor`, e.g. with a hidden
    mechanism) if given, else the exact reference of ``model`` at ``values``
    (:func:`reference_truth`; ``other_shear_formula`` swaps Hutchinson and
    Cowper in it). ``values`` sets the
    truth's parameters by name (others at their defaults). Frequencies get
    independent Gaussian noise of standard deviation ``relative_noise`` x f,
    recorded as ``std_hz``; shapes get noise of ``shape_noise`` x the largest
    amplitude. The exact truth's shapes are the surface deflection (the core's
    inside its span, formats.md section 3).
    """
    rng = np.random.default_rng(seed)
    exact, shape_of, truth_obj, label = _truth_modes(
        rotor, model, values, n_modes=n_modes, options=options, truth=truth, other_shear_formula=other_shear_formula,
    )
    std = relative_noise * exact
    noisy = exact + std * rng.standard_normal(exact.size)
    measured = MeasuredModes(
        rotor=rotor.name,
        labels=tuple(range(1, n_modes + 1)),
        frequencies_hz=noisy,
        std_hz=std if relative_noise > 0 else None,
        source=f"synthetic ({label} truth, seed {seed})",
    )
    shapes = None
    if positions_m is not None:
        x = np.asarray(positions_m, dtype=float)
        w = shape_of(x)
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
    return SyntheticTest(modes=measured, shapes=shapes, exact_hz=exact, truth=truth_obj)
