"""The exact reference solver against closed forms and independent counts (never against the FE).

* free-free Euler-Bernoulli closed form (beta L roots of cos cosh = 1) to 1e-8;
* the free-free Timoshenko frequency equation, derived and solved here in its
  symmetric/antisymmetric halves (2x2 determinants), to 1e-8;
* rigid-body limits: three point masses on a light beam (closed form), two rigid
  bodies with inertia and overhang on a light beam (4x4 hand-built K, M);
* the Wittrick-Williams count against the closed-form count; the member
  subdivision rule against each member's actual clamped-clamped frequency;
  invariance under subdivision; close and exactly crossing modes (the
  symmetric branched 225IIP), and the core rattling on a soft layer;
* the shear coefficients against the papers' closed-form limits.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
from scipy.optimize import brentq

from rotor_id.errors import ModelError
from rotor_id.io import load_rotor
from rotor_id.reference import Beam, ReferenceRotor, RigidBody, Span, count_roots, from_rotor, solve_reference
from rotor_id.reference.discretise import discretise
from rotor_id.reference.dynamic_stiffness import clamped_lower_bound_rad_s, member_transfer, state_matrix, subdivisions
from rotor_id.reference.sections import cowper_hollow_circle, hutchinson_hollow_circle

ROTORS = Path(__file__).resolve().parents[1] / "measurements" / "rotors"
EB_BETA_L = np.array([4.730040744862704, 7.853204624095838, 10.995607838001671, 14.137165491257464])
CLOSED_FORM_RTOL = 1e-8  # the figure; measured agreement is 1e-14 to 1e-11
E, NU, RHO = 2.05e11, 0.29, 7850.0
G = E / (2 * (1 + NU))


def _fmt(values) -> str:
    return " ".join(f"{v:+.2e}" for v in np.atleast_1d(values))


def _round_bar(length, outer, inner=0.0, shear=True, rotary=True) -> Beam:
    area = math.pi / 4 * (outer**2 - inner**2)
    inertia = math.pi / 64 * (outer**4 - inner**4)
    kappa = hutchinson_hollow_circle(outer / 2, inner / 2, NU)
    return Beam(E * inertia, kappa * G * area if shear else math.inf, RHO * area, RHO * inertia if rotary else 0.0)


def _single(beam: Beam, length: float, bodies=()) -> ReferenceRotor:
    return ReferenceRotor("bar", (Span(0.0, length, shaft=beam),), bodies=tuple(bodies))


# ============================================================ 1. Euler-Bernoulli
@pytest.mark.parametrize("length", [0.3, 1.0, 7.0])
def test_euler_bernoulli_free_free_closed_form(length):
    beam = _round_bar(length, 0.05, shear=False, rotary=False)
    got = solve_reference(_single(beam, length), n_modes=4).frequencies_hz
    expected = EB_BETA_L**2 * math.sqrt(beam.bending_stiffness_n_m2 / beam.mass_per_length_kg_m) / length**2 / (2 * math.pi)
    print(f"\nreference/EB closed form - 1, L = {length}: {_fmt(got / expected - 1)}")
    np.testing.assert_allclose(got, expected, rtol=CLOSED_FORM_RTOL)


def test_euler_bernoulli_mode_shape_closed_form():
    """First free-free mode: w ~ cosh bx + cos bx - sigma (sinh bx + sin bx), sigma = (cosh bL - cos bL)/(sinh bL - sin bL)."""
    length = 1.0
    beam = _round_bar(length, 0.05, shear=False, rotary=False)
    modes = solve_reference(_single(beam, length), n_modes=1)
    x = np.linspace(0, length, 23)
    b = EB_BETA_L[0] / length
    sigma = (math.cosh(b * length) - math.cos(b * length)) / (math.sinh(b * length) - math.sin(b * length))
    w = np.cosh(b * x) + np.cos(b * x) - sigma * (np.sinh(b * x) + np.sin(b * x))
    w /= w[0]
    got = modes.deflection_at(x)[:, 0]
    np.testing.assert_allclose(got / got[0], w, atol=1e-9)
    np.testing.assert_allclose(modes.rotation_at(x)[:, 0] / got[0], np.gradient(w, x), atol=2e-2)  # psi = w' (EB), coarse FD


# ============================================================ 2. Timoshenko
def _entire(z, x):
    """C = cosh(sqrt(z) x), S = sinh(sqrt(z) x)/sqrt(z): real and entire in z (z < 0: cos, sin/b)."""
    if z > 0:
        s = math.sqrt(z)
        return math.cosh(s * x), math.sinh(s * x) / s
    if z < 0:
        b = math.sqrt(-z)
        return math.cos(b * x), math.sin(b * x) / b
    return 1.0, x


def _timoshenko_halves(omega, length, ei, kga, ra, ri):
    """Free-free frequency functions of the symmetric and antisymmetric modes (x from the middle).

    kGA (w'' - psi') + rhoA w^2 w = 0, EI psi'' + kGA (w' - psi) + rhoI w^2 psi = 0;
    exp(s x) with z = s^2: kGA EI z^2 + w^2 (kGA rhoI + rhoA EI) z + rhoA w^2 (rhoI w^2 - kGA) = 0,
    two real roots. With r = rhoA w^2/kGA, q = z + r: symmetric w = C, psi = q S; antisymmetric
    w = z S, psi = q C. Free end at x = h = L/2: psi' = 0 and w' - psi = 0, giving
    sym: q1 C1 S2 - q2 C2 S1 = 0 and anti: q1 z1 S1 C2 - q2 z2 S2 C1 = 0 (the common factor -r dropped).
    """
    h, w2 = 0.5 * length, omega * omega
    a, b, c = kga * ei, w2 * (kga * ri + ra * ei), ra * w2 * (ri * w2 - kga)
    d = math.sqrt(b * b - 4 * a * c)
    z1, z2 = (-b + d) / (2 * a), 2 * c / (-b + d) if (-b + d) != 0 else (-b - d) / (2 * a)
    r = ra * w2 / kga
    q1, q2 = z1 + r, z2 + r
    (c1, s1), (c2, s2) = _entire(z1, h), _entire(z2, h)
    return q1 * c1 * s2 - q2 * c2 * s1, q1 * z1 * s1 * c2 - q2 * z2 * s2 * c1


def _timoshenko_free_free_hz(n, length, beam, f_max_hz, n_grid=4000):
    args = (length, beam.bending_stiffness_n_m2, beam.shear_stiffness_n, beam.mass_per_length_kg_m, beam.rotary_inertia_per_length_kg_m)
    omega = np.linspace(1e-3, 2 * math.pi * f_max_hz, n_grid)
    roots = []
    for half in (0, 1):
        vals = np.array([_timoshenko_halves(o, *args)[half] for o in omega])
        for i in np.nonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))[0]:
            roots.append(brentq(lambda o: _timoshenko_halves(o, *args)[half], omega[i], omega[i + 1], xtol=1e-13, rtol=1e-15))
    roots = np.sort(roots)
    assert roots.size >= n
    return roots[:n] / (2 * math.pi)


@pytest.mark.parametrize("slenderness,inner_ratio", [(3.0, 0.0), (2.0, 0.6), (10.0, 0.3)])
def test_timoshenko_free_free_frequency_equation(slenderness, inner_ratio):
    outer = 0.1
    length = slenderness * outer
    beam = _round_bar(length, outer, inner_ratio * outer)
    got = solve_reference(_single(beam, length), n_modes=4).frequencies_hz
    expected = _timoshenko_free_free_hz(4, length, beam, 1.3 * got[-1])
    eb = EB_BETA_L**2 * math.sqrt(beam.bending_stiffness_n_m2 / beam.mass_per_length_kg_m) / length**2 / (2 * math.pi)
    print(f"\nL/D={slenderness}, d/D={inner_ratio}: reference/Timoshenko equation - 1 = {_fmt(got / expected - 1)}; "
          f"Timoshenko/EB - 1 = {_fmt(expected / eb - 1)}")
    assert np.all(expected < eb)  # the frequency equation is the Timoshenko one, not EB
    np.testing.assert_allclose(got, expected, rtol=CLOSED_FORM_RTOL)


# ============================================================ 3. rigid-body limits
LIGHT = 1e-9  # beam mass / body mass in the rigid-body limits: its effect on omega is ~1e-9


def test_three_point_masses_on_a_light_beam():
    """m at each end, M in the middle: omega^2 = k (2m + M)/(2 m M), 1/k = L^3/(48 EI) + L/(4 kGA)."""
    length, m, big_m = 1.0, 3.0, 5.0
    bar = _round_bar(length, 0.04)
    ei, kga = bar.bending_stiffness_n_m2, bar.shear_stiffness_n
    beam = Beam(ei, kga, LIGHT * m / length, 0.0)
    bodies = [RigidBody("shaft", 0.0, m), RigidBody("shaft", length / 2, big_m), RigidBody("shaft", length, m)]
    got = solve_reference(_single(beam, length, bodies), n_modes=1).frequencies_hz[0]
    k = 1.0 / (length**3 / (48 * ei) + length / (4 * kga))
    expected = math.sqrt(k * (2 * m + big_m) / (2 * m * big_m)) / (2 * math.pi)
    print(f"\nthree masses: reference/closed form - 1 = {got / expected - 1:+.2e}")
    assert got == pytest.approx(expected, rel=1e-7)


@pytest.mark.parametrize("offsets", [(0.0, 0.0), (-0.08, 0.15), (0.05, -0.02)])
def test_two_bodies_with_inertia_and_overhang(offsets):
    """Two rigid bodies (mass, inertia about the CG, CG off the station) on a light Timoshenko beam.

    Hand formula: K is the beam's exact static stiffness on (w1, psi1, w2, psi2)
    (12 EI/(L^3 (1+phi)) etc., phi = 12 EI/(kGA L^2)), M = blockdiag([[m, m e], [m e, m e^2 + I]]).
    """
    length = 0.6
    bar = _round_bar(length, 0.05)
    ei, kga = bar.bending_stiffness_n_m2, bar.shear_stiffness_n
    phi = 12 * ei / (kga * length**2)
    c = ei / (length**3 * (1 + phi))
    L = length
    k = c * np.array([[12, 6 * L, -12, 6 * L], [6 * L, (4 + phi) * L**2, -6 * L, (2 - phi) * L**2],
                      [-12, -6 * L, 12, -6 * L], [6 * L, (2 - phi) * L**2, -6 * L, (4 + phi) * L**2]])
    bodies = [RigidBody("shaft", 0.0, 4.0, 0.03, offsets[0]), RigidBody("shaft", length, 7.0, 0.05, offsets[1])]
    m = np.zeros((4, 4))
    for i, b in enumerate(bodies):
        e = b.offset_m
        m[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[b.mass_kg, b.mass_kg * e], [b.mass_kg * e, b.mass_kg * e * e + b.diametral_inertia_kg_m2]]
    lam = scipy.linalg.eigh(k, m, eigvals_only=True)
    expected = np.sqrt(lam[2:]) / (2 * math.pi)  # two rigid modes at 0
    beam = Beam(ei, kga, LIGHT * 4.0 / length, 0.0)
    got = solve_reference(_single(beam, length, bodies), n_modes=2).frequencies_hz
    print(f"\ntwo bodies, offsets {offsets}: reference/hand formula - 1 = {_fmt(got / expected - 1)}")
    np.testing.assert_allclose(got, expected, rtol=1e-7)


# ============================================================ 4. counting and subdivision
def test_wittrick_williams_count_matches_the_closed_form_count():
    length = 1.0
    beam = _round_bar(length, 0.05, shear=False, rotary=False)
    rotor = _single(beam, length)
    scale = math.sqrt(beam.bending_stiffness_n_m2 / beam.mass_per_length_kg_m) / length**2
    exact = EB_BETA_L**2 * scale
    disc = discretise(rotor, 1.5 * exact[-1])
    probes = np.concatenate([np.linspace(0.05, 1.45, 57) * exact[-1], exact * (1 - 1e-9), exact * (1 + 1e-9)])
    for omega in probes:
        assert count_roots(disc, omega) == 2 + int(np.count_nonzero(exact < omega)), omega


@pytest.mark.parametrize("layer", [0.0, 1e9, 1e12])
def test_subdivision_rule_bounds_every_members_clamped_frequency(layer):
    """The proven bound lies below the member's actual first clamped-clamped frequency (where T12 is singular).

    Only members whose transfer matrix is well conditioned over the grid (growth
    exponent max |Re eig(A)| L below 12) are checked: longer ones give det(T12) no
    reliable sign (and are never used: :func:`subdivisions` keeps it under 3).
    """
    shaft, core = _round_bar(0.3, 0.08), _round_bar(0.3, 0.2, 0.08)
    span = Span(0.0, 0.3, shaft=shaft, core=core if layer else None, layer_n_m2=layer)
    checked = 0
    for length in (0.005, 0.01, 0.02, 0.05, 0.3, 1.0):
        bound = min(clamped_lower_bound_rad_s(b, length) for b in ((shaft, core) if layer else (shaft,)))
        if np.abs(np.linalg.eigvals(state_matrix(span, 6.0 * bound)).real).max() * length > 12.0:
            continue
        checked += 1
        n = 4 if layer else 2
        det = lambda w: np.linalg.det(member_transfer(span, length, w)[:n, n:])  # noqa: E731
        grid = np.linspace(1.0, 6.0 * bound, 600)
        vals = np.array([det(w) for w in grid])
        first = grid[np.nonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))[0][0]]
        print(f"\nlayer {layer:g}, L = {length}: bound / first clamped-clamped = {bound / first:.3f}")
        assert bound < first
    assert checked >= 2
    assert subdivisions(span, 0.3, 0.99 * clamped_lower_bound_rad_s(shaft, 0.3)) >= 1


@pytest.mark.parametrize("model,value", [("shaft", None), ("equivalent", 0.2), ("unbranched", 2e10), ("branched", 5.1e10), ("branched", 1e7)])
def test_frequencies_and_shapes_do_not_depend_on_the_subdivision(model, value):
    rotor = load_rotor(ROTORS / "225IIP.toml")
    ref = from_rotor(rotor, model, value)
    base = solve_reference(ref, 4)
    x = np.linspace(0.0, rotor.shaft_length_m, 17)
    for refine in (2, 3):
        other = solve_reference(ref, 4, subdivision_factor=refine)
        # rtol: a root is found to eps ||D|| / |d lambda / d omega|; measured 2.3e-11 for the
        # core rattling at 57 Hz (Kc = 1e7, a small slope), 1e-13 and below otherwise
        np.testing.assert_allclose(other.frequencies_hz, base.frequencies_hz, rtol=1e-9)
        np.testing.assert_allclose(other.deflection_at(x, "surface"), base.deflection_at(x, "surface"), atol=1e-8)


# ============================================================ 5. close and crossing modes
R225 = load_rotor(ROTORS / "225IIP.toml")


def _symmetry(modes, length):
    """+1 for a symmetric shape, -1 for an antisymmetric one (shaft deflection at mirrored stations)."""
    x = np.linspace(0.0, 0.45 * length, 9)
    a, b = modes.deflection_at(x), modes.deflection_at(length - x)
    return np.sign(np.sum(a * b, axis=0))


def _branches(kc):
    modes = solve_reference(from_rotor(R225, "branched", kc), 4)
    sym = _symmetry(modes, R225.shaft_length_m)
    return modes, sym


def test_exactly_crossing_modes_are_found_twice_and_never_doubled():
    """225IIP is symmetric: modes 3 (symmetric) and 4 (antisymmetric) cross at Kc ~ 1.56e10 N/m."""
    def gap(log_kc):
        modes, sym = _branches(10**log_kc)
        f = modes.frequencies_hz
        return f[2] - f[3] if sym[2] > 0 else f[3] - f[2]  # symmetric branch minus antisymmetric branch
    log_star = brentq(gap, 9.9, 10.5, xtol=1e-13)
    kc_star = 10**log_star
    print(f"\n225IIP branched: modes 3 and 4 cross at Kc = {kc_star:.6g} N/m")
    assert 1.4e10 < kc_star < 1.7e10
    modes, sym = _branches(kc_star)
    f = modes.frequencies_hz
    print(f"at the crossing: f3, f4 = {f[2]:.9f}, {f[3]:.9f} Hz")
    assert f[3] - f[2] < 1e-6 * f[2]
    assert f[1] < f[2] * (1 - 1e-3)
    disc = discretise(from_rotor(R225, "branched", kc_star), 2 * math.pi * 1.2 * f[3])
    w = 2 * math.pi * f[2]
    assert count_roots(disc, w * (1 - 1e-6)) == 4 and count_roots(disc, w * (1 + 1e-6)) == 6
    # either side: one symmetric and one antisymmetric mode, the order swapped
    below, above = _branches(0.8 * kc_star), _branches(1.25 * kc_star)
    assert sorted(below[1][2:].tolist()) == [-1.0, 1.0]
    assert tuple(above[1][2:]) == tuple(below[1][2:][::-1])
    assert below[0].frequencies_hz[3] > below[0].frequencies_hz[2] and above[0].frequencies_hz[3] > above[0].frequencies_hz[2]


def test_modes_near_the_crossing_stay_distinct_and_continuous():
    """On a fine Kc grid through the crossing each branch is smooth (no mode lost, doubled or jumping)."""
    kcs = np.geomspace(1.3e10, 1.85e10, 23)
    sym_branch, anti_branch = [], []
    for kc in kcs:
        modes, sym = _branches(kc)
        f = modes.frequencies_hz
        assert np.all(np.diff(f) > 0) or abs(f[3] - f[2]) < 1e-6 * f[2]
        assert sorted(sym[2:].tolist()) == [-1.0, 1.0]  # one of each: none doubled
        sym_branch.append(f[2] if sym[2] > 0 else f[3])
        anti_branch.append(f[3] if sym[2] > 0 else f[2])
    for branch in (np.array(sym_branch), np.array(anti_branch)):
        second = np.abs(np.diff(np.log(branch), 2))
        assert second.max() < 1e-3, second.max()  # a swap would jump by ~|f3 - f4|/f
    assert (sym_branch[0] - anti_branch[0]) * (sym_branch[-1] - anti_branch[-1]) < 0  # they cross


def test_core_rattling_on_a_soft_layer_matches_the_two_body_closed_forms():
    """At low Kc the core and the shaft are rigid bodies on the layer.

    Translation: omega^2 = Kc (1/m_core + 1/m_shaft); rocking about the common centre (the
    rotor is symmetric): omega^2 = Kc L^2/12 (1/I_core + 1/I_shaft), inertias about the centre.
    The beams' flexibility lowers the exact values by a relative ~ (f/f_bending)^2, which
    is proportional to Kc: the error must fall tenfold from Kc = 1e5 to 1e4 N/m.
    """
    errors = [_rattling_error(kc) for kc in (1e5, 1e4)]
    print(f"rattling vs two-body closed forms, relative error at Kc = 1e5, 1e4: {errors}")
    assert np.all(errors[0] < 3e-4)
    np.testing.assert_allclose(errors[1], 0.1 * errors[0], rtol=0.05)


def _rattling_error(kc):
    modes = solve_reference(from_rotor(R225, "branched", kc), 4)
    core, rho = R225.core, R225.material.density_kg_m3
    xc = core.start_m + core.length_m / 2
    m_core = core.mass_kg + sum(r.mass_kg for r in R225.rings)
    i_core = core.mass_kg * ((core.outer_diameter_m**2 + R225.core_bore_m**2) / 16 + core.length_m**2 / 12)
    i_core += sum(R225.ring_diametral_inertia_kg_m2(r) + r.mass_kg * (R225.ring_cg_m(r) - xc) ** 2 for r in R225.rings)
    m_shaft, i_shaft = 0.0, 0.0
    edges = R225.segment_edges_m
    for s, a, b in zip(R225.segments, edges[:-1], edges[1:]):
        mu, j = rho * s.area_m2, rho * s.second_moment_m4
        m_shaft += mu * (b - a)
        i_shaft += j * (b - a) + mu * ((b - xc) ** 3 - (a - xc) ** 3) / 3
    trans = math.sqrt(kc * (1 / m_core + 1 / m_shaft)) / (2 * math.pi)
    rock = math.sqrt(kc * core.length_m**2 / 12 * (1 / i_core + 1 / i_shaft)) / (2 * math.pi)
    expected = np.sort([trans, rock])
    print(f"\nrattling at Kc = {kc:g}: reference {modes.frequencies_hz[:2]} Hz, two-body {expected} Hz; then {modes.frequencies_hz[2:]}")
    assert modes.frequencies_hz[2] > 30 * expected[1]  # next: bending
    return np.abs(modes.frequencies_hz[:2] / expected - 1)


# ============================================================ 6. shear coefficients, inputs
@pytest.mark.parametrize("nu", [0.25, 0.29, 0.3])
def test_shear_coefficients_closed_form_limits(nu):
    assert cowper_hollow_circle(1.0, 0.0, nu) == pytest.approx(6 * (1 + nu) / (7 + 6 * nu), rel=1e-14)
    assert hutchinson_hollow_circle(1.0, 0.0, nu) == pytest.approx(6 * (1 + nu) ** 2 / (7 + 12 * nu + 4 * nu**2), rel=1e-14)
    # thin tube b -> a: Cowper 2(1+nu)/(4+3nu), Hutchinson (1+nu)/(2+nu)
    assert cowper_hollow_circle(1.0, 1.0 - 1e-9, nu) == pytest.approx(2 * (1 + nu) / (4 + 3 * nu), rel=1e-8)
    assert hutchinson_hollow_circle(1.0, 1.0 - 1e-9, nu) == pytest.approx((1 + nu) / (2 + nu), rel=1e-8)


def test_published_solid_values():
    # Cowper (1966) Table 1 and Hutchinson (2001) for a solid circle at nu = 0.3
    assert round(cowper_hollow_circle(1.0, 0.0, 0.3), 4) == 0.8864
    assert round(hutchinson_hollow_circle(1.0, 0.0, 0.3), 4) == 0.9252


@pytest.mark.parametrize("model", ["equivalent", "unbranched", "branched"])
def test_both_codes_default_to_the_papers_table5_average(model):
    """The default of each core parameter is the paper's Table 5 average (the transcription in
    measurements/paper), in the FE model and in the reference alike (pt capped at its bound)."""
    from rotor_id.core_models import core_model
    from rotor_id.models import build_model
    from rotor_id.paper.tables import table5
    from rotor_id.reference.from_rotor import pt_upper_bound

    record = core_model(model)
    assert record.default == getattr(table5()["Average"], record.paper_value_field)
    rotor = load_rotor(ROTORS / "225IIP.toml")
    expected = min(record.default, pt_upper_bound(rotor)) if model == "equivalent" else record.default
    fe_spec = build_model(rotor, model).parameters[0]
    assert (fe_spec.name, fe_spec.default) == (record.parameter, expected)
    assert from_rotor(rotor, model) == from_rotor(rotor, model, expected)
    assert from_rotor(rotor, model) != from_rotor(rotor, model, 0.5 * expected)


def test_bad_descriptions_are_model_errors():
    beam = _round_bar(1.0, 0.05)
    with pytest.raises(ModelError, match="contiguous"):
        ReferenceRotor("r", (Span(0.0, 0.5, shaft=beam), Span(0.6, 1.0, shaft=beam)))
    with pytest.raises(ModelError, match="no core beam"):
        ReferenceRotor("r", (Span(0.0, 1.0, shaft=beam),), bodies=(RigidBody("core", 0.5, 1.0),))
    with pytest.raises(ModelError, match="unknown model"):
        from_rotor(R225, "nope")
    with pytest.raises(ModelError, match="outside"):
        from_rotor(R225, "equivalent", 5.0)
    with pytest.raises(ValueError, match="core region"):
        solve_reference(from_rotor(R225, "branched"), 1).deflection_at([0.0], "core")


# ============================================================ 7. large systems (stiff layers)
# Kc = 1e15 N/m: the stiffest layer's many members (1000 unknowns), one dense eigen-solve per count (29 of
# them): 3.2 s under load 3 (the dense root search it replaced: 7.8 to 8.1 s), so not marked slow
@pytest.mark.parametrize("kc", [1e14, 1e15])
def test_band_elimination_counts_and_determinant_roots_agree_with_the_dense_path(kc):
    """A stiff layer needs many short members: counts by pivot signs and roots by the determinant
    must equal the dense eigen-solver's (counts exactly; frequencies to 1e-9: measured 8.5e-11 on one BLAS
    thread and 1.2e-10 with threaded BLAS in a CI run — round-off of the stiff-layer system at Kc = 1e15 —
    so the bound sits about 8x above the worst seen).

    Frequency k (0-based, elastic) lies within 1e-9 of the dense eigen-solver's root number k when the
    dense count (eigenvalues of D below zero) is N_RIGID + k just below it and N_RIGID + k + 1 just above:
    the dense root is bracketed by two dense solves instead of searched for (about 19 solves per root)."""
    import rotor_id.reference.solver as solver

    ref = from_rotor(R225, "branched", kc)
    banded = solve_reference(ref, 4)
    disc = banded.discretisation
    assert disc.n_dof > solver.BANDED_MIN_DOF
    w = 2 * math.pi * banded.frequencies_hz
    for omega in np.concatenate([w * (1 - 1e-7), w * (1 + 1e-7), np.linspace(5.0, disc.omega_max_rad_s, 13)]):
        assert count_roots(disc, omega, banded=True) == count_roots(disc, omega, banded=False), omega
    for k, omega in enumerate(w):
        below, above = (count_roots(disc, omega * (1 + s * 1e-9), banded=False) for s in (-1, 1))
        assert (below, above) == (solver.N_RIGID + k, solver.N_RIGID + k + 1), (k, omega)


def test_the_reference_imports_no_fe_code():
    """Independence by construction: importing the reference loads no module of fe, models or modal."""
    import subprocess
    import sys

    code = ("import sys, rotor_id.reference; "
            "print([m for m in sys.modules if m.startswith(('rotor_id.fe', 'rotor_id.models', 'rotor_id.modal'))])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == "[]", out
