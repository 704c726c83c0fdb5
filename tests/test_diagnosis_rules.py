"""The diagnosis's naming rules (issue 17 item 4) and its sigma basis, each where it must fire and
where it must not.

Truths are the exact reference solver's (tests/diagnosis_cases.py: rotor_id.reference with the
hidden effect in rotor_id.reference.mechanisms' terms or a changed drawing), never a candidate's
modifier. Noise: frequencies 0.3 % of f (stated exactly as std_hz), shapes at 9 stations 2 % of the
largest amplitude (stated as amplitude_std). The rules are about naming, so the diagnoses are told
the data's noise (``noise_model="measured"``) unless the test is about the sigma basis, and search
a few candidates to stay quick (the rule, not the search, is under test).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import diagnosis_cases as dc
from rotor_id.discrepancy.diagnose import diagnose
from rotor_id.discrepancy.sides import mirror_symmetric
from rotor_id.discrepancy.tolerance import tolerance_sd, value_changes
from rotor_id.errors import InputError
from rotor_id.fit.budgeted import fit_rotor as budgeted_fit
from rotor_id.models import build_model

ROTOR = "225IIP"
END_MASS = ("end_mass_left", "end_mass_right", "core_mass")


def _data(effects, *, seed: int, shapes: bool, rotor=None):
    rot = rotor or dc.rotor(ROTOR)
    return dc.truth_data(rot, dc.truth(rot, effects), seed=seed, shapes=shapes)


# ------------------------------------------------------------------ sigma basis
def test_python_diagnose_uses_the_error_budget_by_default_and_measured_keeps_std_hz():
    rot = dc.rotor(ROTOR)
    modes, _ = _data((), seed=5, shapes=False)
    d = diagnose(rot, modes, heldout=False)
    assert d.sigma_basis == "budget" and d.error_budget is not None
    # the budget is the one `rotor-id fit` computes on the base model (fit.budgeted)
    expected = budgeted_fit(build_model(rot, "branched"), modes, per_mode=False).error_budget.total_hz
    np.testing.assert_allclose(d.error_budget.total_hz, expected, rtol=1e-9)
    assert np.all(d.error_budget.total_hz > np.asarray(modes.std_hz))  # repeatability etc. on top of std_hz
    out = d.to_dict()
    assert out["sigma_basis"] == "budget" and out["error_budget"] is not None and "budget" in out["noise_model"]
    m = diagnose(rot, modes, heldout=False, noise_model="measured")
    assert m.sigma_basis == "measured" and m.error_budget is None and m.to_dict()["error_budget"] is None
    # residuals in sigma: the file's std_hz under "measured", the budget's total under "budget"
    f_model = np.asarray(m.base.errors_pct) / 100.0 * np.asarray(modes.frequencies_hz) + np.asarray(modes.frequencies_hz)
    np.testing.assert_allclose(m.residuals_sigma, (f_model - modes.frequencies_hz) / modes.std_hz, rtol=1e-6, atol=1e-9)


def test_noise_model_arguments_are_checked():
    rot = dc.rotor(ROTOR)
    modes, _ = _data((), seed=5, shapes=False)
    with pytest.raises(InputError, match="noise_model"):
        diagnose(rot, modes, heldout=False, noise_model="budgeted")
    with pytest.raises(InputError, match="repeatability_pct"):
        diagnose(rot, modes, heldout=False, noise_model="measured", repeatability_pct=0.5)


# ------------------------------------------------------------------ within tolerance
def test_tolerance_changes_are_the_drawing_changes_the_truth_makes():
    """The value each geometry mechanism moves, against the changed drawings of tests/diagnosis_cases.py."""
    rot = dc.rotor(ROTOR)
    for form, param, value in (("ring_mass", "ring_mass_factor", 1.3), ("core_position", "core_offset_m", 0.01),
                               ("shaft_diameter_left", "shaft_diameter_factor_left", 1.02)):
        s = value - 1.0 if form != "core_position" else value / rot.core.length_m
        changed = dc.FORMS[form].drawing(rot, s)
        moved = value_changes(rot, form, {param: value})
        from rotor_id.value_paths import get_value
        for path, change in moved.items():
            assert get_value(changed, path) - get_value(rot, path) == pytest.approx(change, rel=1e-9), (form, path)
    assert tolerance_sd(rot, "ring_mass", {"ring_mass_factor": 1.3}) is None  # no [uncertainty] table
    assert tolerance_sd(rot, "core_mass", {"core_mass_factor": 1.3}) is None  # no geometry mechanism


@pytest.mark.slow
@pytest.mark.parametrize("sd_fraction, named", [(1.0, False), (0.2, True)])
def test_a_geometry_error_within_the_tolerance_is_no_cause(sd_fraction, named):
    """Rings twice as heavy as drawn (truth from the changed drawing), frequencies only: with a stated
    ring-mass uncertainty of one ring mass the base model with the drawing free within its table
    passes the noise test (the rings' most probable change about 1 sd each, the truth's 1 sd): the
    verdict is consistent, the change reported; with a fifth of it (the truth 5 sd) it fails, and
    ring_mass is named."""
    rot = dc.rotor(ROTOR)
    modes, _ = _data((("ring_mass", 1.0),), seed=3, shapes=False)
    masses = {r.side: r.mass_kg for r in rot.rings}
    toleranced = dataclasses.replace(rot, uncertainty={f"rings.{k}.mass_kg": sd_fraction * m for k, m in masses.items()})
    d = diagnose(toleranced, modes, heldout=False, noise_model="measured", candidates=("ring_mass", "core_mass"))
    assert d.base_p_value < 0.05  # the drawing as stated fails the noise test in both
    assert d.tolerance_test is not None
    if named:
        assert d.verdict == "discrepancy" and d.causes == ("ring_mass",) and not d.tolerance_test.passes
    else:
        assert d.verdict == "consistent" and d.causes == () and d.tolerance_test.passes
        change = dict(d.tolerance_test.change_sd)
        assert 0.5 < change["rings.left.mass_kg"] < 1.5 and 0.5 < change["rings.right.mass_kg"] < 1.5
        assert any("within its [uncertainty] table" in n for n in d.notes)
        out = d.to_dict()["tolerance_test"]
        assert out["passes"] and set(out["change_sd"]) == {"rings.left.mass_kg", "rings.right.mass_kg"}
        from rotor_id.report.diagnosis import format_diagnosis_text

        specs = {p.name: p for p in build_model(rot, "branched").parameters}
        text = format_diagnosis_text(d, labels=modes.labels, measured_hz=list(modes.frequencies_hz), specs=specs)
        assert "free within its [uncertainty] tolerances" in text and "with the drawing free within its tolerances" in text


#: The geometry null's table of benchmarks/bench_detection_power.py (``tolerances``): every shaft diameter
#: 0.05 mm, the core's length 0.5 mm and mass 1 %, each ring's mass 2 % (standard uncertainties).
def _table(rot) -> dict[str, float]:
    out = {f"shaft.segments.{i + 1}.outer_diameter_m": 0.05e-3 for i in range(len(rot.segments))}
    out.update({"core.length_m": 0.5e-3, "core.mass_kg": 0.01 * rot.core.mass_kg})
    out.update({f"rings.{r.side}.mass_kg": 0.02 * r.mass_kg for r in rot.rings})
    return out


def _drawn_within_table(rot, seed: int):
    """The geometry null's seed: a drawing drawn from the table (each path normal with its sd, in the
    table's order), its truth's data with shapes, and the rotor as the diagnosis reads it (with the table)."""
    from rotor_id.reference import from_rotor
    from rotor_id.value_paths import get_value, replace_value

    table, rng, drawn = _table(rot), np.random.default_rng(seed), rot
    for path, sd in table.items():
        drawn = replace_value(drawn, path, get_value(drawn, path) + sd * rng.standard_normal())
    modes, shapes = dc.truth_data(rot, from_rotor(drawn, "branched", dc.KC_TRUE), seed=seed, shapes=True)
    return dataclasses.replace(rot, uncertainty=tuple(table.items())), drawn, modes, shapes


@pytest.mark.slow
def test_a_drawing_drawn_inside_its_tolerance_table_is_consistent():
    """Seed 5 of the geometry null (225IIP, shapes, the budget): the core 1.16 sd longer than drawn (its
    start held) moves the shapes. Before the shapes had a budget, the base failed the noise test (chi2 53
    on 35 dof) and shaft_diameter_left (a fitted change of 12 sd) was named. The shapes' budget now
    carries the table's geometry part (docs/error_budget.md), so the base passes the noise test and no
    cause is searched (measured on the merged code: p 0.62). With the stated noise alone
    (``noise_model="measured"``: no budget, no geometry part) the base fails, and the drawing free within
    its table finds the truth's core length (+1.21 sd); its verdict there stays a discrepancy
    (shaft_diameter_left beats the augmented base under the stated noise alone, which has no model error)."""
    import zlib

    rot = dc.rotor(ROTOR)
    read, drawn, modes, shapes = _drawn_within_table(rot, zlib.crc32(b"225IIP/geometry_in_tol/5"))
    drawn_sd = (drawn.core.length_m - rot.core.length_m) / 0.5e-3
    assert 1.0 < drawn_sd < 1.3
    d = diagnose(read, modes, "branched", shapes=shapes, heldout=False)
    assert d.base_p_value > 0.05 and d.tolerance_test is None
    assert d.verdict == "consistent" and d.causes == (), (d.verdict, d.causes)
    assert max(float(np.max(g)) for g in d.shape_error_budget.geometry) > 0  # the table reaches the shapes' sigma
    stated = diagnose(read, modes, "branched", shapes=shapes, heldout=False, noise_model="measured")
    assert stated.base_p_value < 0.05 and stated.tolerance_test.passes
    assert abs(dict(stated.tolerance_test.change_sd)["core.length_m"] - drawn_sd) < 0.4


@pytest.mark.slow
def test_a_shaft_diameter_far_outside_its_tolerance_is_named_though_the_table_could_absorb_it():
    """The left shaft 1.35 % thicker (1.02 mm, 20 sd of the table; twice its 50 %-power limit there): the
    drawing free within its table passes both parts (the core length about -2.5 sd, start held, moves
    the shapes alike), but shaft_diameter_left beats that base by the likelihood-ratio test with the
    same prior, and is named."""
    import zlib

    rot = dc.rotor(ROTOR)
    modes, shapes = dc.truth_data(rot, dc.truth(rot, (("shaft_diameter_left", 0.0135),)),
                                  seed=zlib.crc32(b"225IIP/shaft_diameter_left/2.0/1"), shapes=True)
    d = diagnose(dataclasses.replace(rot, uncertainty=tuple(_table(rot).items())), modes, "branched", shapes=shapes,
                 heldout=False)
    assert d.tolerance_test is not None and d.tolerance_test.passes
    assert d.verdict == "discrepancy" and d.causes == ("shaft_diameter_left",), d.causes
    assert any("beats the base model with the drawing free" in n for n in d.notes)


@pytest.mark.slow
def test_a_geometry_error_outside_the_tolerance_table_is_still_named():
    """The same table; the truth's core, rings and seat shifted by 5 % of the core's length (0.96 mm, the
    table's core length moving the core's centre by 0.25 mm per sd): the drawing free within its table
    does not explain it (the drawing part fails), and core_position is named."""
    rot = dc.rotor(ROTOR)
    modes, shapes = dc.truth_data(rot, dc.truth(rot, (("core_position", 0.005),)), seed=11, shapes=True)
    d = diagnose(dataclasses.replace(rot, uncertainty=tuple(_table(rot).items())), modes, "branched", shapes=shapes,
                 heldout=False)
    assert d.tolerance_test is not None and not d.tolerance_test.passes
    assert d.tolerance_test.drawing_p_value < 0.025
    assert d.verdict == "discrepancy" and "core_position" in d.causes, d.causes


# ------------------------------------------------------------------ sides
def _asymmetric(rot):
    """The drawing with the core moved right by 5 % of its length (a truth and a diagnosis of that drawing)."""
    return dc.FORMS["core_position"].drawing(rot, 0.05)


def test_mirror_symmetry_is_decided_from_the_drawing():
    rot = dc.rotor(ROTOR)
    assert all(mirror_symmetric(dc.rotor(n)) for n in dc.DEFAULT_ROTORS)
    assert not mirror_symmetric(_asymmetric(rot))
    assert mirror_symmetric(dc.FORMS["core_position"].drawing(rot, 0.001 * rot.shaft_length_m / rot.core.length_m))
    heavier = dataclasses.replace(rot, rings=(dataclasses.replace(rot.rings[0], mass_kg=1.2 * rot.rings[0].mass_kg),
                                              *rot.rings[1:]))
    assert not mirror_symmetric(heavier)
    assert not mirror_symmetric(dc.FORMS["shaft_diameter_left"].drawing(rot, 0.05))


@pytest.mark.slow
def test_an_end_mass_on_a_mirror_symmetric_rotor_seen_in_frequencies_alone_has_no_side():
    rot = dc.rotor(ROTOR)
    strength = 2 * dc.STRENGTHS[ROTOR]["end_body_left"][2]
    modes, _ = _data((("end_body_left", strength),), seed=2, shapes=False)
    d = diagnose(rot, modes, heldout=False, noise_model="measured", candidates=END_MASS)
    assert d.causes == ("end_mass",) and d.sides == {"end_mass": "undetermined"}
    assert {"end_mass_left", "end_mass_right"} <= set(d.alternatives)
    assert d.to_dict()["sides"] == {"end_mass": "undetermined"} and d.to_dict()["kinds"]["end_mass"] == "added_body"


@pytest.mark.slow
def test_the_side_is_named_where_the_rotor_is_not_symmetric_or_the_shapes_tell():
    rot = dc.rotor(ROTOR)
    strength = 2 * dc.STRENGTHS[ROTOR]["end_body_left"][2]
    asym = _asymmetric(rot)
    modes, _ = _data((("end_body_left", strength),), seed=2, shapes=False, rotor=asym)
    d = diagnose(asym, modes, heldout=False, noise_model="measured", candidates=END_MASS)
    assert d.sides == {} and d.causes in (("end_mass_left",), ("end_mass_right",))
    modes, shapes = _data((("end_body_left", strength),), seed=2, shapes=True)
    d = diagnose(rot, modes, shapes=shapes, heldout=False, noise_model="measured", candidates=END_MASS)
    assert d.sides == {} and d.causes == ("end_mass_left",), (d.causes, d.alternatives, d.notes)


# ------------------------------------------------------------------ spurious
@pytest.mark.slow
def test_without_shapes_a_mode_is_set_aside_only_when_no_single_mechanism_explains():
    """A peak inserted into clean 225IIP frequencies: set aside (no mechanism explains it), the rule said;
    a heavier core (one mechanism explains all four modes): nothing set aside."""
    rot = dc.rotor(ROTOR)
    clean, _ = _data((), seed=5, shapes=False)
    peaked, label = dc.with_spurious(clean, 2, seed=5)
    cands = ("core_mass", "shaft_modulus", "spurious_mode")
    d = diagnose(rot, peaked, heldout=False, noise_model="measured", candidates=cands)
    assert d.excluded_modes == (label,) and d.causes == ("spurious_mode",)
    assert d.spurious_rule is not None and "no single mechanism" in d.spurious_rule
    heavy, _ = _data((("core_mass", dc.STRENGTHS[ROTOR]["core_mass"][2]),), seed=5, shapes=False)
    d = diagnose(rot, heavy, heldout=False, noise_model="measured", candidates=cands)
    assert d.causes == ("core_mass",) and d.excluded_modes == () and d.spurious_rule is None


@pytest.mark.slow
def test_with_shapes_a_mode_whose_shape_matches_no_model_mode_is_set_aside_by_its_shape():
    """A peak inserted between modes 2 and 3 with a measured 'shape' that is no bending mode (a seeded
    random vector): set aside, by its shape."""
    rot = dc.rotor(ROTOR)
    modes, shapes = _data((), seed=5, shapes=True)
    peaked, label = dc.with_spurious(modes, 2, seed=5)
    shapes = dc.with_spurious_shapes(shapes, label)
    x = dc.station_positions_m(rot)
    rng = np.random.default_rng(0)
    odd = rng.standard_normal(x.size)
    odd[0] = 1.0
    shapes = dataclasses.replace(
        shapes, labels=tuple(sorted(shapes.labels + (label,))),
        positions_m=tuple(shapes.positions_m[shapes.labels.index(k)] if k != label else x for k in sorted(shapes.labels + (label,))),
        amplitudes=tuple(shapes.amplitudes[shapes.labels.index(k)] if k != label else odd for k in sorted(shapes.labels + (label,))),
        amplitude_std=tuple(shapes.amplitude_std[shapes.labels.index(k)] if k != label else np.full(x.size, dc.SHAPE_NOISE)
                            for k in sorted(shapes.labels + (label,))))
    d = diagnose(rot, peaked, shapes=shapes, heldout=False, noise_model="measured",
                 candidates=("core_mass", "spurious_mode"))
    assert d.spurious_allowed == (label,)
    assert d.excluded_modes == (label,) and d.spurious_rule is not None and "shape matches no model mode" in d.spurious_rule
