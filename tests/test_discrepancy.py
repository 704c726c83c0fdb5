"""Hidden-effect tests of :func:`rotor_id.discrepancy.diagnose`.

Synthetic "measured" frequencies come from *truth* models that differ from every
model the diagnosis builds: the truth is meshed 4x finer than the default
(:func:`rotor_id.synthetic.truth_options`; the diagnosis meshes 2x finer), and each
hidden mechanism enters through a representation that is **not** the candidate
extension's own (built here, test-locally, from
:class:`rotor_id.models.base.ModelAssembly` and the FE elements, or by changing
the rotor's geometry):

========================  ===================================================  =========================
mechanism (candidate)     truth representation                                 magnitude check
========================  ===================================================  =========================
core_mass                 the Rotor's ``core.mass_kg`` x 1.2 (geometry)        core_mass_factor
shaft_modulus             shaft E x 1.08 with G kept (nu raised); the core     shaft_modulus_factor
                          beam keeps the nominal E. The candidate scales E
                          *and* G together, so its factor lands near, not at,
                          1.08 (bending dominates; tolerance 4 %)
end_mass_left             a disc of 2 % of the rotor's mass *plus* a diametral end_mass_left_kg
                          inertia (m r^2/4, r the shaft's), split over the
                          first element's two nodes (the candidate: a rigid
                          body at x = 0)
core_shear                the core's kappa G A x 0.05 through the builders'    core_shear_factor
                          Modifiers, the core beam with the *other* shear-
                          coefficient formula (cowper vs hutchinson)
contact_profile           a step profile: end zones of 20 % of the stack each  sign of contact_profile_a
                          2x, the middle 1/3x (mean 1), not the candidate's    (stiff ends: a > 0.4)
                          quadratic (its L2 projection is a = 0.8)
interface_rotation        discrete RotationalSprings at every core node        Kr within half a decade
                          (total Kr = 1e9 N m/rad), not the distributed layer
spurious_mode             a "torsional" frequency inserted between bending     excluded label, Kc
                          modes 2 and 3
========================  ===================================================  =========================

The tests hand ``diagnose`` only the rotor file and the measured modes; the
truth's values are used only to check the answer.
"""

from __future__ import annotations

import functools
from dataclasses import replace

import numpy as np
import pytest

from rotor_id.discrepancy.diagnose import ALPHA, diagnose
from rotor_id.fe.elements import ElasticLayer, RigidDisc, RotationalSpring
from rotor_id.fe.mesh import rotor_mesh
from rotor_id.geometry import Material
from rotor_id.io import load_rotor
from rotor_id.io.modes_csv import MeasuredModes
from rotor_id.models.base import FEModel, ModelAssembly, ModelOptions, Parameter
from rotor_id.models.branched import KC_DEFAULT_N_M
from rotor_id.models.common import add_discs, add_rings, core_beam_for, core_element_indices, shaft_beam
from rotor_id.models.modifiers import NO_EXTENSIONS, Modifiers
from rotor_id.paper.tables import rotors_dir
from rotor_id.synthetic import synthesize, truth_options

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
#: Kr within this many decades.
KR_DECADES = 0.3
#: The step profile's L2 projection on the candidate's quadratic is a = 0.8; stiff ends must give a clearly > 0.
CONTACT_A_MIN = 0.4
#: Kc (the base parameter) within this relative error where it is checked.
KC_TOL = 0.15

#: False alarms on clean data: with ALPHA = 5 % the count over N seeds is Binomial(N, 0.05)
#: (mean 2 of 40); P(X >= 5 | N=40, p=0.05) = 4.8 %, so allowing 4 of 40 keeps a correct test
#: failing this check less than one run in twenty.
FALSE_ALARM_SEEDS = tuple(range(100, 140))
FALSE_ALARM_MAX = 4

#: Candidate pairs measured not separable on a rotor (both pass the noise test and their chi2 lie within
#: ALTERNATIVE_DELTA_CHI2 of each other) for the truths of this file: there the truth may be named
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
#: Needs issue 9 part 3: the contact_profile family has three parameters (smooth amplitude, lost length and
#: place); with Kc that is four against four frequencies, no degree of freedom left for the noise test, so
#: the diagnosis must fit the family's forms (Extension.family) or the shapes. Strict: it flips when fixed.
NEEDS_FORMS = {"contact_profile"}

