"""Candidate model extensions: neutral at their defaults, exact sensitivities, and the physics each one names.

References are independent of the extension code: closed forms (a pure stiffness
scale moves every eigenvalue by the same factor), energies of prescribed motions
evaluated from the definition, and central finite differences.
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
PROBE = {"core_shear_factor": 0.05, "Kr": 1e7, "contact_profile_a": 0.4, "core_mass_factor": 1.15,
         "shaft_modulus_factor": 0.9, "end_mass_kg": 3.0}

CASES = [(base, ext) for ext, e in EXTENSIONS.items() for base in e.applies_to]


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
    p = model.default_values()
    p[0] = BASE_VALUES[base]
    p[1] = PROBE[model.parameter_names[1]]
    exact = frequency_sensitivities(solve_modes(model, p))
    for j, spec in enumerate(model.parameters):
        h = FD_STEP * (abs(p[j]) if p[j] != 0 else spec.upper - spec.lower)

        def f(step):
            q = p.copy()
            q[j] += step
            return solve_modes(model, q).frequencies_hz

        fd = (-f(2 * h) + 8 * f(h) - 8 * f(-h) + f(-2 * h)) / (12 * h)
        np.testing.assert_allclose(exact[:, j], fd, rtol=0, atol=FD_RTOL * np.abs(fd).max())


def test_shaft_modulus_scales_every_eigenvalue_when_the_shaft_carries_all_stiffness():
    # equivalent model at pt = 0: all stiffness is the shaft's, so E and G times c give lambda times c
    c = 1.17
    model = build_model(ROTOR, "equivalent", extensions=("shaft_modulus",))
    lam1 = solve_modes(model, [0.0, 1.0]).eigenvalues
    lam2 = solve_modes(model, [0.0, c]).eigenvalues
    np.testing.assert_allclose(lam2 / lam1, c, rtol=SCALE_RTOL)


@pytest.mark.parametrize("base", ["equivalent", "unbranched", "branched"])
def test_core_mass_and_end_mass_change_the_carried_mass_by_exactly_their_amount(base):
    model = build_model(ROTOR, base, extensions=("core_mass", "end_mass"))
    values = [BASE_VALUES[base], 1.2, 4.0]
    expected = ROTOR.total_mass_kg + 0.2 * ROTOR.core.mass_kg + 4.0
    assert model.total_mass_kg(values) == pytest.approx(expected, rel=1e-9)


def _relative_motion(model, component: int) -> np.ndarray:
    """Unit deflection (component 0) or rotation (1) of the core's nodes, the shaft at rest."""
    v = np.zeros(model.n_dof)
    v[2 * np.asarray(model.node_groups["core"]) + component] = 1.0
    return v


def test_contact_profile_keeps_kc_the_total_link_stiffness():
    kc = 5e10
    for h in (None, ROTOR.shaft_length_m / 400):
        model = build_model(ROTOR, "branched", extensions=("contact_profile",), element_length_m=h)
        v = _relative_motion(model, 0)  # the core translated rigidly against the shaft: energy Kc/2
        for a in (-0.4, 0.0, 0.9):
            k, _ = model.matrices([kc, a])
            tol = PROFILE_MESH_RTOL if h is None else PROFILE_MESH_RTOL / 100
            assert v @ k @ v == pytest.approx(kc, rel=tol)


def test_contact_profile_sign_moves_stiffness_to_the_end_plates():
    kc = 5e10
    model = build_model(ROTOR, "branched", extensions=("contact_profile",))
    core_nodes = np.asarray(model.node_groups["core"])
    x = model.node_x_m[core_nodes]
    ends = np.abs(x - x.mean()) > 0.4 * ROTOR.core.length_m
    k_uniform, _ = model.matrices([kc, 0.0])
    # the change of the link terms on the core's deflections: positive a stiffens the end plates
    change = lambda a: np.diag(model.matrices([kc, a])[0] - k_uniform)[2 * core_nodes]  # noqa: E731
    assert np.all(change(0.8)[ends] > 0) and np.all(change(0.8)[~ends][2:-2] < 0)
    assert np.all(change(-0.4)[ends] < 0) and np.all(change(-0.4)[~ends][2:-2] > 0)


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
        build_model(ROTOR, "shaft", extensions=("end_mass",))
    with pytest.raises(ModelError, match="twice"):
        build_model(ROTOR, "branched", extensions=("end_mass", "end_mass"))


def test_several_extensions_combine_with_their_parameters_in_order():
    model = build_model(ROTOR, "branched", extensions=("core_shear", "end_mass"))
    assert model.parameter_names == ("Kc", "core_shear_factor", "end_mass_kg")
    assert model.name == "branched+core_shear+end_mass"
