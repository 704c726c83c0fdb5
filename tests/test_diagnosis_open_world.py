"""The open-world diagnosis (issue 9): chi-bar-square tests, spurious modes judged by their shapes,
geometry against material, ``unexplained`` with the closest candidate, the nested held-out gain.

Truths are the exact reference solver's (rotor_id.reference), never a candidate's modifier; the
noise is stated with each case; the chi-bar-square law is checked against a Monte-Carlo simulation
of the bounded least-squares problem it describes (an independent reference).

The data state their noise exactly (std_hz), so the diagnoses are told it (``noise_model="measured"``);
the error budget, the default sigma, is tested in tests/test_diagnosis_rules.py.
"""

from __future__ import annotations

import functools
from dataclasses import replace

import numpy as np
import pytest
import scipy.optimize

from rotor_id.discrepancy.candidates import KIND_OF, CandidateSpec, Term, bound_neutral, kind_of
from rotor_id.discrepancy.diagnose import diagnose
from rotor_id.discrepancy.statistics import lrt_p_value
from rotor_id.errors import ModelError
from rotor_id.io import MeasuredShapes, load_rotor
from rotor_id.models.extensions import EXTENSIONS
from rotor_id.paper.tables import rotors_dir
from rotor_id.reference.mechanisms import with_end_body
from rotor_id.synthetic import reference_truth, synthesize

KC_TRUE = 3.0e10
NOISE = 0.003  # relative std of the frequencies, given as std_hz
SHAPE_NOISE = 0.02  # of the largest amplitude, given as amplitude_std
STATIONS = tuple(np.linspace(0.02, 0.98, 9))
MC_DRAWS = 40000
#: Monte-Carlo tolerance on a tail probability near 0.05 with 40000 draws: 4 standard errors (0.0044).
MC_TOL = 4.0 * np.sqrt(0.05 * 0.95 / MC_DRAWS)


@functools.lru_cache(maxsize=None)
def rotor(name: str):
    return load_rotor(rotors_dir() / f"{name}.toml")


def _with_std(shapes: MeasuredShapes) -> MeasuredShapes:
    return replace(shapes, amplitude_std=tuple(np.full(a.size, SHAPE_NOISE) for a in shapes.amplitudes))


# ------------------------------------------------------------ chi-bar-square
def test_chibar_square_one_bounded_parameter_matches_monte_carlo():
    """LRT of theta >= 0 along one direction: the tail at the 5 % critical value of the mixture."""
    rng = np.random.default_rng(11)
    a = np.array([1.0, 2.0, -0.5, 0.3])
    y = rng.standard_normal((MC_DRAWS, a.size))
    t = np.maximum(y @ a, 0.0) ** 2 / (a @ a)
    crit = 2.705543  # chi2.ppf(0.90, 1): the 5 % point of 0.5 chi2_0 + 0.5 chi2_1
    assert lrt_p_value(crit, n_interior=0, n_bounded=1) == pytest.approx(0.05, abs=1e-6)
    assert np.mean(t > crit) == pytest.approx(0.05, abs=MC_TOL)


