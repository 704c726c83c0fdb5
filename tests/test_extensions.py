"""Candidate model extensions: neutral at their defaults, exact sensitivities, and the physics each one names.

References are independent of the extension code: closed forms (a pure stiffness
scale moves every eigenvalue by the same factor; the frequency equation of a
free-free beam carrying a rigid end body, solved here), energies of prescribed
motions evaluated from the definition, the base model of a rotor rebuilt with
the changed geometry (another route through the geometry), and central finite
differences. The modifier object's own checks are in tests/test_models_modifiers.py.
"""

from __future__ import annotations

import numpy as np
import pytest

from rotor_id.errors import ModelError
from rotor_id.geometry import Core, Material, Ring, Rotor, ShaftSegment
from rotor_id.models import EXTENSIONS, build_model
from rotor_id.modal import frequency_sensitivities, solve_modes

NEUTRAL_RTOL = 1e-9  # extension at its defaults vs the base model (eigen-solver noise ~1e-11)
FD_RTOL = 1e-5  # exact sensitivity vs finite differences, relative to the column's largest entry
FD_STEP = 1e-3  # relative step (of the value, or of the range for a parameter at 0), 5-point stencil
SCALE_RTOL = 1e-9  # stiffness scaled by c: eigenvalues scale by c
PROFILE_MESH_RTOL = 2e-2  # midpoint-rule error of the contact profile's total at the default mesh

STEEL = Material(2.05e11, 0.29, 7850.0)
ROTOR = Rotor(
    "ext-test", STEEL,
    (ShaftSegment(0.30, 0.065), ShaftSegment(0.20, 0.081), ShaftSegment(0.30, 0.065)),
    core=Core(start_m=0.30, length_m=0.20, outer_diameter_m=0.21, mass_kg=35.0, yoke_diameter_m=0.13),
    rings=(Ring("left", 0.02, 0.2, 2.0, 0.01), Ring("right", 0.02, 0.2, 2.0, 0.01)),
)
BASE_VALUES = {"equivalent": 0.3, "unbranched": 1.2e10, "branched": 5e10}
#: A value of each extension parameter away from its default, for sensitivity checks.
PROBE = {"core_shear_factor": 0.05, "Kr": 1e7, "contact_profile_a": 0.4, "contact_lost_fraction": 0.3,
         "contact_lost_centre": 0.4, "core_mass_factor": 1.15, "shaft_modulus_factor": 0.9,
         "end_mass_left_kg": 3.0, "end_mass_left_inertia_kg_m2": 0.02, "end_mass_left_overhang_m": 0.05,
         "end_mass_right_kg": 2.0, "end_mass_right_inertia_kg_m2": 0.03, "end_mass_right_overhang_m": 0.04,
         "shaft_diameter_factor_left": 1.04, "shaft_diameter_factor_right": 0.97, "core_offset_m": 0.02,
         "core_length_factor": 1.06, "ring_mass_factor": 1.4}

CASES = [(base, ext) for ext, e in EXTENSIONS.items() for base in e.applies_to]


def _values(model, base: str, **overrides) -> np.ndarray:
    """The model's defaults with the base parameter at BASE_VALUES and ``overrides`` by name."""
    values = model.default_values()
    values[0] = BASE_VALUES[base]
    for name, v in overrides.items():
        values[model.parameter_names.index(name)] = v
    return values


def _frequencies(rotor, base: str, extensions=(), n_modes: int = 4, **values) -> np.ndarray:
    model = build_model(rotor, base, extensions=tuple(extensions))
    return solve_modes(model, _values(model, base, **values), n_modes).frequencies_hz


@pytest.mark.parametrize("base,ext", CASES, ids=[f"{b}+{e}" for b, e in CASES])
def test_extension_is_neutral_at_its_defaults(base, ext):
    f0 = solve_modes(build_model(ROTOR, base), [BASE_VALUES[base]]).frequencies_hz
    model = build_model(ROTOR, base, extensions=(ext,))
    values = model.default_values()
    values[0] = BASE_VALUES[base]
    f1 = solve_modes(model, values).frequencies_hz
    np.testing.assert_allclose(f1, f0, rtol=NEUTRAL_RTOL)