EXTENSION_PARAMETER = {"core_mass": "core_mass_factor", "shaft_modulus": "shaft_modulus_factor",
                       "end_mass_left": "end_mass_left_kg", "core_shear": "core_shear_factor",
                       "contact_profile": "contact_profile_a", "interface_rotation": "Kr"}
MECHANISMS = tuple(EXTENSION_PARAMETER)


@functools.lru_cache(maxsize=None)
def rotor(name: str):
    return load_rotor(rotors_dir() / f"{name}.toml")


# ------------------------------------------------------------ truth builders
def _branched_truth(rot, options: ModelOptions, *, shaft_material: Material | None = None,
                    layer_factor=None, extra=None, modifiers: Modifiers = Modifiers(), core_options: ModelOptions | None = None) -> FEModel:
    """The branched model rebuilt test-locally, with hooks for hidden effects.

    ``shaft_material`` replaces the material of the shaft beams only (the core beam keeps the
    rotor's); ``layer_factor(xi)`` with xi in -1..1 along the stack scales the translational
    layer; ``extra(asm, to_core)`` adds elements; ``modifiers`` are applied to the core beam;
    ``core_options`` (e.g. another shear formula) are used for the core beam alone.
    """
    asm = ModelAssembly(rot, options, rotor_mesh(rot, options.element_length_m, options.extra_nodes_m))
    kc = asm.add_parameter(Parameter("Kc", "N/m", KC_DEFAULT_N_M, 1.0e6, 1.0e15, log_scale=True))
    shaft_rot = rot if shaft_material is None else replace(rot, material=shaft_material)
    x = asm.mesh.x_m
    for e in range(asm.mesh.n_elements):
        beam = shaft_beam(shaft_rot, options, (e, e + 1), float(x[e]), float(x[e + 1] - x[e]))
        asm.elements.append(beam)
        asm.shaft_beams.append(beam)
    elems = core_element_indices(asm)
    shaft_nodes = list(range(elems[0], elems[-1] + 2))
    core_nodes = asm.add_nodes("core", [float(x[n]) for n in shaft_nodes])
    to_core = dict(zip(shaft_nodes, core_nodes))
    core = rot.core
    for e in elems:
        length = float(x[e + 1] - x[e])
        nodes_core = (to_core[e], to_core[e + 1])
        xi = 2.0 * (0.5 * float(x[e] + x[e + 1]) - core.start_m) / core.length_m - 1.0
        k = kc / core.length_m * (1.0 if layer_factor is None else layer_factor(xi))
        core_asm = asm if core_options is None else replace(asm, options=core_options)
        asm.elements.append(core_beam_for(core_asm, modifiers, nodes_core, length, rot.material.youngs_modulus_pa))
        asm.elements.append(ElasticLayer((e, e + 1), nodes_core, length, k))
    add_rings(asm, modifiers, lambda x_plate: to_core[asm.mesh.node_at(x_plate)])
    add_discs(asm)
    if extra is not None:
        extra(asm, to_core)
    return asm.finish("truth", rot.total_mass_kg, extensions=NO_EXTENSIONS)


def _step(xi: float) -> float:
    return STEP_END_FACTOR if abs(xi) > 1.0 - 2.0 * STEP_END_FRACTION else STEP_MID_FACTOR


