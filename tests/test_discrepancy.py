"""Hidden-effect tests of :func:`rotor_id.discrepancy.diagnose`.

Synthetic "measured" frequencies come from the exact, mesh-free reference solver
(:mod:`rotor_id.reference`), which shares no code with any model the diagnosis
builds (no FE element, no extension modifier), and each hidden mechanism is
written in the reference's own terms (:mod:`rotor_id.reference.mechanisms`, or a
changed geometry through :func:`rotor_id.synthetic.reference_truth`):

========================  ===================================================  =========================
mechanism (candidate)     truth (reference terms)                              magnitude check
========================  ===================================================  =========================
core_mass                 the Rotor's ``core.mass_kg`` x 1.2 (geometry)        core_mass_factor
shaft_modulus             shaft EI x 1.08 with kappa G A kept (G kept); the    shaft_modulus_factor
                          core beam keeps the nominal E. The candidate scales
                          E *and* G together (tolerance 4 %)
end_mass_left             a rigid hub of 2 % of the rotor's mass at x = 0,     end_mass_kg
                          diametral inertia m r^2/4 (r the shaft's) (the
                          candidate: a rigid body at x = 0). The same hub
                          with its CG overhanging the end: named, the forms
                          it cannot tell apart noted, the overhung form's
                          mass and overhang measured
core_shear                every core span's kappa G A x 0.05                   core_shear_factor
contact_profile           a step profile: end zones of 20 % of the stack each  smooth form: a > 0.4 (stiff
                          2x, the middle 1/3x (mean 1), not the candidate's    ends); lost-zone forms: a
                          quadratic (its L2 projection is a = 0.8)             loose middle
interface_rotation        the reference's rotational layer, Kr = 1e9 N m/rad   Kr within half a decade
spurious_mode             a "torsional" frequency inserted between bending     excluded label, Kc
                          modes 2 and 3
========================  ===================================================  =========================

The tests hand ``diagnose`` only the rotor file and the measured modes; the
truth's values are used only to check the answer.

The data state their noise exactly (std_hz), so the diagnoses are told it (``noise_model="measured"``);
the error budget, the default sigma, is tested in tests/test_diagnosis_rules.py.
"""

from __future__ import annotations

import functools
from dataclasses import replace

import numpy as np
import pytest

from diagnosis_cases import with_spurious  # the shared spurious-peak builder (same NOISE)
from rotor_id.discrepancy.diagnose import ALPHA, diagnose
from rotor_id.io import load_rotor
from rotor_id.io.modes_csv import MeasuredModes
from rotor_id.paper.tables import rotors_dir
from rotor_id.reference import ReferenceRotor
from rotor_id.reference.mechanisms import map_spans, scaled_beam, with_core_beam, with_end_body, with_layer_factor
from rotor_id.synthetic import reference_truth, synthesize

# ------------------------------------------------------------------ settings
ROTORS = ("225IIP", "560IIP")  # 70 kg on a 0.8 m shaft vs 1890 kg on 3.2 m
KC_TRUE = 3.0e10
N_MODES = 4
NOISE = 0.003  # relative std of the measured frequencies (given to diagnose as std_hz)
SEEDS = (1, 2)

CORE_MASS_FACTOR = 1.2
SHAFT_E_FACTOR = 1.08
END_MASS_FRACTION = 0.02  # of the rotor's total mass
END_HUB_RADIUS = 1.0  # the hub's radius / the end shaft segment's radius (diametral inertia m r^2 / 4)
CORE_SHEAR_FACTOR = 0.05
#: step profile of the layer: (end factor, middle factor, length fraction of each end zone)
STEP_END_FACTOR, STEP_MID_FACTOR, STEP_END_FRACTION = 2.0, 1.0 / 3.0, 0.2  # 0.4*2 + 0.6/3 = 1
KR_TRUE = 1.0e9

