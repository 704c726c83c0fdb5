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
- So do the further linearisations a fold takes from the whole data: the forward step's at a
  fitted single and a set-aside mode's (the modes above it moved down a place).
- A fold reads no alternatives and skips the refit made only for them: the same choice.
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


def _normalised(shapes):
    """Each mode scaled by its station of largest amplitude, whose ``amplitude_std`` is then 0, as ``rotor-id modal``
    writes a shapes CSV (docs/formats.md section 3): the residual has no row at that station."""
    amps, stds = [], []
    for a in shapes.amplitudes:
        j = int(np.argmax(np.abs(a)))
        s = np.full(a.size, 0.02) / abs(a[j])
        s[j] = 0.0
        amps.append(a / a[j])
        stds.append(s)
    return dataclasses.replace(shapes, amplitudes=tuple(amps), amplitude_std=tuple(stds))


def _data(with_shapes: bool | str) -> DiagnosisData:
    """``with_shapes``: ``False``, ``True`` (2 % stated at every station) or ``"normalised"`` (:func:`_normalised`)."""
    rotor = load_rotor(rotors_dir() / "225IIP.toml")
    truth = with_end_body(reference_truth(rotor, "branched", {"Kc": 3e10}), side="left", mass_kg=0.5)
    syn = synthesize(rotor, "branched", n_modes=4, relative_noise=0.003, seed=7, truth=truth,
                     positions_m=np.array(STATIONS) * rotor.shaft_length_m if with_shapes else None,
                     shape_noise=0.02)
    shapes = syn.shapes
    sigma = None
    if shapes is not None:
        shapes = dataclasses.replace(shapes, amplitude_std=tuple(np.full(a.size, 0.02) for a in shapes.amplitudes))
        if with_shapes == "normalised":
            shapes = _normalised(shapes)
        sigma = {lab: np.asarray(shapes.std_for_mode(lab), float) for lab in shapes.labels}
    return DiagnosisData(rotor, ModelSpec("branched", diagnosis_options(rotor, None)), syn.modes, shapes, sigma)


def _screen(data: DiagnosisData, base_value: float, families) -> LinearScreen:
    return LinearScreen(data.model(tuple(families)), data.measured, data.shapes, data.shape_sigma, base_value,
                        data.rotor, places=data.places)


@pytest.mark.parametrize("with_shapes", [False, True, "normalised"], ids=["frequencies", "shapes", "normalised_shapes"])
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
    assert restricted.reference_drop >= 0.0
    _assert_same_linearisation(restricted, alone, families, data.rotor)


@pytest.mark.slow
def test_folds_in_two_processes_equal_the_folds_in_this_one():
    data = _data(True)
    one = diagnose(data.rotor, data.measured, shapes=data.shapes, noise_model="measured")
    two = diagnose(data.rotor, data.measured, shapes=data.shapes, workers=2, noise_model="measured")
    assert one.verdict == "discrepancy" and one.heldout is not None
    assert one.heldout == two.heldout


def _assert_same_linearisation(restricted, alone, families, rotor) -> None:
    """``restricted`` (a whole data's linearisation restricted to a fold) against ``alone`` (the fold's
    own at the same point): residual, base column and every secant column to 1e-9 of their size (the
    same eigen-solves), the predictions the fold's own minus what the base alone gains there."""
    np.testing.assert_allclose(restricted.r0, alone.r0, rtol=0, atol=1e-9 * np.max(np.abs(alone.r0)))
    np.testing.assert_allclose(restricted.base_column, alone.base_column, rtol=0,
                               atol=1e-9 * np.max(np.abs(alone.base_column)))
    checked = 0
    for (name, held, probe), column in restricted._columns.items():
        own = alone.column(name, dict(held), probe)
        if column is None or own is None:
            assert column is None and own is None
            continue
        np.testing.assert_allclose(column, own, rtol=0, atol=1e-9 * max(np.max(np.abs(own)), 1e-300))
        checked += 1
    assert checked > 10
    offset = restricted.reference_drop
    for name, pred in _screen_families(alone, rotor, families):
        got = restricted.predict(pred.terms).predicted_drop
        assert got == pytest.approx(max(pred.predicted_drop - offset, 0.0), rel=1e-6, abs=1e-6 * max(offset, 1.0))


def test_forward_linearisation_restricted_equals_the_folds_own():
    """The forward step's linearisation at a fitted single (here an end mass of 0.4 kg at the
    left end), made on the whole data and restricted to a fold, is the fold's own at that point."""
    from rotor_id.discrepancy.heldout import _restricted

    data = _data(False)
    families = _families(data.rotor, "branched", None)
    others = [f for f in families if f != "end_mass_left"]
    base = fit_rotor(data.model(), data.measured, per_mode=False, noise_model="measured").value
    at = {"end_mass_left_kg": 0.4, "end_mass_left_inertia_kg_m2": 0.0, "end_mass_left_overhang_m": 0.0}
    whole = LinearScreen(data.model(tuple(families)), data.measured, None, None, base, data.rotor,
                         places=data.places, at=at)
    _screen_families(whole, data.rotor, others)  # every column the forward step asks for
    label = data.measured.labels[2]
    fold = data.without(label, held_out=True)
    key = ("forward", "end_mass_left[point_mass]")
    restricted = _restricted({key: whole}, fold, int(label))[key]
    alone = LinearScreen(fold.model(tuple(families)), fold.measured, None, None, base, data.rotor,
                         places=fold.places, at=at)
    _assert_same_linearisation(restricted, alone, others, data.rotor)