def truth_model(name: str, mechanism: str | None) -> tuple[FEModel, object]:
    """The truth model of rotor ``name`` with ``mechanism`` hidden in it, and the rotor it was built for."""
    rot = rotor(name)
    opts = truth_options(rot)
    if mechanism is None:
        return _branched_truth(rot, opts), rot
    if mechanism == "core_mass":
        heavy = replace(rot, core=replace(rot.core, mass_kg=CORE_MASS_FACTOR * rot.core.mass_kg))
        return _branched_truth(heavy, truth_options(heavy)), rot
    if mechanism == "shaft_modulus":
        mat = rot.material
        g = mat.shear_modulus_pa
        e_new = SHAFT_E_FACTOR * mat.youngs_modulus_pa
        stiff = Material(e_new, e_new / (2.0 * g) - 1.0, mat.density_kg_m3)  # same G
        return _branched_truth(rot, opts, shaft_material=stiff), rot
    if mechanism == "end_mass_left":
        m = END_MASS_FRACTION * rot.total_mass_kg

        def discs(asm, to_core):
            r = 0.5 * rot.segments[0].outer_diameter_m * END_HUB_RADIUS
            i_d = 0.25 * 0.5 * m * r * r
            asm.elements.append(RigidDisc(node=0, mass_kg=0.5 * m, diametral_inertia_kg_m2=i_d))
            asm.elements.append(RigidDisc(node=1, mass_kg=0.5 * m, diametral_inertia_kg_m2=i_d))

        return _branched_truth(rot, opts, extra=discs), rot
    if mechanism == "core_shear":
        other = truth_options(rot, other_shear_formula=True)
        return _branched_truth(rot, opts, modifiers=Modifiers(core_shear_factor=CORE_SHEAR_FACTOR), core_options=other), rot
    if mechanism == "contact_profile":
        return _branched_truth(rot, opts, layer_factor=_step), rot
    if mechanism == "interface_rotation":
        def springs(asm, to_core):
            share = KR_TRUE / len(to_core)
            for s, c in to_core.items():
                asm.elements.append(RotationalSpring(s, c, share))

        return _branched_truth(rot, opts, extra=springs), rot
    raise ValueError(mechanism)


@functools.lru_cache(maxsize=None)
def _truth_cached(name: str, mechanism: str | None) -> FEModel:
    return truth_model(name, mechanism)[0]


def measured(name: str, mechanism: str | None, seed: int) -> MeasuredModes:
    """Noisy frequencies of the truth (Kc = KC_TRUE), std_hz given."""
    truth = _truth_cached(name, mechanism)
    return synthesize(rotor(name), "branched", {"Kc": KC_TRUE}, n_modes=N_MODES, relative_noise=NOISE,
                      seed=seed, truth_model=truth).modes


def with_spurious(data: MeasuredModes, after: int, seed: int) -> tuple[MeasuredModes, int]:
    """Insert a frequency between modes ``after`` and ``after + 1``; relabel 1..n+1; return its label."""
    f = np.asarray(data.frequencies_hz)
    rng = np.random.default_rng(seed)
    lo, hi = f[after - 1], f[after]
    f_new = lo + (0.35 + 0.3 * rng.random()) * (hi - lo)
    freqs = np.insert(f, after, f_new)
    std = np.insert(np.asarray(data.std_hz), after, NOISE * f_new)
    label = after + 1
    return MeasuredModes(rotor=data.rotor, labels=tuple(range(1, len(freqs) + 1)), frequencies_hz=freqs,
                         std_hz=std, source=data.source + " + spurious"), label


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
    assert mechanism in d.alternatives, (name, mechanism, d.causes, d.alternatives)
    assert len(d.causes) == 1 and (name, frozenset({d.causes[0], mechanism})) in NOT_SEPARABLE, (name, d.causes)
    truth_fit, chosen = _fit_of(d, mechanism), d.chosen
    assert truth_fit.p_value >= ALPHA and chosen.p_value >= ALPHA and abs(truth_fit.chi2 - chosen.chi2) < 2.0
    return truth_fit


def _check_magnitude(mechanism: str, value: float, rot) -> None:
    if mechanism == "core_mass":
        assert value == pytest.approx(CORE_MASS_FACTOR, rel=TOL[mechanism])
    elif mechanism == "shaft_modulus":
        assert value == pytest.approx(SHAFT_E_FACTOR, rel=TOL[mechanism])
    elif mechanism == "end_mass_left":
        assert value == pytest.approx(END_MASS_FRACTION * rot.total_mass_kg, rel=TOL[mechanism])
    elif mechanism == "core_shear":
        assert value == pytest.approx(CORE_SHEAR_FACTOR, rel=TOL[mechanism])
    elif mechanism == "contact_profile":
        assert value > CONTACT_A_MIN
    elif mechanism == "interface_rotation":
        assert abs(np.log10(value / KR_TRUE)) < KR_DECADES
    else:  # pragma: no cover
        raise AssertionError(mechanism)


