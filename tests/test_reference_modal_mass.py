"""Modal masses of the exact reference modes against closed forms and an independent exact identity.

* uniform free-free Euler-Bernoulli beam: with ``phi'''' = beta^4 phi``,
  differentiating ``F = x (beta^4 phi^2 - 2 phi' phi''' + phi''^2) + 3 phi phi''' - phi' phi''``
  gives ``F' = 4 beta^4 phi^2``; free ends (``phi'' = phi''' = 0``) leave
  ``int_0^L phi^2 dx = L phi(L)^2 / 4``. With ``phi(0) = 2`` (the textbook
  normalisation ``cosh + cos - sigma (sinh + sin)``, ``|phi(L)| = 2``) that is
  ``L``: the modal mass is the beam's mass. The solver scales ``|w(0)| = 1``, so
  ``m_r = rhoA L / 4`` for every mode (the identity itself is checked by quadrature
  of the closed-form shape);
* rigid bodies on a light beam: three point masses (``m_r = 2 m a^2 + M b^2``
  with ``a / b = -M / (2 m)``), and two bodies with inertia and overhang
  (``v^T M v`` of the hand-built 4x4 eigenvector, scaled to the solver's ``w(0)``);
* core beams and layers (no closed form): the exact dynamic stiffness obeys
  ``u^T dD/d(omega^2) u = -m_r`` at a natural frequency (the kinetic-energy
  integral of the exact member shape functions, Richards & Leung 1977), checked
  by central differences of the assembled ``D`` on bundled rotors;
* secondary, not as the reference: the FE's mass-normalised shapes on an 8x mesh.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

from rotor_id.io import load_rotor
from rotor_id.reference import (Beam, ReferenceRotor, RigidBody, Span, from_rotor, mass_normalised_deflection_at,
                                modal_masses, solve_reference)

ROTORS = Path(__file__).resolve().parents[1] / "measurements" / "rotors"
EB_BETA_L = np.array([4.730040744862704, 7.853204624095838, 10.995607838001671, 14.137165491257464])
E, NU, RHO = 2.05e11, 0.29, 7850.0
G = E / (2 * (1 + NU))
LIGHT = 1e-9  # beam mass / body mass: the beam adds ~1e-9 to the modal mass


def _bar(outer: float, *, shear: bool = True, rotary: bool = True) -> Beam:
    area, inertia = math.pi / 4 * outer**2, math.pi / 64 * outer**4
    kappa = 6 * (1 + NU) ** 2 / (7 + 12 * NU + 4 * NU**2)  # Hutchinson, solid circle
    return Beam(E * inertia, kappa * G * area if shear else math.inf, RHO * area, RHO * inertia if rotary else 0.0)


def _single(beam: Beam, length: float, bodies=()) -> ReferenceRotor:
    return ReferenceRotor("bar", (Span(0.0, length, shaft=beam),), bodies=tuple(bodies))


def test_the_free_free_identity_by_quadrature_of_the_closed_form():
    """int_0^L phi^2 = L for phi = cosh + cos - sigma (sinh + sin), phi(0) = 2 (no solver involved)."""
    for beta_l in EB_BETA_L:
        sigma = (math.cosh(beta_l) - math.cos(beta_l)) / (math.sinh(beta_l) - math.sin(beta_l))
        phi = lambda x: math.cosh(beta_l * x) + math.cos(beta_l * x) - sigma * (math.sinh(beta_l * x) + math.sin(beta_l * x))  # noqa: E731
        assert phi(0.0) == 2.0 and abs(abs(phi(1.0)) - 2.0) < 1e-9
        assert scipy.integrate.quad(lambda x: phi(x) ** 2, 0.0, 1.0, epsabs=1e-13, epsrel=1e-13)[0] == pytest.approx(1.0, rel=1e-9)


@pytest.mark.parametrize("length", [0.4, 1.0, 6.0])
def test_euler_bernoulli_modal_mass_is_a_quarter_of_the_beam_mass(length):
    beam = _bar(0.05, shear=False, rotary=False)
    modes = solve_reference(_single(beam, length), n_modes=4)
    assert np.allclose(np.abs(modes.deflection_at([0.0, length])), 1.0, atol=1e-9)  # the scaling the closed form assumes
    got = modal_masses(modes) / (beam.mass_per_length_kg_m * length / 4)
    print(f"\nEB L = {length}: m_r / (rhoA L / 4) - 1 = {' '.join(f'{v:+.2e}' for v in got - 1)}")
    np.testing.assert_allclose(got, 1.0, rtol=1e-9)


def test_quadrature_is_converged():
    """Twelve Gauss points per member (the default) against 24, on a Timoshenko bar and a branched rotor."""
    for modes in (solve_reference(_single(_bar(0.1), 0.3), 4),
                  solve_reference(from_rotor(load_rotor(ROTORS / "225IIP.toml"), "branched", 2e10), 4)):
        rel = modal_masses(modes, quadrature_points=24) / modal_masses(modes) - 1
        print(f"\n24 / 12 points - 1: {' '.join(f'{v:+.1e}' for v in rel)}")
        assert np.max(np.abs(rel)) < 1e-12


def test_three_point_masses_on_a_light_beam():
    length, m, big_m = 1.0, 3.0, 5.0
    bar = _bar(0.04)
    beam = Beam(bar.bending_stiffness_n_m2, bar.shear_stiffness_n, LIGHT * m / length, 0.0)
    bodies = [RigidBody("shaft", 0.0, m), RigidBody("shaft", length / 2, big_m), RigidBody("shaft", length, m)]
    modes = solve_reference(_single(beam, length, bodies), n_modes=1)
    b = modes.deflection_at([length / 2])[0, 0]
    a = -big_m / (2 * m) * b
    expected = 2 * m * a * a + big_m * b * b
    got = modal_masses(modes)[0]
    print(f"\nthree masses: m_r / closed form - 1 = {got / expected - 1:+.2e}")
    assert got == pytest.approx(expected, rel=1e-7)


@pytest.mark.parametrize("offsets", [(0.0, 0.0), (-0.08, 0.15), (0.05, -0.02)])
def test_two_bodies_with_inertia_and_overhang(offsets):
    """v^T M v for the hand-built 4x4 problem (exact static stiffness K of the light beam, body mass matrices M)."""
    length = L = 0.6
    bar = _bar(0.05)
    ei, kga = bar.bending_stiffness_n_m2, bar.shear_stiffness_n
    phi = 12 * ei / (kga * L**2)
    c = ei / (L**3 * (1 + phi))
    k = c * np.array([[12, 6 * L, -12, 6 * L], [6 * L, (4 + phi) * L**2, -6 * L, (2 - phi) * L**2],
                      [-12, -6 * L, 12, -6 * L], [6 * L, (2 - phi) * L**2, -6 * L, (4 + phi) * L**2]])
    bodies = [RigidBody("shaft", 0.0, 4.0, 0.03, offsets[0]), RigidBody("shaft", L, 7.0, 0.05, offsets[1])]
    mass = np.zeros((4, 4))
    for i, body in enumerate(bodies):
        e, mb = body.offset_m, body.mass_kg
        mass[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[mb, mb * e], [mb * e, mb * e * e + body.diametral_inertia_kg_m2]]
    _, vec = scipy.linalg.eigh(k, mass)
    modes = solve_reference(_single(Beam(ei, kga, LIGHT * 4.0 / length, 0.0), length, bodies), n_modes=2)
    w0 = modes.deflection_at([0.0])[0]
    expected = [(v * w / v[0]) @ mass @ (v * w / v[0]) for v, w in zip(vec[:, 2:].T, w0)]
    got = modal_masses(modes)
    print(f"\ntwo bodies {offsets}: m_r / hand formula - 1 = {' '.join(f'{v:+.2e}' for v in got / expected - 1)}")
    np.testing.assert_allclose(got, expected, rtol=1e-7)


def _dynamic_stiffness_derivative_masses(modes) -> np.ndarray:
    """-u^T dD/d(omega^2) u by central differences (step 1e-4 omega^2) of the assembled physical D."""
    disc = modes.discretisation
    g, scale = disc.physical_factor(), disc.stiffness_scale_n_m2 / disc.length_scale_m**3
    out = []
    for k, f_hz in enumerate(modes.frequencies_hz):
        w2 = (2 * math.pi * f_hz) ** 2
        h = 1e-4 * w2
        u = modes.nodal_shapes[:, k] / g  # the scaled matrix's DOFs
        dp, dm = (u @ disc.matrix(math.sqrt(w2 + s * h)) @ u for s in (1.0, -1.0))
        out.append(-scale * (dp - dm) / (2 * h))
    return np.array(out)


@pytest.mark.parametrize("name,model,value,kr", [("225IIP", "branched", 2e10, 0.0), ("560IIP", "branched", 5.1e10, 3e6),
                                                  ("355IIP_A", "branched", 1e9, 0.0), ("400IIP", "unbranched", 12e9, 0.0),
                                                  ("450IVP", "equivalent", 0.3, 0.0)])
def test_quadrature_agrees_with_the_dynamic_stiffness_derivative(name, model, value, kr):
    """Two exact routes to m_r: quadrature of the field, and the derivative of D (rings as bodies, core beams, layers)."""
    modes = solve_reference(from_rotor(load_rotor(ROTORS / f"{name}.toml"), model, value, interface_rotation_n_m_rad=kr), 4)
    got, other = modal_masses(modes), _dynamic_stiffness_derivative_masses(modes)
    print(f"\n{name} {model}: quadrature / dD/domega^2 - 1 = {' '.join(f'{v:+.1e}' for v in got / other - 1)} (m_r {np.round(got, 3)} kg)")
    # measured 1e-11 to 1e-10; the central difference's truncation (h^2 ~ 1e-8 relative) bounds it
    np.testing.assert_allclose(got, other, rtol=1e-7)


@pytest.mark.parametrize("model,value", [("branched", 2e10), ("unbranched", 12e9)])
def test_fe_mass_normalised_shapes_on_a_fine_mesh_agree(model, value):
    """Secondary consistency only: the FE (8x mesh) phi^T M phi = 1 shapes against w / sqrt(m_r)."""
    from rotor_id.fe.mesh import DEFAULT_ELEMENTS_ALONG_SHAFT
    from rotor_id.modal import solve_modes
    from rotor_id.models import build_model
    from rotor_id.models.base import ModelOptions

    rotor = load_rotor(ROTORS / "225IIP.toml")
    x = np.linspace(0.0, rotor.shaft_length_m, 13)
    fe = build_model(rotor, model, ModelOptions(element_length_m=rotor.shaft_length_m / (8 * DEFAULT_ELEMENTS_ALONG_SHAFT)))
    fe_modes = solve_modes(fe, [value], 4)
    ref = mass_normalised_deflection_at(solve_reference(from_rotor(rotor, model, value), 4), x)
    fe_phi = fe_modes.surface_deflection_at(x)
    fe_phi = fe_phi * np.sign(np.sum(fe_phi * ref, axis=0))
    rel = np.max(np.abs(fe_phi - ref), axis=0) / np.max(np.abs(ref), axis=0)
    print(f"\n225IIP {model}: max |FE 8x - reference| / max |reference| per mode = {' '.join(f'{v:.1e}' for v in rel)}")
    assert np.all(rel < 1e-3)  # measured 4e-6 to 3e-5: the 8x mesh's own error (its frequencies are within 3e-5)


def test_impact_test_receptances_are_the_mass_normalised_closed_form():
    """End to end: ``rotor_impact_test`` on a uniform Euler-Bernoulli bar (noise 0) against the modal superposition
    of the closed-form shapes mass-normalised as derived above, phi = 2 Phi / sqrt(rhoA L) with max |Phi| = 1."""
    from rotor_id.synthetic_frf import free_free_beam_shapes, modal_superposition_accelerance, rotor_impact_test

    length = 1.2
    beam = _bar(0.04, shear=False, rotary=False)
    x = np.linspace(0.0, length, 7)
    eb_hz = EB_BETA_L**2 * math.sqrt(beam.bending_stiffness_n_m2 / beam.mass_per_length_kg_m) / length**2 / (2 * math.pi)
    f_max = 0.5 * (eb_hz[2] + eb_hz[3])
    freq, h, true_hz = rotor_impact_test(None, "shaft", positions_m=x, f_max_hz=f_max, df_hz=5.0, reference_index=2,
                                         noise=0.0, truth=_single(beam, length))
    shapes, _ = free_free_beam_shapes(x, length_m=length, n_modes=3)
    phi = 2.0 * shapes / math.sqrt(beam.mass_per_length_kg_m * length)
    expected = modal_superposition_accelerance(freq, natural_hz=eb_hz[:3], damping_ratios=[0.01] * 3,
                                               response_shapes=phi, reference_shapes=phi[2:3])
    np.testing.assert_allclose(true_hz, eb_hz[:3], rtol=1e-8)
    err = np.max(np.abs(h - expected)) / np.max(np.abs(expected))
    print(f"\nimpact test on the EB bar: max |H - closed form| / max |H| = {err:.1e}")
    assert err < 1e-7


def test_impact_test_values_by_name_or_vector_and_bad_values():
    from rotor_id.errors import ModelError
    from rotor_id.synthetic_frf import rotor_impact_test

    rotor = load_rotor(ROTORS / "225IIP.toml")
    x = np.linspace(0.0, rotor.shaft_length_m, 5)
    kw = dict(positions_m=x, f_max_hz=2000.0, df_hz=20.0, noise=0.0)
    _, h_vec, f_vec = rotor_impact_test(rotor, "branched", [2e10], **kw)
    _, h_map, f_map = rotor_impact_test(rotor, "branched", {"Kc": 2e10}, **kw)
    np.testing.assert_array_equal(h_vec, h_map)
    np.testing.assert_allclose(f_map, solve_reference(from_rotor(rotor, "branched", 2e10), f_map.size).frequencies_hz, rtol=1e-12)
    with pytest.raises(ModelError, match="one parameter, Kc"):
        rotor_impact_test(rotor, "branched", [2e10, 1e6], **kw)
    with pytest.raises(ModelError, match="no parameter"):
        rotor_impact_test(rotor, "shaft", [1.0], **kw)
    with pytest.raises(ModelError, match="valid: Kc, Kr"):
        rotor_impact_test(rotor, "branched", {"kc": 2e10}, **kw)