def test_set_aside_linearisation_restricted_equals_the_folds_own():
    """A set-aside mode's linearisation (mode 3 set aside: the modes above move down a place), made
    on the whole data and restricted to the fold without mode 2, is the fold's own with mode 3 set
    aside (mode 2 held out keeps the places); the fold never gets the one of the mode it holds out."""
    from rotor_id.discrepancy.heldout import _restricted

    data = _data(False)
    families = _families(data.rotor, "branched", None)
    base = fit_rotor(data.model(), data.measured, per_mode=False, noise_model="measured").value
    aside, held = data.measured.labels[2], data.measured.labels[1]
    sub = data.without(aside)
    whole = LinearScreen(sub.model(tuple(families)), sub.measured, None, None, base, data.rotor, places=sub.places)
    _screen_families(whole, data.rotor, families)
    fold = data.without(held, held_out=True)
    got = _restricted({("spurious", int(aside)): whole, ("spurious", int(held)): whole}, fold, int(held))
    assert set(got) == {("spurious", int(aside))}
    own = fold.without(aside)
    assert own.places == tuple(p for lab, p in zip(sub.measured.labels, sub.places) if lab != held)
    alone = LinearScreen(own.model(tuple(families)), own.measured, None, None, base, data.rotor, places=own.places)
    _assert_same_linearisation(got[("spurious", int(aside))], alone, families, data.rotor)


@pytest.mark.slow
def test_a_fold_reading_no_alternatives_chooses_the_same():
    """A fold reads no alternatives (``select(..., alternatives=False)``), so it skips the pair of
    geometry errors refitted for a material single only as an alternative: the causes and the
    chosen fit are the same, float for float (the same refits in the same order). The data:
    400IIP with its core's shear stiffness scaled down in the exact reference's own terms at the
    "above" strength (tests/diagnosis_cases.py), frequencies 0.3 % noise stated, no shapes."""
    import diagnosis_cases as dc
    from rotor_id.discrepancy.candidates import kind_of
    from rotor_id.discrepancy.selection import select

    case = dc.single_case("400IIP", "core_shear", "above", shapes=False)
    rotor = dc.rotor("400IIP")
    data = DiagnosisData(rotor, ModelSpec("branched", diagnosis_options(rotor, None)), case.measured, None, None)
    families = _families(rotor, "branched", None)
    full = select(data, families, True)
    lean = select(data, families, True, alternatives=False)
    assert full.chosen is not None and kind_of(full.chosen.causes[0]) == "material"
    assert any(len(c.causes) == 2 and all(kind_of(x) == "geometry" for x in c.causes) for c in full.candidates)
    assert not any(len(c.causes) == 2 for c in lean.candidates)
    assert lean.causes == full.causes and lean.alternatives == ()
    assert lean.chosen.key == full.chosen.key and lean.chosen.estimates == full.chosen.estimates
    assert lean.chosen.chi2 == full.chosen.chi2


@pytest.mark.slow
def test_the_folds_looser_refits_predict_as_the_tight_ones(monkeypatch):
    """A fold's refits stop at FOLD_REFIT_TOLERANCE (1e-4) instead of the whole data's 1e-6: the
    folds choose the same causes and predict their held-out modes within 0.01 percentage points
    (the report's precision; a 1e-4 relative change of the parameters moves a frequency by about
    as much). The data of :func:`_data` (an end body hidden in the exact reference), frequencies only."""
    from rotor_id.discrepancy import heldout
    from rotor_id.discrepancy.selection import select

    data = _data(False)
    families = _families(data.rotor, "branched", None)
    whole = select(data, families, True)
    assert whole.verdict == "discrepancy"
    skip = whole.chosen.excluded_modes if whole.chosen is not None else ()
    loose = heldout.nested_heldout(data, families, True, skip, whole=whole)
    monkeypatch.setattr(heldout, "FOLD_REFIT_TOLERANCE", 1e-6)
    tight = heldout.nested_heldout(data, families, True, skip, whole=whole)
    assert loose.labels == tight.labels and len(loose.labels) >= 3
    assert loose.fold_causes == tight.fold_causes
    np.testing.assert_allclose(loose.errors_before_pct, tight.errors_before_pct, rtol=0, atol=1e-12)
    np.testing.assert_allclose(loose.errors_after_pct, tight.errors_after_pct, rtol=0, atol=0.01)


def test_a_shape_block_counts_the_rows_its_residual_has():
    """A normalising station (amplitude_std 0) has no residual row: the block's size says so (it counted
    every station, and a held-out fold's rows ran past the residual's end: an IndexError on modal's shapes)."""
    data = _data("normalised")
    base = fit_rotor(data.model(), data.measured, data.shapes, per_mode=False, shape_sigma=data.shape_sigma,
                     noise_model="measured")
    screen = _screen(data, base.value, ())
    block = next(b for b in screen._problem.blocks if hasattr(b, "shapes"))
    n_stations = sum(a.size for a in data.shapes.amplitudes)
    assert block.size == block.residual(screen.u0).size == n_stations - len(data.shapes.labels)
    assert screen._problem.size == screen.r0.size
