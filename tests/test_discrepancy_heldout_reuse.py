"""What a held-out fold reuses from the whole data's selection, against the fold computed alone.

The data: the exact reference solver (:mod:`rotor_id.reference`, no FE code) of 225IIP (branched,
Kc = 3e10 N/m) with a 0.5 kg rigid body hidden at the left end, in the reference's own terms; 4
frequencies with 0.3 % noise (std_hz given) and shapes at 9 stations with 2 % noise
(amplitude_std given).

- The whole data's linearisation restricted to a fold's rows (:class:`HeldOutScreen`) equals a
  linearisation computed on the fold's data alone at the same point (the fold's residual rows
  of a mode do not depend on the other modes): the residual, the base column and every secant
  column, to rounding (1e-9 of the column's size: the two evaluate the same eigen-solves).
- Its predicted drops are counted from what the base parameter alone gains there: at the whole
  data's own point that gain is that of the fold's rows alone, and a prediction on the fold's
  own linearisation is the restricted one's plus that offset (checked on every family).
- The folds give the same result in this process and over two worker processes.

The data state their noise exactly (std_hz), so the diagnoses are told it (``noise_model="measured"``);
the error budget, the default sigma, is tested in tests/test_diagnosis_rules.py.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rotor_id.discrepancy.diagnose import diagnose, diagnosis_options, _families
from rotor_id.discrepancy.refit import DiagnosisData
from rotor_id.discrepancy.screening import LinearScreen
from rotor_id.discrepancy.search import screen_families as _screen_families
from rotor_id.fit import fit_rotor
from rotor_id.io import load_rotor
from rotor_id.models import ModelSpec
from rotor_id.paper.tables import rotors_dir
from rotor_id.reference.mechanisms import with_end_body
from rotor_id.synthetic import reference_truth, synthesize

STATIONS = tuple(np.linspace(0.05, 0.95, 9))


def _data(with_shapes: bool) -> DiagnosisData:
    rotor = load_rotor(rotors_dir() / "225IIP.toml")
    truth = with_end_body(reference_truth(rotor, "branched", {"Kc": 3e10}), side="left", mass_kg=0.5)
    syn = synthesize(rotor, "branched", n_modes=4, relative_noise=0.003, seed=7, truth=truth,
                     positions_m=np.array(STATIONS) * rotor.shaft_length_m if with_shapes else None,
                     shape_noise=0.02)
    shapes = syn.shapes
    sigma = None
    if shapes is not None:
        shapes = dataclasses.replace(shapes, amplitude_std=tuple(np.full(a.size, 0.02) for a in shapes.amplitudes))
        sigma = {lab: np.full(a.size, 0.02) for lab, a in zip(shapes.labels, shapes.amplitudes)}
    return DiagnosisData(rotor, ModelSpec("branched", diagnosis_options(rotor, None)), syn.modes, shapes, sigma)


def _screen(data: DiagnosisData, base_value: float, families) -> LinearScreen:
    return LinearScreen(data.model(tuple(families)), data.measured, data.shapes, data.shape_sigma, base_value,
                        data.rotor, places=data.places)


@pytest.mark.parametrize("with_shapes", [False, True], ids=["frequencies", "shapes"])
def test_restricted_screen_equals_the_folds_own_at_the_same_point(with_shapes):
    data = _data(with_shapes)
    families = _families(data.rotor, "branched", None)
    # the base fit on the stated noise, as diagnose fits it
    base = fit_rotor(data.model(), data.measured, data.shapes, per_mode=False,
                     shape_sigma=data.shape_sigma, noise_model="measured").value
    whole = _screen(data, base, families)
    _screen_families(whole, data.rotor, families)  # every column, as a selection computes them
    label = data.measured.labels[1]
    fold = data.without(label, held_out=True)
    restricted = whole.without(label, fold.measured, fold.shapes)
    assert restricted is not None
    alone = _screen(fold, base, families)
    scale = np.max(np.abs(alone.r0))
    np.testing.assert_allclose(restricted.r0, alone.r0, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(restricted.base_column, alone.base_column, rtol=0,
                               atol=1e-9 * np.max(np.abs(alone.base_column)))
    checked = 0
    for key, column in restricted._columns.items():
        name, held, probe = key
        own = alone.column(name, dict(held), probe)
        if column is None or own is None:
            assert column is None and own is None
            continue
        np.testing.assert_allclose(column, own, rtol=0, atol=1e-9 * max(np.max(np.abs(own)), 1e-300))
        checked += 1
    assert checked > 10
    # the predictions: the fold's own at this point minus what the base alone gains there
    offset = restricted.reference_drop
    assert offset >= 0.0
    for name, pred in _screen_families(alone, data.rotor, families):
        got = restricted.predict(pred.terms).predicted_drop
        assert got == pytest.approx(max(pred.predicted_drop - offset, 0.0), rel=1e-6, abs=1e-6 * max(offset, 1.0))


@pytest.mark.slow
def test_folds_in_two_processes_equal_the_folds_in_this_one():
    data = _data(True)
    one = diagnose(data.rotor, data.measured, shapes=data.shapes, noise_model="measured")
    two = diagnose(data.rotor, data.measured, shapes=data.shapes, workers=2, noise_model="measured")
    assert one.verdict == "discrepancy" and one.heldout is not None
    assert one.heldout == two.heldout