#: Relative tolerances on the recovered magnitudes (noise 0.3 %; they include the representation
#: differences: end_mass's inertia and split, core_shear's other kappa, shaft_modulus's G kept).
TOL = {"core_mass": 0.06, "shaft_modulus": 0.04, "end_mass_left": 0.15, "core_shear": 0.15}
#: The overhang of the hub's CG (its radius) from the overhung_point form (inertia about the CG by the rule 0
#: while the truth's is m r^2/4): measured 8.5 % (225IIP) and 5.3 % (560IIP) off at seed 1.
OVERHANG_TOL = 0.2
#: Kr within this many decades.
KR_DECADES = 0.3
#: The step profile's L2 projection on the candidate's quadratic is a = 0.8; stiff ends must give a clearly > 0.
CONTACT_A_MIN = 0.4
#: In a lost-zone form the soft middle (60 % of the stack at a third of the stiffness) must show as contact
#: lost in the middle: a lost fraction of at least this, centred within CONTACT_CENTRE_TOL of mid-stack.
CONTACT_LOST_MIN, CONTACT_CENTRE_TOL = 0.1, 0.15
#: Kc (the base parameter) within this relative error where it is checked.
KC_TOL = 0.15

#: False alarms on clean data: with ALPHA = 5 % the count over N seeds is Binomial(N, 0.05)
#: (mean 2 of 40); P(X >= 5 | N=40, p=0.05) = 4.8 %, so allowing 4 of 40 keeps a correct test
#: failing this check less than one run in twenty.
FALSE_ALARM_SEEDS = tuple(range(100, 140))
FALSE_ALARM_MAX = 4

#: Candidate pairs measured not separable on a rotor (both pass the noise test and their chi2 lie within
#: ALTERNATIVE_DELTA_AIC of each other) for the truths of this file: there the truth may be named
#: among the alternatives instead of on top. Found by running the cases: on 225IIP a stiffer shaft
#: (E x 1.08) is matched within the noise by a softer core in shear as well.
#: Both rotors are mirror-symmetric (segments, centred core, equal rings), so their frequencies cannot tell
#: which end carries a mass (exactly equal chi2).
#: On 560IIP a 20 % heavier core is matched within the noise by heavier shorting rings (they hang at the
#: core's faces): a material/geometry pair the diagnosis must report as alternatives (found by running).
NOT_SEPARABLE = {("225IIP", frozenset({"shaft_modulus", "core_shear"})),
                 ("225IIP", frozenset({"end_mass_left", "end_mass_right"})),
                 ("560IIP", frozenset({"end_mass_left", "end_mass_right"})),
                 ("560IIP", frozenset({"core_mass", "ring_mass"}))}

EXTENSION_PARAMETER = {"core_mass": "core_mass_factor", "shaft_modulus": "shaft_modulus_factor",
                       "end_mass_left": "end_mass_left_kg", "core_shear": "core_shear_factor",
                       "contact_profile": "contact_profile_a", "interface_rotation": "Kr"}
MECHANISMS = tuple(EXTENSION_PARAMETER)


@functools.lru_cache(maxsize=None)
def rotor(name: str):
    return load_rotor(rotors_dir() / f"{name}.toml")


# ------------------------------------------------------------ truth builders
def _step_zones(rot) -> tuple[tuple[float, float, float], ...]:
    """(x_start, x_end, factor) of the step contact profile along the stack."""
    core = rot.core
    a, b = core.start_m, core.end_m
    end = STEP_END_FRACTION * core.length_m
    return ((a, a + end, STEP_END_FACTOR), (a + end, b - end, STEP_MID_FACTOR), (b - end, b, STEP_END_FACTOR))


