"""One model per rotor: a candidate refitted on the library model equals the same candidate on its own.

The diagnosis refits each candidate on the *library model* (the base model with every searched
mechanism at once, the others held at their neutral defaults; :mod:`rotor_id.discrepancy.refit`)
instead of building the candidate's own model. Checked here against the candidate fitted on its
own built model, the data the same: the exact reference solver (:mod:`rotor_id.reference` through
:mod:`rotor_id.synthetic`, no FE code) of 225IIP (branched, Kc = 3e10 N/m) with a 0.5 kg rigid
body hidden at the left end, in the reference's own terms; 4 frequencies with 0.3 % noise (std_hz
given), with and without shapes at 9 stations with 2 % noise (amplitude_std given).

Tolerances: the two models' frequencies agree to 1.2e-10 or better (every family of 225IIP and
450IVP at its probe values), and both fits vary the same parameters in the same order from the same start,
so they take the same steps to rounding; they stop at the refit's xtol/ftol/gtol 1e-6
(``refit.REFIT_TOLERANCE``). Chi-square and values are required to agree to 1e-6 relative (a value
whose neutral is 0, an end mass, to 1e-6 of its range), the printed differences are far below.

And a diagnosis builds two models (the base at the default mesh for the error budget, the library at
the diagnosis's mesh; the base there is the budget's refined model, the same mesh), counted by its
:class:`~rotor_id.models.spec.ModelCache`: before the library refits it built one per candidate
extension set (9 on this case with shapes), and the base at the diagnosis's mesh apart from the budget's
refined one.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rotor_id.discrepancy.candidates import CandidateSpec, Term
from rotor_id.discrepancy.diagnose import _families, diagnose, diagnosis_options
from rotor_id.discrepancy.refit import DiagnosisData, refit, values_on
from rotor_id.io import load_rotor
from rotor_id.modal import solve_modes
from rotor_id.models import ModelCache, ModelSpec
from rotor_id.models.extension_registry import EXTENSIONS, extended_parameter_names
from rotor_id.paper.tables import rotors_dir
from rotor_id.reference.mechanisms import with_end_body
from rotor_id.synthetic import reference_truth, synthesize

STATIONS = tuple(np.linspace(0.05, 0.95, 9))
RTOL = 1e-6  # see the module docstring

CANDIDATES = [
    CandidateSpec((Term("end_mass_left", "rigid_body"),)),
    CandidateSpec((Term("end_mass_left", "point_mass"),)),
    CandidateSpec((Term("core_shear", "full"),)),
    CandidateSpec((Term("contact_profile", "lost_zone"),)),
    CandidateSpec((Term("core_position", "full"),)),
    CandidateSpec((Term("end_mass_right", "point_mass"), Term("shaft_modulus", "full"))),
    CandidateSpec((Term("core_mass", "full"),), excluded=3),
]


def _data(with_shapes: bool, models: ModelCache) -> DiagnosisData:
    rotor = load_rotor(rotors_dir() / "225IIP.toml")
    truth = with_end_body(reference_truth(rotor, "branched", {"Kc": 3e10}), side="left", mass_kg=0.5)
    syn = synthesize(rotor, "branched", n_modes=4, relative_noise=0.003, seed=7, truth=truth,
                     positions_m=np.array(STATIONS) * rotor.shaft_length_m if with_shapes else None,
                     shape_noise=0.02)
    shapes, sigma = syn.shapes, None
    if shapes is not None:
        shapes = dataclasses.replace(shapes, amplitude_std=tuple(np.full(a.size, 0.02) for a in shapes.amplitudes))
        sigma = {lab: np.asarray(shapes.std_for_mode(lab), float) for lab in shapes.labels}
    return DiagnosisData(rotor, ModelSpec("branched", diagnosis_options(rotor, None)), syn.modes, shapes, sigma,
                         models=models)


def _close(a: float, b: float, span: float) -> bool:
    return abs(a - b) <= RTOL * max(abs(a), abs(b), span)


@pytest.mark.slow
@pytest.mark.parametrize("with_shapes", [False, True], ids=["frequencies", "shapes"])
def test_a_candidate_on_the_library_model_equals_it_on_its_own_model(with_shapes):
    cache = ModelCache()
    data = _data(with_shapes, cache)
    families = _families(data.rotor, "branched", None)
    library, _ = data.model(families), data.model()  # the two models every refit uses
    for spec in CANDIDATES:
        builds = cache.misses
        on_library = refit(data, spec, library=families)
        assert cache.misses == builds, f"{spec.key}: a model was built"  # fitted on the library model
        own_model = data.model(spec.extensions)
        on_own = refit(data, spec)
        assert on_library is not None and on_own is not None, spec.key
        specs = {p.name: p for p in library.parameters}
        print(f"\n{spec.key}: chi2 {on_own.chi2:.6g} own, relative difference {on_library.chi2 / on_own.chi2 - 1:.1e}; "
              + ", ".join(f"{k} {on_own.estimates[k]:.6g} ({on_library.estimates[k] - on_own.estimates[k]:.1e})"
                          for k in on_own.estimates))
        assert _close(on_library.chi2, on_own.chi2, 0.0)
        assert (on_library.dof, on_library.n_parameters, on_library.n_bounded, on_library.n_interior) == (
            on_own.dof, on_own.n_parameters, on_own.n_bounded, on_own.n_interior)
        assert list(on_library.estimates) == list(on_own.estimates)
        for name, value in on_own.estimates.items():
            assert _close(on_library.estimates[name], value, specs[name].upper - specs[name].lower), name
        # mapped back to the candidate's own model: its names, its order, its values
        assert on_library.parameter_names == on_own.parameter_names == own_model.parameter_names
        assert len(on_library.all_values) == own_model.n_parameters
        for name, a, b in zip(own_model.parameter_names, on_library.all_values, on_own.all_values):
            assert _close(a, b, specs[name].upper - specs[name].lower), name
        # errors to 1e-5 percentage points, a thousandth of the 0.01 % the report prints (measured: 1.3e-6 at
        # most, contact_profile[lost_zone], whose Kc differs by 4e-7 relative: a fit stopped at its tolerance)
        np.testing.assert_allclose(on_library.errors_pct, on_own.errors_pct, rtol=0, atol=1e-5)
        assert on_library.flags == on_own.flags
        # the values predict the same frequencies on either model (the held-out gain's prediction)
        f_own = solve_modes(own_model, values_on(own_model, on_library), 5).frequencies_hz
        f_lib = solve_modes(library, values_on(library, on_library), 5).frequencies_hz
        np.testing.assert_allclose(f_lib, f_own, rtol=1e-9)


def test_the_parameter_names_of_an_extended_model_without_building_it():
    rotor = load_rotor(rotors_dir() / "225IIP.toml")
    spec = ModelSpec("branched")
    base = spec.build(rotor).parameter_names
    for exts in [(name,) for name in EXTENSIONS if EXTENSIONS[name].available_on(rotor)] + [
            ("core_shear", "end_mass_left"), ("contact_profile", "shaft_modulus")]:
        built = spec.with_extensions(exts)
        assert extended_parameter_names(rotor, base, built.options.extensions) == built.build(rotor).parameter_names


@pytest.mark.slow
def test_a_diagnosis_builds_two_models_and_its_budgets():
    """The base at the default mesh (the error budget's fit), the library at the diagnosis's mesh, and
    the error budget's own models of that base (its refined mesh and model-form swaps, from the same
    cache); the base at the diagnosis's mesh is the budget's refined one (on 225IIP the two lengths are
    one mesh: ``diagnose.diagnosis_options``); held-out folds and all. Fails if a build per candidate
    comes back or the base is built twice; a second diagnosis of the same rotor on the same cache builds
    nothing."""
    from rotor_id.budget import budget_models

    cache = ModelCache()
    data = _data(True, ModelCache())
    d = diagnose(data.rotor, data.measured, shapes=data.shapes, models=cache)
    assert d.verdict == "discrepancy" and d.heldout is not None and len(d.candidates) > 5
    print(f"\n{d.causes}, {len(d.candidates)} candidates refitted, {cache.misses} models built, {cache.hits} look-ups")
    counted = ModelCache()
    budget_models(counted.get(ModelSpec("branched"), data.rotor), cache=counted)  # the budget's models alone
    assert cache.misses == 2 + (counted.misses - 1)
    diagnose(data.rotor, data.measured, shapes=data.shapes, models=cache, heldout=False)
    assert cache.misses == 2 + (counted.misses - 1)
