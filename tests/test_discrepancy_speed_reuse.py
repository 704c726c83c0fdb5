"""What one diagnosis computes once and reuses, against the same computed without the reuse.

- **One mesh**: the diagnosis's element length and the error budget's refined one are the same
  length computed two ways (on 225IIP 0.008007863858267078 and 0.0080078638582671 m); the
  diagnosis takes the budget's float, so both are one model (one build): the model on either
  float has the same frequencies (the same floats), and a rotor whose two lengths differ
  (250IVP, 2.6 %) keeps its own.
- **The screening's predictions** are memoised per linearisation (:class:`PredictionMemo`, by
  the exact values each depends on): a memoised prediction is the one computed afresh, the same
  floats; a selection asks for repeats (the families' ranking, then each refitted family's forms).
- **The eigen-solves** are shared by every fit of one diagnosis (``DiagnosisData.solves``, a
  :class:`~rotor_id.modal.solve_cache.SolveCache`): the selection with it equals the selection
  whose every solve is made afresh (a cache of one entry: every solve from scratch, as with the
  shared one), the same floats, with far fewer solves.

The data: the exact reference solver (:mod:`rotor_id.reference`, no FE code) of 225IIP (branched,
Kc = 3e10 N/m) with a 0.5 kg rigid body hidden at the left end, in the reference's own terms; 4
frequencies with 0.3 % noise (std_hz given).
"""

from __future__ import annotations

import pickle
from dataclasses import replace

import numpy as np
import pytest

from rotor_id.budget.discretisation import refined
from rotor_id.discrepancy.candidates import Term
from rotor_id.discrepancy.diagnose import _families, diagnosis_options
from rotor_id.discrepancy.heldout import nested_heldout
from rotor_id.discrepancy.refit import DiagnosisData
from rotor_id.discrepancy.screening import LinearScreen, PredictionMemo
from rotor_id.discrepancy.selection import select
from rotor_id.fit import fit_rotor
from rotor_id.io import load_rotor
from rotor_id.modal import solve_modes
from rotor_id.modal.solve_cache import SolveCache
from rotor_id.models import ModelCache, ModelSpec
from rotor_id.models.extensions import EXTENSIONS
from rotor_id.paper.tables import rotors_dir
from rotor_id.reference.mechanisms import with_end_body
from rotor_id.synthetic import reference_truth, synthesize


def _rotor(name: str):
    return load_rotor(rotors_dir() / f"{name}.toml")


def _data(solves: SolveCache | None, models: ModelCache) -> DiagnosisData:
    rotor = _rotor("225IIP")
    truth = with_end_body(reference_truth(rotor, "branched", {"Kc": 3e10}), side="left", mass_kg=0.5)
    syn = synthesize(rotor, "branched", n_modes=4, relative_noise=0.003, seed=7, truth=truth)
    return DiagnosisData(rotor, ModelSpec("branched", diagnosis_options(rotor, None)), syn.modes, None, None,
                         models=models, solves=solves)


# ---------------------------------------------------------------- one mesh
def test_the_diagnosis_takes_the_budgets_refined_float_where_the_two_are_one_mesh():
    rotor = _rotor("225IIP")
    fine = refined(ModelSpec("branched").build(rotor))
    fine_m = fine.options.element_length_m
    own_m = diagnosis_options(rotor, None).element_length_m
    assert own_m != fine_m and abs(own_m / fine_m - 1) < 1e-14  # the same length, computed two ways
    assert diagnosis_options(rotor, None, refined_m=fine_m).element_length_m == fine_m
    own = ModelSpec("branched", diagnosis_options(rotor, None)).build(rotor)
    np.testing.assert_array_equal(own.mesh.x_m, fine.mesh.x_m)
    values = own.default_values()
    assert np.array_equal(solve_modes(own, values, 5).frequencies_hz, solve_modes(fine, values, 5).frequencies_hz)