def truth_reference(name: str, mechanism: str | None) -> ReferenceRotor:
    """The exact reference of rotor ``name`` (branched, Kc = KC_TRUE) with ``mechanism`` hidden in it."""
    rot = rotor(name)
    base = reference_truth(rot, "branched", {"Kc": KC_TRUE})
    if mechanism is None:
        return base
    if mechanism == "core_mass":
        heavy = replace(rot, core=replace(rot.core, mass_kg=CORE_MASS_FACTOR * rot.core.mass_kg))
        return reference_truth(heavy, "branched", {"Kc": KC_TRUE})
    if mechanism == "shaft_modulus":
        return map_spans(base, base.x_start_m, base.x_end_m,
                         lambda s: replace(s, shaft=scaled_beam(s.shaft, bending=SHAFT_E_FACTOR)))
    if mechanism == "end_mass_left":
        m = END_MASS_FRACTION * rot.total_mass_kg
        r = 0.5 * rot.segments[0].outer_diameter_m * END_HUB_RADIUS
        return with_end_body(base, side="left", mass_kg=m, diametral_inertia_kg_m2=0.25 * m * r * r)
    if mechanism == "overhung_end_mass":
        m = END_MASS_FRACTION * rot.total_mass_kg
        r = 0.5 * rot.segments[0].outer_diameter_m * END_HUB_RADIUS
        return with_end_body(base, side="left", mass_kg=m, diametral_inertia_kg_m2=0.25 * m * r * r, overhang_m=r)
    if mechanism == "core_shear":
        return with_core_beam(base, shear=CORE_SHEAR_FACTOR)
    if mechanism == "contact_profile":
        out = base
        for a, b, factor in _step_zones(rot):
            out = with_layer_factor(out, a, b, factor)
        return out
    if mechanism == "interface_rotation":
        return reference_truth(rot, "branched", {"Kc": KC_TRUE, "Kr": KR_TRUE})
    raise ValueError(mechanism)


def measured(name: str, mechanism: str | None, seed: int) -> MeasuredModes:
    """Noisy frequencies of the truth (Kc = KC_TRUE), std_hz given."""
    return synthesize(rotor(name), "branched", n_modes=N_MODES, relative_noise=NOISE, seed=seed,
                      truth=truth_reference(name, mechanism)).modes


# ------------------------------------------------------------------- checks
def named(d, mechanism: str) -> bool:
    """The mechanism is the top cause, or among the alternatives."""
    return d.causes == (mechanism,) or (d.verdict == "discrepancy" and mechanism in d.alternatives)


def _fit_of(d, mechanism: str):
    """The diagnosis's refit of ``mechanism`` alone."""
    return next(c for c in d.candidates if c.causes == (mechanism,))


def _check_named(name: str, d, mechanism: str):
    """Top cause, or an alternative of a pair recorded as not separable (and shown so by the data)."""
    assert d.verdict == "discrepancy", (name, mechanism, d.base_p_value)
    if d.causes == (mechanism,):
        return _fit_of(d, mechanism)
    if mechanism.startswith("end_mass_") and d.causes == ("end_mass",):
        # a mirror-symmetric rotor seen in frequencies alone: the side undetermined, both sides the alternatives
        assert d.sides == {"end_mass": "undetermined"} and {"end_mass_left", "end_mass_right"} <= set(d.alternatives)
        return d.chosen
    assert mechanism in d.alternatives, (name, mechanism, d.causes, d.alternatives)
    assert len(d.causes) == 1 and (name, frozenset({d.causes[0], mechanism})) in NOT_SEPARABLE, (name, d.causes)
    truth_fit, chosen = _fit_of(d, mechanism), d.chosen
    assert truth_fit.p_value >= ALPHA and chosen.p_value >= ALPHA and abs(truth_fit.chi2 - chosen.chi2) < 2.0
    return truth_fit