# -------------------------------------------------------------------- tests
@pytest.mark.parametrize("name", ROTORS)
@pytest.mark.parametrize("mechanism", [
    pytest.param(m, marks=pytest.mark.xfail(strict=True, reason="the diagnosis fits the whole 3-parameter family: "
                                            "0 degrees of freedom with 4 frequencies (issue 9 part 3)"))
    if m in NEEDS_FORMS else m for m in MECHANISMS])
def test_hidden_mechanism_is_named_and_measured(name, mechanism):
    d = diagnose(rotor(name), measured(name, mechanism, SEEDS[0]), heldout=False)
    fit = _check_named(name, d, mechanism)
    _check_magnitude(mechanism, fit.estimates[EXTENSION_PARAMETER[mechanism]], rotor(name))
    assert fit.estimates["Kc"] == pytest.approx(KC_TRUE, rel=0.25)  # the link stiffness survives (0.25: profile)


@pytest.mark.parametrize("name", ROTORS)
def test_spurious_frequency_is_set_aside(name):
    seed = SEEDS[1]
    data, label = with_spurious(measured(name, None, seed), after=2, seed=seed)
    d = diagnose(rotor(name), data, heldout=False)
    assert d.verdict == "discrepancy"
    assert d.excluded_modes == (label,), (d.causes, d.excluded_modes)
    assert "spurious_mode" in d.causes
    assert d.estimates["Kc"] == pytest.approx(KC_TRUE, rel=KC_TOL)


@pytest.mark.parametrize("name", ROTORS)
@pytest.mark.parametrize("seed", SEEDS)
def test_clean_data_are_consistent(name, seed):
    d = diagnose(rotor(name), measured(name, None, seed), heldout=False)
    assert d.verdict == "consistent" and d.causes == () and d.excluded_modes == ()
    assert d.estimates["Kc"] == pytest.approx(KC_TRUE, rel=KC_TOL)


def test_false_alarm_rate_on_clean_data():
    name = ROTORS[0]
    alarms = [s for s in FALSE_ALARM_SEEDS
              if diagnose(rotor(name), measured(name, None, s), heldout=False).verdict != "consistent"]
    assert len(alarms) <= FALSE_ALARM_MAX, alarms


def test_heldout_error_drops_for_a_clear_case():
    name = ROTORS[0]
    d = diagnose(rotor(name), measured(name, "core_mass", SEEDS[0]), heldout=True)
    assert d.causes == ("core_mass",)
    assert np.isfinite(d.heldout_error_before_pct) and np.isfinite(d.heldout_error_after_pct)
    assert d.heldout_error_after_pct < d.heldout_error_before_pct


def test_truths_differ_from_the_candidates():
    """The truth representations are not the candidate's: no extension value reproduces them exactly."""
    from rotor_id.models import build_model
    from rotor_id.modal.eigen import solve_modes

    name = ROTORS[0]
    rot = rotor(name)
    opts = truth_options(rot, ModelOptions(extensions=("core_mass",)))
    same_mesh = solve_modes(build_model(rot, "branched", opts), [KC_TRUE, CORE_MASS_FACTOR], N_MODES).frequencies_hz
    truth = solve_modes(_truth_cached(name, "core_mass"), [KC_TRUE], N_MODES).frequencies_hz
    # the heavier core through the geometry and through the factor agree (same physics, other route)
    assert truth == pytest.approx(same_mesh, rel=1e-9)
    opts = truth_options(rot, ModelOptions(extensions=("end_mass_left",)))
    ext = solve_modes(build_model(rot, "branched", opts), [KC_TRUE, END_MASS_FRACTION * rot.total_mass_kg, 0.0],
                      N_MODES).frequencies_hz
    truth = solve_modes(_truth_cached(name, "end_mass_left"), [KC_TRUE], N_MODES).frequencies_hz
    assert np.max(np.abs(truth / ext - 1)) > 1e-3  # inertia and split: another representation
