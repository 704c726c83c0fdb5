"""The diagnosis-case generator (tests/diagnosis_cases.py): its truths are what it says they are.

Checked against definitions independent of the generator's own arithmetic: the reference
description's layer integral (total Kc), the drawing's masses and lengths, the stored detection
limits against a fresh base fit (the procedure of benchmarks/find_detection_limits.py).
"""

from __future__ import annotations

import collections

import numpy as np
import pytest
import scipy.stats

import diagnosis_cases as dc
from rotor_id.fit import fit_rotor
from rotor_id.reference import solve_reference


def _layer_total(ref) -> float:
    return sum(s.layer_n_m2 * (s.x_end_m - s.x_start_m) for s in ref.spans if s.core is not None)


@pytest.fixture(scope="module")
def cases():
    return dc.make_cases()


@pytest.mark.slow  # the case set: 165 exact-reference truths, about 6 s (module fixture)
def test_the_case_set_covers_what_the_benchmark_promises(cases):
    assert len(cases) >= 60 and len({c.rotor for c in cases}) >= 4
    assert {c.category for c in cases} == set(dc.CATEGORIES)
    per_form = collections.defaultdict(set)
    for c in cases:
        if len(c.forms) == 1 and c.category != "spurious+mechanism":
            per_form[c.forms[0][0]].add(c.magnitude)
    assert all(per_form[f] == {"near", "above"} for f in dc.FORMS), per_form
    assert len({c.seed for c in cases}) == len(cases)  # no two cases share a noise draw
    for c in cases:
        assert (c.causes == ()) == (c.category == "clean")
        assert (c.causes == ("unexplained",)) == (c.category == "outside")
        assert c.measured.std_hz == pytest.approx(dc.NOISE * np.asarray(c.measured.frequencies_hz), rel=0.05)
        assert c.shapes is not None and all(np.all(s == dc.SHAPE_NOISE) for s in c.shapes.amplitude_std)


@pytest.mark.slow  # the case set (module fixture)
def test_a_single_case_built_alone_is_the_case_sets(cases):
    singles = {}  # the last single-form case of each rotor
    for c in cases:
        if len(c.forms) == 1 and c.category not in ("spurious+mechanism", "pair"):
            singles[c.rotor] = c
    assert len(singles) == len(dc.DEFAULT_ROTORS)
    for c in singles.values():
        alone = dc.single_case(c.rotor, c.forms[0][0], c.magnitude)
        assert (alone.name, alone.forms, alone.seed, alone.causes) == (c.name, c.forms, c.seed, c.causes)
        assert np.array_equal(alone.measured.frequencies_hz, c.measured.frequencies_hz)
        assert np.array_equal(alone.shapes.amplitudes, c.shapes.amplitudes)


@pytest.mark.slow  # the case set (module fixture)
def test_spurious_frequency_has_no_shape_rows(cases):
    c = next(c for c in cases if c.spurious_label is not None)
    assert c.causes[0] == "spurious_mode" and len(c.measured) == dc.N_MODES + 1
    assert c.spurious_label not in c.shapes.labels and len(c.shapes.labels) == dc.N_MODES
    f = np.asarray(c.measured.frequencies_hz)
    assert np.all(np.diff(f) > 0)


@pytest.mark.parametrize("form", ["loose_middle", "loose_ends", "loose_left_end"])
def test_lost_contact_keeps_the_total_link_stiffness(form):
    rot = dc.rotor("225IIP")
    ref = dc.truth(rot, ((form, 0.3),))
    assert _layer_total(ref) == pytest.approx(dc.KC_TRUE, rel=1e-12)
    lost = sum(s.x_end_m - s.x_start_m for s in ref.spans if s.core is not None and s.layer_n_m2 == 0.0)
    assert lost == pytest.approx(0.3 * rot.core.length_m, rel=1e-9)


@pytest.mark.parametrize("form", ["core_position", "core_length", "shaft_diameter_left"])
def test_geometry_errors_change_the_drawing_only_where_stated(form):
    rot = dc.rotor("400IIP")
    new = dc.FORMS[form].drawing(rot, 0.05)
    assert new.shaft_length_m == pytest.approx(rot.shaft_length_m, rel=1e-12)
    assert new.core.mass_kg == rot.core.mass_kg
    centre = lambda r: r.core.start_m + 0.5 * r.core.length_m  # noqa: E731
    if form == "core_position":
        assert centre(new) - centre(rot) == pytest.approx(0.05 * rot.core.length_m)
        assert new.shaft_mass_kg == pytest.approx(rot.shaft_mass_kg, rel=1e-12)  # the seat moved with the core
    elif form == "core_length":
        assert new.core.length_m == pytest.approx(1.05 * rot.core.length_m) and centre(new) == pytest.approx(centre(rot))
    else:
        assert new.segments[0].outer_diameter_m == pytest.approx(1.05 * rot.segments[0].outer_diameter_m)
        assert new.segments[1:] == rot.segments[1:]
    # the seat still lies exactly under the core
    edges = new.segment_edges_m
    assert np.min(np.abs(edges - new.core.start_m)) < 1e-12 and np.min(np.abs(edges - new.core.end_m)) < 1e-12


def test_every_form_changes_the_truth_and_none_at_zero():
    rot = dc.rotor("250IVP")
    f0 = solve_reference(dc.truth(rot), dc.N_MODES).frequencies_hz
    for name in dc.FORMS:
        zero = solve_reference(dc.truth(rot, ((name, 0.0),)), dc.N_MODES).frequencies_hz
        assert zero == pytest.approx(f0, rel=1e-10), name
        s = dc.STRENGTHS["225IIP"][name][1]  # "near"
        moved = solve_reference(dc.truth(rot, ((name, s),)), dc.N_MODES).frequencies_hz
        assert not np.allclose(moved, f0, rtol=1e-7), name


@pytest.mark.parametrize("name, form", [("225IIP", "core_mass"), ("560IIP", "end_body_left")])
def test_stored_limit_reproduces_the_chi2_quantile(name, form):
    """At the stored limit the base fit to the noise-free truth has chi2 = the 95 % quantile (3 %, the search's
    tolerance; plus the fit's own convergence)."""
    rot = dc.rotor(name)
    modes, shapes = dc.truth_data(rot, dc.truth(rot, ((form, dc.STRENGTHS[name][form][0]),)), seed=None, noise=False)
    # the limits were found on the stated noise (benchmarks/find_detection_limits.py): noise_model="measured"
    r = fit_rotor(dc.diagnosis_model(rot), modes, shapes, per_mode=False, noise_model="measured")
    assert r.chi2 == pytest.approx(scipy.stats.chi2.ppf(0.95, r.dof), rel=0.05)