def test_a_rotor_whose_refined_mesh_differs_keeps_the_diagnosis_mesh():
    rotor = _rotor("250IVP")
    fine_m = refined(ModelSpec("branched").build(rotor)).options.element_length_m
    own_m = diagnosis_options(rotor, None).element_length_m
    assert abs(fine_m / own_m - 1) > 0.01
    assert diagnosis_options(rotor, None, refined_m=fine_m).element_length_m == own_m
    given = diagnosis_options(rotor, replace(ModelSpec("branched").options, element_length_m=0.02), refined_m=fine_m)
    assert given.element_length_m == 0.02  # an element length the caller gave is never replaced


# ---------------------------------------------------------------- predictions
def _screen(data: DiagnosisData) -> LinearScreen:
    base = fit_rotor(data.model(), data.measured, per_mode=False)
    return LinearScreen(data.model(_families(data.rotor, "branched", None)), data.measured, None, None,
                        base.value, data.rotor, places=data.places, solves=data.solves)


def test_a_memoised_prediction_is_the_one_computed_afresh():
    data = _data(SolveCache(), ModelCache())
    screen = _screen(data)
    families = _families(data.rotor, "branched", None)
    terms = [(Term(n, f),) for n in families for f in EXTENSIONS[n].family(data.rotor)]
    terms.append((Term("end_mass_left", "point_mass"), Term("shaft_modulus", "full")))
    first = [screen.predict(t) for t in terms]
    assert screen.memo.misses == len(terms) and screen.memo.hits == 0
    again = [screen.predict(t) for t in terms]
    assert screen.memo.hits == len(terms) and all(a is b for a, b in zip(first, again))
    for t, got in zip(terms, first):
        fresh = screen.predict(t, memo=PredictionMemo())  # computed again, no memo
        assert fresh is not got
        assert fresh.predicted_drop == got.predicted_drop and fresh.start == got.start and fresh.terms == got.terms


def test_a_selection_takes_repeated_predictions_from_the_memo():
    """Fails if the screening's repeats are computed again: each refitted family's forms were predicted
    when the families were ranked."""
    data = _data(SolveCache(), ModelCache())
    sel = select(data, _families(data.rotor, "branched", None), True, per_mode=False)
    assert sel.verdict == "discrepancy"
    memo = sel.screen.memo
    assert memo.misses == len(memo) and memo.hits >= 2 * 5  # the N_REFIT families' forms at least


# ---------------------------------------------------------------- eigen-solves
def _same(a, b) -> None:
    assert [c.key for c in a.candidates] == [c.key for c in b.candidates]
    for x, y in zip(a.candidates, b.candidates):
        assert x.chi2 == y.chi2 and x.all_values == y.all_values, x.key
    assert a.causes == b.causes and a.alternatives == b.alternatives


@pytest.mark.slow
def test_the_shared_solves_give_the_diagnosis_made_with_every_solve_afresh():
    """The whole selection and its held-out folds (in this process), with the diagnosis's shared solves
    and with every solve made afresh: the same fits to the last bit, the same folds."""
    models = ModelCache()
    families = _families(_rotor("225IIP"), "branched", None)
    got = {}
    for name, solves in (("shared", SolveCache()), ("afresh", SolveCache(1))):  # afresh: none kept
        data = _data(solves, models)
        sel = select(data, families, True, per_mode=False)
        held = nested_heldout(data, families, True, sel.chosen.excluded_modes, whole=sel)
        got[name] = (sel, held, solves)
    (a, ha, shared), (b, hb, afresh) = got["shared"], got["afresh"]
    _same(a, b)
    assert ha == hb
    print(f"\nshared: {shared}; afresh: {afresh}")
    assert shared.hits >= afresh.hits + 20  # fails if the diagnosis's fits stop sharing their solves


def test_a_solve_store_sent_to_a_worker_arrives_empty():
    cache = SolveCache(7)
    model = ModelSpec("shaft").build(_rotor("225IIP"))
    cache.modes(model, model.default_values(), 3)
    got = pickle.loads(pickle.dumps(cache))
    assert len(cache) == 1 and len(got) == 0 and got.maxsize == 7