@pytest.mark.parametrize("c", [0.0, 0.6, -0.6])
def test_chibar_square_two_bounded_parameters_match_monte_carlo(c):
    """Two bounded directions with cosine ``c``: the estimator correlation is -c; NNLS gives the statistic."""
    rng = np.random.default_rng(12)
    a = np.array([[1.0, c], [0.0, np.sqrt(1 - c * c)], [0.0, 0.0]])
    y = rng.standard_normal((MC_DRAWS // 4, 3))
    stats = np.array([yy @ yy - scipy.optimize.nnls(a, yy)[1] ** 2 for yy in y])
    crit = 4.0
    p_mc = float(np.mean(stats > crit))
    p = lrt_p_value(crit, n_interior=0, n_bounded=2, rho=-c)
    assert p == pytest.approx(p_mc, abs=4.0 * np.sqrt(p * (1 - p) / y.shape[0]))
    # the law differs from the plain chi-square(2) the test would use without the bound
    assert p < scipy.stats.chi2.sf(crit, 2)


def test_bound_neutral_parameters_are_the_ones_named_by_the_issue():
    rot = rotor("225IIP")
    specs = {p.name: p for e in EXTENSIONS.values() if e.available_on(rot) for p in e.parameters(rot)}
    on_bound = {n for n, s in specs.items() if bound_neutral(s)}
    assert {"end_mass_left_kg", "end_mass_right_kg", "contact_lost_fraction", "core_shear_factor", "Kr"} <= on_bound
    assert not on_bound & {"core_mass_factor", "shaft_modulus_factor", "shaft_diameter_factor_left", "core_offset_m"}


def test_every_registered_mechanism_has_a_kind_and_forms_are_checked():
    assert set(EXTENSIONS) <= set(KIND_OF)
    assert kind_of("shaft_modulus") == "material" and kind_of("shaft_diameter_left") == "geometry"
    with pytest.raises(ModelError, match="forms: smooth, loose_middle"):
        CandidateSpec((Term("contact_profile", "loose_centre"),)).terms[0].form_of(rotor("225IIP"))


# ------------------------------------------------------------ spurious by shapes
def _shaped_data(truth, seed: int, name: str = "225IIP"):
    rot = rotor(name)
    x = [s * rot.shaft_length_m for s in STATIONS]
    data = synthesize(rot, "branched", n_modes=4, relative_noise=NOISE, seed=seed, truth=truth, positions_m=x,
                      shape_noise=SHAPE_NOISE)
    return data.modes, _with_std(data.shapes)


def _insert_peak(modes, shapes, frequency_hz: float, label: int):
    """A measured peak at ``frequency_hz`` with no shape rows (labels above it shift up by one)."""
    f = np.insert(np.asarray(modes.frequencies_hz), label - 1, frequency_hz)
    std = np.insert(np.asarray(modes.std_hz), label - 1, NOISE * frequency_hz)
    relabel = {old: (old if old < label else old + 1) for old in modes.labels}
    zeta = np.insert(np.asarray(modes.damping_ratio), label - 1, np.nan)
    new_modes = replace(modes, labels=tuple(range(1, len(f) + 1)), frequencies_hz=f, std_hz=std, damping_ratio=zeta)
    new_shapes = replace(shapes, labels=tuple(relabel[lab] for lab in shapes.labels))
    return new_modes, new_shapes


@pytest.mark.slow  # 32 s of a worker under load 9 (the suite 4.7x its quiet time: ~7 s)
def test_a_shapeless_peak_is_the_suspect_and_bending_modes_are_kept():
    """A peak between modes 2 and 3 of 225IIP with no shape: set aside; every mode with a bending
    shape (MAC >= 0.9 with a model mode) is never a spurious candidate."""
    truth = reference_truth(rotor("225IIP"), "branched", {"Kc": KC_TRUE})
    # seed 3's clean data alone are a false alarm at the 5 % level (base p = 0.045, found by running):
    # this case needs clean data that pass, which seed 5's do (checked here, not assumed)
    modes, shapes = _shaped_data(truth, seed=5)
    assert diagnose(rotor("225IIP"), modes, shapes=shapes, heldout=False, noise_model="measured").verdict == "consistent"
    f_peak = 0.5 * (modes.frequencies_hz[1] + modes.frequencies_hz[2])
    modes, shapes = _insert_peak(modes, shapes, f_peak, label=3)
    d = diagnose(rotor("225IIP"), modes, shapes=shapes, heldout=False, noise_model="measured")
    assert d.uses_shapes and d.spurious_allowed == (3,)
    assert d.causes == ("spurious_mode",) and d.excluded_modes == (3,)


@pytest.mark.slow  # 21 s of a worker under load 9 (the suite 4.7x its quiet time: ~4 s)
def test_a_spurious_peak_over_a_mechanism_is_searched_with_it():
    """A 5 kg hub at the left end of 225IIP (inertia m r^2 / 4) and a shapeless peak: both are named."""
    rot = rotor("225IIP")
    r = 0.5 * rot.segments[0].outer_diameter_m
    truth = with_end_body(reference_truth(rot, "branched", {"Kc": KC_TRUE}), side="left", mass_kg=5.0,
                          diametral_inertia_kg_m2=5.0 * r * r / 4)
    modes, shapes = _shaped_data(truth, seed=4)
    modes, shapes = _insert_peak(modes, shapes, 0.5 * (modes.frequencies_hz[1] + modes.frequencies_hz[2]), label=3)
    d = diagnose(rot, modes, shapes=shapes, heldout=False, noise_model="measured")
    assert "spurious_mode" in d.causes and d.excluded_modes == (3,)
    assert {"end_mass_left", "end_mass_right"} & set(d.causes), d.causes  # 225IIP is mirror-symmetric


# ------------------------------------------------------------ geometry vs material, unexplained
def _widened(rot, factor: float):
    """The drawing with the shaft outside the core ``factor`` times wider on both sides."""
    edges, core = rot.segment_edges_m, rot.core
    segs = tuple(replace(s, outer_diameter_m=s.outer_diameter_m * factor)
                 if edges[i + 1] <= core.start_m + 1e-12 or edges[i] >= core.end_m - 1e-12 else s
                 for i, s in enumerate(rot.segments))
    return replace(rot, segments=segs)


def test_a_wrong_drawing_is_never_named_a_material_property_silently():
    """560IIP's shaft ends 2 % wider than drawn (truth from the widened drawing, seed 1): whatever is
    named, the geometry explanation stands beside the material one and the notes say so."""
    rot = rotor("560IIP")
    truth = reference_truth(_widened(rot, 1.02), "branched", {"Kc": KC_TRUE})
    modes = synthesize(rot, "branched", n_modes=4, relative_noise=NOISE, seed=1, truth=truth).modes
    d = diagnose(rot, modes, heldout=False, noise_model="measured")
    named = set(d.causes) | {c for a in d.alternatives for c in a.split("+")}
    assert {"shaft_diameter_left", "shaft_diameter_right"} & named, (d.causes, d.alternatives)
    if "material" in {kind_of(c) for c in d.causes}:
        assert any("geometry" in n and "material" in n for n in d.notes), d.notes


@pytest.mark.slow  # 43 s of a worker under load 9 (the suite 4.7x its quiet time: ~9 s)
def test_an_effect_outside_the_library_is_unexplained_with_the_closest_named():
    """560IIP with a local shaft flaw (EI x 0.3 over 3 % of the shaft at 0.2 L), frequencies and shapes:
    no candidate passes. (With the four frequencies alone a pair of mechanisms keeps one degree of
    freedom and absorbs it: core_position + ring_mass passed the noise test when this was written.)"""
    from rotor_id.reference.mechanisms import with_shaft_flaw

    rot = rotor("560IIP")
    length = rot.shaft_length_m
    truth = with_shaft_flaw(reference_truth(rot, "branched", {"Kc": KC_TRUE}), x_start_m=0.2 * length,
                            x_end_m=0.23 * length, stiffness_factor=0.3)
    modes, shapes = _shaped_data(truth, seed=1, name="560IIP")
    d = diagnose(rot, modes, shapes=shapes, heldout=False, noise_model="measured")
    assert d.causes == ("unexplained",), (d.causes, d.alternatives)
    assert d.closest is not None and d.closest.split("+")[0] in set(EXTENSIONS) | {"spurious_mode"}
    assert d.to_dict()["closest"] == d.closest


# ------------------------------------------------------------ nested held-out
def test_heldout_gain_is_nested():
    """20 % heavier core on 225IIP: each fold reruns the selection (its causes recorded per mode) and the
    held-out error drops with the cause chosen without the held-out mode."""
    rot = rotor("225IIP")
    heavy = replace(rot, core=replace(rot.core, mass_kg=1.2 * rot.core.mass_kg))
    modes = synthesize(rot, "branched", n_modes=4, relative_noise=NOISE, seed=1,
                       truth=reference_truth(heavy, "branched", {"Kc": KC_TRUE})).modes
    d = diagnose(rot, modes, noise_model="measured")
    assert d.causes[0] in ("core_mass", "ring_mass")
    assert d.heldout is not None and d.heldout.labels == (1, 2, 3, 4)
    assert len(d.heldout.fold_causes) == 4
    assert d.heldout_error_after_pct < d.heldout_error_before_pct