@pytest.mark.parametrize("base,ext", CASES, ids=[f"{b}+{e}" for b, e in CASES])
def test_extension_sensitivities_match_central_differences(base, ext):
    model = build_model(ROTOR, base, extensions=(ext,))
    p = _values(model, base, **{name: PROBE[name] for name in model.parameter_names[1:]})
    exact = frequency_sensitivities(solve_modes(model, p))
    for j, spec in enumerate(model.parameters):
        h = FD_STEP * (abs(p[j]) if p[j] != 0 else spec.upper - spec.lower)

        def f(step):
            q = p.copy()
            q[j] += step
            return solve_modes(model, q).frequencies_hz

        fd = (-f(2 * h) + 8 * f(h) - 8 * f(-h) + f(-2 * h)) / (12 * h)
        np.testing.assert_allclose(exact[:, j], fd, rtol=0, atol=FD_RTOL * np.abs(fd).max())


def _five_point(f, x: float, h: float, direction: int) -> np.ndarray:
    """df/dx by a 5-point stencil: central (direction 0), or one-sided (4th order) into the bounds (+1 / -1)."""
    if direction:
        h = direction * h
        return (-25 * f(x) + 48 * f(x + h) - 36 * f(x + 2 * h) + 16 * f(x + 3 * h) - 3 * f(x + 4 * h)) / (12 * h)
    return (-f(x + 2 * h) + 8 * f(x + h) - 8 * f(x - h) + f(x - 2 * h)) / (12 * h)


NEUTRAL_FD_STEP = 1e-3  # of the probe magnitude (modes 3 and 4 veer: larger steps see their curvature)
SOLVER_NOISE = 1e-11  # relative noise of a frequency from the eigen-solver (NEUTRAL_RTOL's note)


@pytest.mark.parametrize("base,ext", CASES, ids=[f"{b}+{e}" for b, e in CASES])
def test_extension_sensitivities_at_the_neutral_point_match_finite_differences(base, ext):
    # what a screening linearised at the base model sees; a parameter whose default is a bound is differenced
    # one-sided into the bounds. Kr's default (1e-2 N m/rad, "negligible" by design) moves the frequencies
    # below the solver's noise and is checked away from it only (the probe test above).
    model = build_model(ROTOR, base, extensions=(ext,))
    p = _values(model, base)
    exact = frequency_sensitivities(solve_modes(model, p))
    f0 = solve_modes(model, p).frequencies_hz
    probe = (None, *EXTENSIONS[ext].probe_values(ROTOR))
    for j, spec in enumerate(model.parameters):
        if j == 0 or spec.name == "Kr":
            continue
        scale = abs(probe[j] - spec.default) or (spec.upper - spec.lower)  # the mechanism's plausible magnitude
        h = NEUTRAL_FD_STEP * scale

        def f(x):
            q = p.copy()
            q[j] = x
            return solve_modes(model, q).frequencies_hz

        direction = 1 if p[j] == spec.lower else (-1 if p[j] == spec.upper else 0)
        fd = _five_point(f, p[j], h, direction)
        noise = 20 * SOLVER_NOISE * f0.max() / h  # what the stencil makes of the solver's noise
        np.testing.assert_allclose(exact[:, j], fd, rtol=0, atol=FD_RTOL * np.abs(fd).max() + noise)


def test_shaft_modulus_scales_every_eigenvalue_when_the_shaft_carries_all_stiffness():
    # equivalent model at pt = 0: all stiffness is the shaft's, so E and G times c give lambda times c
    c = 1.17
    model = build_model(ROTOR, "equivalent", extensions=("shaft_modulus",))
    lam1 = solve_modes(model, [0.0, 1.0]).eigenvalues
    lam2 = solve_modes(model, [0.0, c]).eigenvalues
    np.testing.assert_allclose(lam2 / lam1, c, rtol=SCALE_RTOL)


@pytest.mark.parametrize("base", ["equivalent", "unbranched", "branched"])
def test_core_ring_and_end_masses_change_the_carried_mass_by_exactly_their_amount(base):
    model = build_model(ROTOR, base, extensions=("core_mass", "end_mass_left", "end_mass_right", "ring_mass"))
    values = _values(model, base, core_mass_factor=1.2, end_mass_left_kg=4.0, end_mass_left_inertia_kg_m2=0.05,
                     end_mass_right_kg=1.5, ring_mass_factor=1.5)
    rings = sum(r.mass_kg for r in ROTOR.rings)
    expected = ROTOR.total_mass_kg + 0.2 * ROTOR.core.mass_kg + 4.0 + 1.5 + 0.5 * rings
    assert model.total_mass_kg(values) == pytest.approx(expected, rel=1e-9)


def _relative_motion(model, component: int) -> np.ndarray:
    """Unit deflection (component 0) or rotation (1) of the core's nodes, the shaft at rest."""
    v = np.zeros(model.n_dof)
    v[2 * np.asarray(model.node_groups["core"]) + component] = 1.0
    return v