def _check_magnitude(mechanism: str, fit, rot) -> None:
    if mechanism == "contact_profile":
        if fit.forms["contact_profile"] == "smooth":
            assert fit.estimates["contact_profile_a"] > CONTACT_A_MIN
        else:
            assert fit.forms["contact_profile"] in ("loose_middle", "lost_zone"), fit.forms
            assert fit.estimates["contact_lost_fraction"] > CONTACT_LOST_MIN
            centre = fit.estimates.get("contact_lost_centre", 0.5)
            assert abs(centre - 0.5) < CONTACT_CENTRE_TOL
        return
    side = fit.causes[0] if mechanism.startswith("end_mass_") else mechanism  # an undetermined side: the fit's end
    value = fit.estimates[EXTENSION_PARAMETER[side] if side in EXTENSION_PARAMETER else f"{side}_kg"]
    if mechanism == "core_mass":
        assert value == pytest.approx(CORE_MASS_FACTOR, rel=TOL[mechanism])
    elif mechanism == "shaft_modulus":
        assert value == pytest.approx(SHAFT_E_FACTOR, rel=TOL[mechanism])
    elif mechanism == "end_mass_left":
        assert value == pytest.approx(END_MASS_FRACTION * rot.total_mass_kg, rel=TOL[mechanism])
    elif mechanism == "core_shear":
        assert value == pytest.approx(CORE_SHEAR_FACTOR, rel=TOL[mechanism])
    elif mechanism == "interface_rotation":
        assert abs(np.log10(value / KR_TRUE)) < KR_DECADES
    else:  # pragma: no cover
        raise AssertionError(mechanism)


# -------------------------------------------------------------------- tests
@pytest.mark.parametrize("name", ROTORS)
@pytest.mark.parametrize("mechanism", MECHANISMS)
def test_hidden_mechanism_is_named_and_measured(name, mechanism):
    d = diagnose(rotor(name), measured(name, mechanism, SEEDS[0]), heldout=False, noise_model="measured")
    fit = _check_named(name, d, mechanism)
    _check_magnitude(mechanism, fit, rotor(name))
    assert fit.estimates["Kc"] == pytest.approx(KC_TRUE, rel=0.25)  # the link stiffness survives (0.25: profile)


@pytest.mark.parametrize("name", ROTORS)
def test_overhung_end_body_is_named(name):
    """A hub whose CG overhangs the shaft end by its radius: named as an end mass (either side: symmetric rotors)."""
    d = diagnose(rotor(name), measured(name, "overhung_end_mass", SEEDS[0]), heldout=False, noise_model="measured")
    _check_named(name, d, "end_mass_left")


@pytest.mark.parametrize("name", ROTORS)
def test_overhung_end_body_mass_is_measured_by_the_overhung_form(name):
    """Four frequencies do not tell a body on the end node with inertia (rigid_body) from one overhung
    (overhung_point): the diagnosis says so in its notes, and the overhung form measures the hub.

    Measured before the overhung forms existed: the rigid_body form gives 1.83 of 1.40 kg (225IIP)
    and 45.4 of 37.8 kg (560IIP), the overhang's coupling m e showing as extra mass and inertia."""
    rot = rotor(name)
    d = diagnose(rot, measured(name, "overhung_end_mass", SEEDS[0]), heldout=False, noise_model="measured")
    assert d.causes == ("end_mass",) and d.sides == {"end_mass": "undetermined"}, d.causes  # mirror-symmetric rotors
    side = d.chosen.causes[0]  # the end the estimates are given at
    assert side in ("end_mass_left", "end_mass_right"), d.chosen.causes
    assert any("cannot tell apart" in n and "overhung" in n for n in d.notes) or d.forms[side].startswith("overhung")
    fit = next(c for c in d.candidates if c.causes == (side,) and c.forms[side] == "overhung_point")
    assert fit.estimates[f"{side}_kg"] == pytest.approx(END_MASS_FRACTION * rot.total_mass_kg, rel=TOL["end_mass_left"])
    r = 0.5 * rot.segments[0].outer_diameter_m * END_HUB_RADIUS
    assert fit.estimates[f"{side}_overhang_m"] == pytest.approx(r, rel=OVERHANG_TOL)