def test_contact_profile_keeps_kc_the_total_link_stiffness():
    # the profile is normalised on the mesh: exact at any mesh, for smooth profiles and lost contact alike
    kc = 5e10
    for h in (None, ROTOR.shaft_length_m / 400):
        model = build_model(ROTOR, "branched", extensions=("contact_profile",), element_length_m=h)
        v = _relative_motion(model, 0)  # the core translated rigidly against the shaft: energy Kc/2
        for a, lost, centre in ((-0.4, 0.0, 0.5), (0.0, 0.0, 0.5), (0.9, 0.0, 0.5), (0.0, 0.4, 0.5), (0.3, 0.6, 0.0),
                                (0.0, 0.25, 0.125)):
            k, _ = model.matrices([kc, a, lost, centre])
            assert v @ k @ v == pytest.approx(kc, rel=1e-12)


def test_contact_profile_sign_moves_stiffness_to_the_end_plates():
    kc = 5e10
    model = build_model(ROTOR, "branched", extensions=("contact_profile",))
    core_nodes = np.asarray(model.node_groups["core"])
    x = model.node_x_m[core_nodes]
    ends = np.abs(x - x.mean()) > 0.4 * ROTOR.core.length_m
    k_uniform, _ = model.matrices([kc, 0.0, 0.0, 0.5])
    # the change of the link terms on the core's deflections: positive a stiffens the end plates
    change = lambda a: np.diag(model.matrices([kc, a, 0.0, 0.5])[0] - k_uniform)[2 * core_nodes]  # noqa: E731
    assert np.all(change(0.8)[ends] > 0) and np.all(change(0.8)[~ends][2:-2] < 0)
    assert np.all(change(-0.4)[ends] < 0) and np.all(change(-0.4)[~ends][2:-2] > 0)


def _link_energy(model, values, s_lo: float, s_hi: float) -> float:
    """Twice the link energy of the core moved by 1 against the shaft at the core nodes with s_lo <= s <= s_hi.

    The layer is linear in Kc: its part of K is K(2 Kc) - K(Kc), free of the core beam's own bending.
    """
    core_nodes = np.asarray(model.node_groups["core"])
    s = (model.node_x_m[core_nodes] - ROTOR.core.start_m) / ROTOR.core.length_m
    v = np.zeros(model.n_dof)
    v[2 * core_nodes[(s >= s_lo - 1e-12) & (s <= s_hi + 1e-12)]] = 1.0
    doubled = np.array(values, dtype=float)
    doubled[0] *= 2.0
    return float(v @ (model.matrices(doubled)[0] - model.matrices(values)[0]) @ v)


#: (pattern, lost fraction, centre, stretches inside the lost zone, stretches of remaining contact), in s
LOST_PATTERNS = [
    ("loose_middle", 0.4, 0.5, [(0.4, 0.6)], [(0.0, 0.2), (0.8, 1.0)]),
    ("loose_left", 0.3, 0.10, [(0.0, 0.15)], [(0.35, 0.85)]),
    ("loose_right", 0.3, 0.90, [(0.85, 1.0)], [(0.15, 0.65)]),
    ("loose_ends", 0.5, 0.0, [(0.0, 0.15), (0.85, 1.0)], [(0.35, 0.65)]),
]


#: Core elements of the fine contact-profile model the lost-contact patterns share.
LOST_CONTACT_ELEMENTS = 240


@pytest.fixture(scope="module")
def fine_contact_model():
    """The branched model with a contact profile on a fine core mesh, built once: the costly part (6.3 s
    of the four tests' 7.7 s under load 7.4), and the same for every pattern (the pattern is in the
    parameter values, not in the model)."""
    return build_model(ROTOR, "branched", extensions=("contact_profile",),
                       element_length_m=ROTOR.core.length_m / LOST_CONTACT_ELEMENTS)


@pytest.mark.parametrize("pattern,lost,centre,lost_zones,contact", LOST_PATTERNS, ids=[p[0] for p in LOST_PATTERNS])
def test_lost_contact_carries_nothing_in_its_zone_and_kc_over_the_rest(pattern, lost, centre, lost_zones, contact,
                                                                        fine_contact_model):
    # reference from the definition: a relative motion inside the lost zone stores nothing; one over a stretch of
    # remaining contact of length l stores Kc / (1 - lost) * l / L, plus k h / 3 for each ramp element at an
    # inner end of the stretch. The stretches keep 0.1 L (five edge widths) from the zone's edges.
    kc, n = 5e10, LOST_CONTACT_ELEMENTS
    model = fine_contact_model
    values = [kc, 0.0, lost, centre]
    for lo, hi in lost_zones:
        assert _link_energy(model, values, lo, hi) < 2e-2 * kc * (hi - lo)  # edge tails: e^-5 of 1/(1-lost)
    for lo, hi in contact:
        ramps = (lo > 0) + (hi < 1)
        expected = kc / (1.0 - lost) * ((hi - lo) + ramps / (3.0 * n))
        assert _link_energy(model, values, lo, hi) == pytest.approx(expected, rel=1e-2)


def test_lost_contact_changes_smoothly_with_its_length():
    # a smoothed step integrated exactly over each element: the frequencies have no kink as an edge crosses a node
    model = build_model(ROTOR, "branched", extensions=("contact_profile",))
    lengths = np.linspace(0.2, 0.3, 41)
    f = np.array([solve_modes(model, [5e10, 0.0, lost, 0.5]).frequencies_hz for lost in lengths])
    second = np.abs(np.diff(f, 2, axis=0))
    assert np.all(second.max(axis=0) < 5.0 * np.median(second, axis=0) + 1e-9 * f[0])


def test_interface_rotation_adds_exactly_kr_to_a_relative_rotation():
    model = build_model(ROTOR, "branched", extensions=("interface_rotation",))
    v = _relative_motion(model, 1)
    k_lo, _ = model.matrices([5e10, 1e-2])
    k_hi, _ = model.matrices([5e10, 1e9])
    assert v @ (k_hi - k_lo) @ v == pytest.approx(1e9 - 1e-2, rel=1e-9)


def test_a_softer_core_in_shear_lowers_every_frequency_and_rotational_links_raise_them():
    shear = build_model(ROTOR, "branched", extensions=("core_shear",))
    f_iso = solve_modes(shear, [5e10, 1.0]).frequencies_hz
    f_soft = solve_modes(shear, [5e10, 0.01]).frequencies_hz
    assert np.all(f_soft < f_iso)
    rot = build_model(ROTOR, "branched", extensions=("interface_rotation",))
    assert np.all(solve_modes(rot, [5e10, 1e10]).frequencies_hz > solve_modes(rot, [5e10, 1e-2]).frequencies_hz)


def test_extensions_are_refused_where_they_do_not_apply():
    with pytest.raises(ModelError, match="does not apply"):
        build_model(ROTOR, "equivalent", extensions=("core_shear",))
    with pytest.raises(ModelError, match="unknown extension"):
        build_model(ROTOR, "branched", extensions=("no_such_thing",))
    with pytest.raises(ModelError, match="takes no extensions"):
        build_model(ROTOR, "shaft", extensions=("end_mass_left",))
    with pytest.raises(ModelError, match="twice"):
        build_model(ROTOR, "branched", extensions=("end_mass_left", "end_mass_left"))
    ringless = Rotor("bare", STEEL, ROTOR.segments, core=ROTOR.core)
    with pytest.raises(ModelError, match="no shorting rings"):
        build_model(ringless, "branched", extensions=("ring_mass",))


def test_several_extensions_combine_with_their_parameters_in_order():
    model = build_model(ROTOR, "branched", extensions=("core_shear", "end_mass_left"))
    assert model.parameter_names == ("Kc", "core_shear_factor", "end_mass_left_kg", "end_mass_left_inertia_kg_m2",
                                     "end_mass_left_overhang_m")
    assert model.name == "branched+core_shear+end_mass_left"


@pytest.mark.parametrize("name", list(EXTENSIONS))
def test_every_form_of_a_family_names_its_own_parameters_within_bounds(name):
    ext = EXTENSIONS[name]
    specs = {p.name: p for p in ext.parameters(ROTOR)}
    forms = ext.family(ROTOR)
    assert forms
    for form in forms.values():
        assert form.free and set(form.free) <= set(specs) and not set(form.free) & set(form.fixed)
        for key, v in {**form.fixed, **form.start}.items():
            assert specs[key].lower <= v <= specs[key].upper, (name, key, v)
        assert set(form.start) <= set(form.free)
    assert any(set(f.free) == set(specs) for f in forms.values())  # the whole family is one of its forms


def test_the_registry_names_are_the_cause_names_of_the_diagnosis():
    assert set(EXTENSIONS) == {"end_mass_left", "end_mass_right", "contact_profile", "interface_rotation", "core_shear",
                               "core_mass", "shaft_modulus", "shaft_diameter_left", "shaft_diameter_right",
                               "core_position", "core_length", "ring_mass"}