def test_heavy_end_hub_with_inertia_is_named():
    """A 5 kg hub with inertia m r^2/4 at the end of 225IIP (7 % of the rotor's mass).

    Before the end-mass candidates carried an inertia this was 'unexplained' (p = 0.0033)."""
    rot = rotor("225IIP")
    r = 0.5 * rot.segments[0].outer_diameter_m
    truth = with_end_body(reference_truth(rot, "branched", {"Kc": KC_TRUE}), side="left", mass_kg=5.0,
                          diametral_inertia_kg_m2=5.0 * r * r / 4)
    data = synthesize(rot, "branched", n_modes=N_MODES, relative_noise=NOISE, seed=SEEDS[0], truth=truth).modes
    d = diagnose(rot, data, heldout=False, noise_model="measured")
    assert d.causes == ("end_mass",) and d.sides == {"end_mass": "undetermined"}  # 225IIP is mirror-symmetric
    side = d.chosen.causes[0]
    assert d.estimates[f"{side}_kg"] == pytest.approx(5.0, rel=TOL["end_mass_left"])


@pytest.mark.parametrize("name", ROTORS)
def test_spurious_frequency_is_set_aside(name):
    seed = SEEDS[1]
    data, label = with_spurious(measured(name, None, seed), after=2, seed=seed)
    d = diagnose(rotor(name), data, heldout=False, noise_model="measured")
    assert d.verdict == "discrepancy"
    assert d.excluded_modes == (label,), (d.causes, d.excluded_modes)
    assert "spurious_mode" in d.causes
    assert d.estimates["Kc"] == pytest.approx(KC_TRUE, rel=KC_TOL)


@pytest.mark.parametrize("name", ROTORS)
@pytest.mark.parametrize("seed", SEEDS)
def test_clean_data_are_consistent(name, seed):
    d = diagnose(rotor(name), measured(name, None, seed), heldout=False, noise_model="measured")
    assert d.verdict == "consistent" and d.causes == () and d.excluded_modes == ()
    assert d.estimates["Kc"] == pytest.approx(KC_TRUE, rel=KC_TOL)


@pytest.mark.slow  # 23 s of a worker under load 9 (the suite 4.7x its quiet time: ~5 s)
def test_false_alarm_rate_on_clean_data():
    name = ROTORS[0]
    alarms = [s for s in FALSE_ALARM_SEEDS
              if diagnose(rotor(name), measured(name, None, s), heldout=False, noise_model="measured").verdict != "consistent"]
    assert len(alarms) <= FALSE_ALARM_MAX, alarms


def test_heldout_error_drops_for_a_clear_case():
    name = ROTORS[0]
    d = diagnose(rotor(name), measured(name, "core_mass", SEEDS[0]), heldout=True, noise_model="measured")
    assert d.causes == ("core_mass",)
    assert np.isfinite(d.heldout_error_before_pct) and np.isfinite(d.heldout_error_after_pct)
    assert d.heldout_error_after_pct < d.heldout_error_before_pct


def test_truths_differ_from_the_candidates():
    """No inverse crime: the candidate at the truth's own value reproduces the truth only to the FE's mesh error.

    (The former FE truth of core_mass equalled the candidate to 1e-9.) The frequencies differ
    by more than 1e-5 (the FE's discretisation) and by less than 0.5 % (the same physics).
    """
    from rotor_id.models import build_model
    from rotor_id.modal.eigen import solve_modes
    from rotor_id.reference import solve_reference

    name = ROTORS[0]
    rot = rotor(name)
    truth = solve_reference(truth_reference(name, "core_mass"), N_MODES).frequencies_hz
    candidate = solve_modes(build_model(rot, "branched", extensions=("core_mass",)), [KC_TRUE, CORE_MASS_FACTOR],
                            N_MODES).frequencies_hz
    gap = np.max(np.abs(candidate / truth - 1))
    print(f"\ncore_mass: candidate at the true values vs the reference truth, max |rel| = {gap:.2e}")
    assert 1e-5 < gap < 5e-3
    # the end hub's inertia is another representation than the candidate's point mass
    truth = solve_reference(truth_reference(name, "end_mass_left"), N_MODES).frequencies_hz
    ext = solve_modes(build_model(rot, "branched", extensions=("end_mass_left",)), [KC_TRUE, END_MASS_FRACTION * rot.total_mass_kg, 0.0, 0.0],
                      N_MODES).frequencies_hz
    assert np.max(np.abs(truth / ext - 1)) > 1e-4
