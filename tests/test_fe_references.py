"""The FE building blocks against references that do not come from the code under test.

* free-free Euler-Bernoulli closed form (beta L roots of cos(bL) cosh(bL) = 1);
* the Timoshenko free-free frequency equation, solved numerically here from the
  two coupled ODEs (its own self-check: the Euler-Bernoulli limit);
* the Timoshenko element's matrices against Gauss quadrature of the statically
  exact (interdependent) fields, built here from the beam equations;
* published shear-coefficient closed forms (Cowper 1966, Hutchinson 2001);
* kinetic energy of a rigid body at an offset, elastic-layer energy by quadrature;
* the mesh's required nodes and element size.

Run ``pytest -s`` to see the measured figures.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from rotor_id.fe.elements import ElasticLayer, RigidDisc, TimoshenkoBeam
from rotor_id.fe.mesh import DEFAULT_ELEMENTS_ALONG_SHAFT, DEFAULT_MIN_CORE_ELEMENTS, rotor_mesh
from rotor_id.fe.sections import shear_coefficient
from rotor_id.geometry import Core, Disc, Material, Ring, Rotor, ShaftSegment
from rotor_id.io import load_rotor
from rotor_id.models import build_model
from rotor_id.modal import solve_modes

# ------------------------------------------------------------------ tolerances
EB_CLOSED_FORM_RTOL = 5e-4  # FE (default mesh) vs Euler-Bernoulli closed form
TIMOSHENKO_FE_RTOL = 1e-3  # FE (L/80) vs Timoshenko frequency equation, stubby beams
TIMOSHENKO_REF_SELFCHECK_RTOL = 1e-4  # our Timoshenko reference vs EB closed form, slender beam
TIMOSHENKO_REF_EB_LIMIT_RTOL = 1e-7  # our Timoshenko reference with kGA -> inf, rho I -> 0
SLENDER_TIMOSHENKO_FE_RTOL = 1e-4  # FE vs Timoshenko reference at L/D = 100
ELEMENT_MATRIX_RTOL = 1e-12  # element matrices vs quadrature of the exact fields
SHEAR_COEFF_RTOL = 1e-12
THIN_WALL_RTOL = 1e-3  # kappa at inner/outer = 0.999 vs the thin-walled limit
SHEAR_FORMULA_MODE4_MAX_DIFF = 4e-3  # Cowper vs Hutchinson, 4th mode of a stepped shaft
ENERGY_RTOL = 1e-12

# Free-free Euler-Bernoulli: roots of cos(bL) cosh(bL) = 1 (Blevins, Table 8-1).
EB_FREE_FREE_BETA_L = np.array([4.730040745, 7.853204624, 10.99560784, 14.13716549])

E_STEEL, NU_STEEL, RHO_STEEL = 2.05e11, 0.29, 7850.0
STEEL = Material(E_STEEL, NU_STEEL, RHO_STEEL)
G_STEEL = E_STEEL / (2.0 * (1.0 + NU_STEEL))


def _fmt(values) -> str:
    return np.array2string(np.asarray(values), formatter={"float_kind": lambda v: f"{v:.2e}"})


def _section(outer: float, inner: float = 0.0) -> tuple[float, float]:
    """Area and second moment written out here (not taken from the package)."""
    return math.pi / 4.0 * (outer**2 - inner**2), math.pi / 64.0 * (outer**4 - inner**4)


def _eb_free_free_hz(length: float, ei: float, rho_a: float) -> np.ndarray:
    return EB_FREE_FREE_BETA_L**2 / (2.0 * math.pi * length**2) * math.sqrt(ei / rho_a)


def _uniform_rotor(length: float, outer: float, inner: float = 0.0) -> Rotor:
    return Rotor("uniform", STEEL, (ShaftSegment(length, outer, inner),))


# ========================================================= 1. Euler-Bernoulli
@pytest.mark.parametrize("slenderness", [10.0, 30.0])
def test_euler_bernoulli_free_free_closed_form(slenderness):
    diameter = 0.05
    length = slenderness * diameter
    area, inertia = _section(diameter)
    expected = _eb_free_free_hz(length, E_STEEL * inertia, RHO_STEEL * area)
    model = build_model(_uniform_rotor(length, diameter), "shaft", shaft_shear=False, rotary_inertia=False)
    got = solve_modes(model, n_modes=4).frequencies_hz
    rel = got / expected - 1.0
    print(f"\nEB L/D={slenderness:g}: FE/closed form - 1 = {_fmt(rel)}")
    np.testing.assert_allclose(got, expected, rtol=EB_CLOSED_FORM_RTOL)


def test_very_slender_beam_with_shear_and_rotary_inertia_matches_euler_bernoulli():
    """Shear + rotary inertia on: a very slender beam is an Euler-Bernoulli beam.

    At L/D = 100 the physical Timoshenko correction of mode 4 is about -0.24 %
    (our Timoshenko reference below says so too), more than the 0.05 % band, so
    all four modes are compared at L/D = 400 (correction < 0.02 %); at L/D = 100
    only the first mode lies inside the band (and all four are checked against
    the Timoshenko reference in :func:`test_slender_beam_fe_matches_timoshenko_reference`).
    """
    diameter = 0.02
    for slenderness, n_check in ((400.0, 4), (100.0, 1)):
        length = slenderness * diameter
        area, inertia = _section(diameter)
        expected = _eb_free_free_hz(length, E_STEEL * inertia, RHO_STEEL * area)
        got = solve_modes(build_model(_uniform_rotor(length, diameter), "shaft"), n_modes=4).frequencies_hz
        rel = got / expected - 1.0
        print(f"\nTimoshenko FE, L/D={slenderness:g}: FE/EB closed form - 1 = {_fmt(rel)}")
        np.testing.assert_allclose(got[:n_check], expected[:n_check], rtol=EB_CLOSED_FORM_RTOL)


# ===================================================== 2. Timoshenko reference
def _cosh_sinhc(z: np.ndarray, x: float) -> tuple[np.ndarray, np.ndarray]:
    """C = cosh(sqrt(z) x) and S1 = sinh(sqrt(z) x) / sqrt(z), entire in z.

    For z < 0 these are cos(b x) and sin(b x)/b with b = sqrt(-z); at z = 0, 1 and x.
    Being entire in z, they pass smoothly through the cut-off frequency, where one
    root z of the characteristic equation changes sign.
    """
    s = np.sqrt(np.asarray(z, dtype=complex))
    c = np.cosh(s * x).real
    with np.errstate(invalid="ignore", divide="ignore"):
        s1 = np.where(np.abs(s) > 0, (np.sinh(s * x) / np.where(np.abs(s) > 0, s, 1.0)).real, x)
    return c, s1


def timoshenko_free_free_determinant(omega, length, ei, kga, rho_a, rho_i):
    """det of the 4x4 free-free boundary matrix of a uniform Timoshenko beam.

    ODEs (w deflection, psi section rotation, harmonic at omega):
        kGA (w'' - psi') + rho A omega^2 w = 0
        EI psi'' + kGA (w' - psi) + rho I omega^2 psi = 0
    With w, psi ~ exp(s x): kGA EI z^2 + omega^2 (kGA rho I + rho A EI) z
    + rho A omega^2 (rho I omega^2 - kGA) = 0 in z = s^2 (two real roots, distinct).
    Per root z, with r = rho A omega^2 / kGA and q = z + r, a real basis is
        A: w = C(x),     psi = q S1(x)
        B: w = z S1(x),  psi = q C(x)
    (C' = z S1, S1' = C), valid below and above the cut-off kGA / (rho I).
    Free ends: EI psi' = 0 and kGA (w' - psi) = 0 at x = 0 and x = L;
    w' - psi = -r S1 (A) and -r C (B). Columns are normalised (a positive factor,
    so the sign of the determinant, and its zeros, are unchanged).
    """
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    w2 = omega**2
    a = kga * ei
    b = w2 * (kga * rho_i + rho_a * ei)
    c = rho_a * w2 * (rho_i * w2 - kga)
    disc = np.sqrt(b * b - 4.0 * a * c)
    roots = ((-b + disc) / (2.0 * a), (-b - disc) / (2.0 * a))
    r = rho_a * w2 / kga
    mat = np.zeros(omega.shape + (4, 4))
    for j, z in enumerate(roots):
        q = z + r
        for i, x in enumerate((0.0, length)):
            cz, s1 = _cosh_sinhc(z, x)
            mat[..., 2 * i, 2 * j] = q * cz  # psi' of basis A
            mat[..., 2 * i, 2 * j + 1] = q * z * s1  # psi' of basis B
            mat[..., 2 * i + 1, 2 * j] = -r * s1  # w' - psi of basis A
            mat[..., 2 * i + 1, 2 * j + 1] = -r * cz  # w' - psi of basis B
    mat /= np.linalg.norm(mat, axis=-2, keepdims=True)
    return np.linalg.det(mat)


def timoshenko_free_free_hz(n_modes, length, ei, kga, rho_a, rho_i, f_max_hz, n_grid=6000):
    """First ``n_modes`` elastic free-free frequencies: grid sign changes, then brentq."""
    omega = np.linspace(0.0, 2.0 * math.pi * f_max_hz, n_grid)[1:]
    det = timoshenko_free_free_determinant(omega, length, ei, kga, rho_a, rho_i)
    brackets = np.nonzero(np.sign(det[:-1]) != np.sign(det[1:]))[0]
    fn = lambda o: float(timoshenko_free_free_determinant(o, length, ei, kga, rho_a, rho_i)[0])  # noqa: E731
    roots = [brentq(fn, omega[i], omega[i + 1], xtol=1e-13, rtol=4 * np.finfo(float).eps) for i in brackets]
    assert len(roots) >= n_modes, f"only {len(roots)} roots below {f_max_hz} Hz"
    return np.array(roots[:n_modes]) / (2.0 * math.pi)


def _timoshenko_properties(outer, inner, formula):
    area, inertia = _section(outer, inner)
    kappa = shear_coefficient(inner / outer, NU_STEEL, formula)  # an input, like E and rho
    return E_STEEL * inertia, kappa * G_STEEL * area, RHO_STEEL * area, RHO_STEEL * inertia


def test_timoshenko_reference_reproduces_euler_bernoulli():
    """Self-check of the reference: the EB limit, and a physically slender beam."""
    diameter = 0.05
    length = 1000.0 * diameter
    ei, kga, rho_a, rho_i = _timoshenko_properties(diameter, 0.0, "hutchinson")
    eb = _eb_free_free_hz(length, ei, rho_a)
    slender = timoshenko_free_free_hz(4, length, ei, kga, rho_a, rho_i, 1.2 * eb[-1])
    limit = timoshenko_free_free_hz(4, length, ei, 1e8 * kga, rho_a, 1e-12 * rho_i, 1.2 * eb[-1])
    print(f"\nTimoshenko reference, L/D=1000: /EB - 1 = {_fmt(slender / eb - 1)}; "
          f"kGA->inf limit: {_fmt(limit / eb - 1)}")
    np.testing.assert_allclose(slender, eb, rtol=TIMOSHENKO_REF_SELFCHECK_RTOL)
    np.testing.assert_allclose(limit, eb, rtol=TIMOSHENKO_REF_EB_LIMIT_RTOL)


# With shear deformation the Timoshenko elements converge as h^2
# (test_models_convergence measures 2.0), so on this L/D = 3 beam the default mesh
# (shaft/50) leaves modes 3-4 0.10-0.15 % off, and L/80 brings them within 0.1 %.
# Both are asserted, each against its own stated tolerance.
TIMOSHENKO_DEFAULT_MESH_RTOL = 2e-3


@pytest.mark.parametrize(
    "elements_along", [pytest.param(None, id="default-mesh"), pytest.param(80, id="L/80")]
)
@pytest.mark.parametrize("formula", ["hutchinson", "cowper"])
@pytest.mark.parametrize("inner_ratio", [0.0, 0.6], ids=["solid", "hollow"])
def test_stubby_timoshenko_beam_matches_frequency_equation(formula, inner_ratio, elements_along):
    outer = 0.1
    inner = inner_ratio * outer
    length = 3.0 * outer  # L/D = 3
    ei, kga, rho_a, rho_i = _timoshenko_properties(outer, inner, formula)
    eb = _eb_free_free_hz(length, ei, rho_a)  # Timoshenko frequencies lie below these
    expected = timoshenko_free_free_hz(4, length, ei, kga, rho_a, rho_i, 1.2 * eb[-1])
    cutoff_hz = math.sqrt(kga / rho_i) / (2.0 * math.pi)
    h = None if elements_along is None else length / elements_along
    model = build_model(_uniform_rotor(length, outer, inner), "shaft", shear_formula=formula, element_length_m=h)
    got = solve_modes(model, n_modes=4).frequencies_hz
    rel = got / expected - 1.0
    print(f"\nL/D=3 {formula} inner/outer={inner_ratio} ({model.mesh.n_elements} elements): reference "
          f"{np.array2string(expected, precision=1)} Hz (cut-off {cutoff_hz:.0f} Hz, "
          f"{int((expected > cutoff_hz).sum())} mode(s) above), FE/ref - 1 = {_fmt(rel)}")
    assert (expected > cutoff_hz).any() or inner_ratio == 0.0  # the hollow case exercises the 2nd spectrum branch
    rtol = TIMOSHENKO_FE_RTOL if elements_along is not None else TIMOSHENKO_DEFAULT_MESH_RTOL
    np.testing.assert_allclose(got, expected, rtol=rtol)


def test_slender_beam_fe_matches_timoshenko_reference():
    diameter = 0.02
    length = 100.0 * diameter
    ei, kga, rho_a, rho_i = _timoshenko_properties(diameter, 0.0, "hutchinson")
    eb = _eb_free_free_hz(length, ei, rho_a)
    expected = timoshenko_free_free_hz(4, length, ei, kga, rho_a, rho_i, 1.2 * eb[-1])
    got = solve_modes(build_model(_uniform_rotor(length, diameter), "shaft"), n_modes=4).frequencies_hz
    print(f"\nL/D=100: Timoshenko ref/EB - 1 = {_fmt(expected / eb - 1)}, "
          f"FE/ref - 1 = {_fmt(got / expected - 1)}")
    np.testing.assert_allclose(got, expected, rtol=SLENDER_TIMOSHENKO_FE_RTOL)


def _exact_field_element(length, ei, kga, rho_a, rho_i, n_gauss=8):
    """Element K and M from the statically exact fields, by Gauss quadrature.

    With no distributed load: EI psi'' + kGA (w' - psi) = 0 and (kGA (w' - psi))' = 0,
    so psi is quadratic, psi = a0 + a1 x + a2 x^2, and w' = psi - (EI/kGA) psi''.
    The four coefficients (a0, a1, a2, w0) are fixed by the nodal (w1, psi1, w2, psi2).
    """
    s = ei / kga

    def fields(x):
        w = np.array([x, x * x / 2.0, x**3 / 3.0 - 2.0 * s * x, 1.0])
        psi = np.array([1.0, x, x * x, 0.0])
        dpsi = np.array([0.0, 1.0, 2.0 * x, 0.0])
        gamma = np.array([0.0, 0.0, -2.0 * s, 0.0])  # w' - psi
        return w, psi, dpsi, gamma

    coeff = np.linalg.inv(np.array([fields(0.0)[0], fields(0.0)[1], fields(length)[0], fields(length)[1]]))
    k, m = np.zeros((4, 4)), np.zeros((4, 4))
    for g, wg in zip(*np.polynomial.legendre.leggauss(n_gauss)):
        x, weight = 0.5 * length * (g + 1.0), 0.5 * length * wg
        w, psi, dpsi, gamma = (f @ coeff for f in fields(x))
        k += weight * (ei * np.outer(dpsi, dpsi) + kga * np.outer(gamma, gamma))
        m += weight * (rho_a * np.outer(w, w) + rho_i * np.outer(psi, psi))
    return k, m


@pytest.mark.parametrize("length", [0.5, 0.05, 0.005])
def test_timoshenko_element_matrices_are_consistent_with_exact_fields(length):
    """The interdependent-interpolation element is the exact-field Ritz element.

    (So its O(h^2) mesh convergence with shear on, see test_models_convergence,
    is a property of the element - the shear strain is constant per element -
    not an error in its matrices.)
    """
    ei, kga, rho_a, rho_i = _timoshenko_properties(0.065, 0.0, "hutchinson")
    beam = TimoshenkoBeam((0, 1), length, ei, kga, rho_a, rho_i)
    k_ref, m_ref = _exact_field_element(length, ei, kga, rho_a, rho_i)
    np.testing.assert_allclose(beam.stiffness_matrix(), k_ref, rtol=0, atol=ELEMENT_MATRIX_RTOL * np.abs(k_ref).max())
    np.testing.assert_allclose(beam.mass_matrix(), m_ref, rtol=0, atol=ELEMENT_MATRIX_RTOL * np.abs(m_ref).max())


# ===================================================== 3. shear coefficients
def _hutchinson_published(outer, inner, nu):
    """Hutchinson (2001) hollow circle, in radii a (outer), b (inner), as published."""
    a, b = outer / 2.0, inner / 2.0
    num = 6.0 * (a * a + b * b) ** 2 * (1.0 + nu) ** 2
    den = (
        7 * a**4 + 34 * a**2 * b**2 + 7 * b**4
        + nu * (12 * a**4 + 48 * a**2 * b**2 + 12 * b**4)
        + nu**2 * (4 * a**4 + 16 * a**2 * b**2 + 4 * b**4)
    )
    return num / den


def test_shear_coefficients_solid_closed_forms():
    nu = 0.3
    cowper = shear_coefficient(0.0, nu, "cowper")
    hutch = shear_coefficient(0.0, nu, "hutchinson")
    print(f"\nsolid, nu=0.3: Cowper {cowper:.6f}, Hutchinson {hutch:.6f}")
    assert cowper == pytest.approx(6 * (1 + nu) / (7 + 6 * nu), rel=SHEAR_COEFF_RTOL)
    assert hutch == pytest.approx(6 * (1 + nu) ** 2 / (7 + 12 * nu + 4 * nu**2), rel=SHEAR_COEFF_RTOL)


@pytest.mark.parametrize("ratio", [0.2, 0.5, 0.8])
def test_hutchinson_hollow_matches_published_form(ratio):
    for nu in (0.25, 0.3):
        assert shear_coefficient(ratio, nu, "hutchinson") == pytest.approx(
            _hutchinson_published(1.0, ratio, nu), rel=SHEAR_COEFF_RTOL
        )


def test_shear_coefficients_thin_walled_limits():
    nu = 0.3
    cowper = shear_coefficient(0.999, nu, "cowper")
    hutch = shear_coefficient(0.999, nu, "hutchinson")
    cowper_thin = 2 * (1 + nu) / (4 + 3 * nu)  # Cowper's thin-walled tube
    hutch_thin = _hutchinson_published(1.0, 1.0, nu)  # = (1 + nu) / (2 + nu)
    print(f"\nthin wall, nu=0.3: Cowper {cowper:.5f} (limit {cowper_thin:.5f}), "
          f"Hutchinson {hutch:.5f} (limit {hutch_thin:.5f})")
    assert hutch_thin == pytest.approx((1 + nu) / (2 + nu), rel=SHEAR_COEFF_RTOL)
    assert cowper == pytest.approx(cowper_thin, rel=THIN_WALL_RTOL)
    assert hutch == pytest.approx(hutch_thin, rel=THIN_WALL_RTOL)


ROTOR_FILES = sorted((Path(__file__).resolve().parents[1] / "measurements" / "rotors").glob("*.toml"))


@pytest.mark.parametrize("rotor_file", ROTOR_FILES, ids=[f.stem for f in ROTOR_FILES])
def test_shear_formula_changes_stepped_shaft_mode4_only_slightly(rotor_file):
    """Cowper vs Hutchinson on the stepped shafts of the nine reconstructed rotors.

    The claim (< 0.4 % on mode 4) is geometry dependent: a shorter 0.75 m shaft
    0.065/0.081/0.065 m gives 0.404 % (printed, not asserted).
    """
    def diff_of(rotor):
        f = {fm: solve_modes(build_model(rotor, "shaft", shear_formula=fm), n_modes=4).frequencies_hz
             for fm in ("hutchinson", "cowper")}
        return f["cowper"] / f["hutchinson"] - 1.0

    full = load_rotor(rotor_file)
    diff = diff_of(Rotor(full.name, full.material, full.segments))
    short = diff_of(Rotor("short", STEEL, (ShaftSegment(0.25, 0.065), ShaftSegment(0.25, 0.081), ShaftSegment(0.25, 0.065))))
    print(f"\n{full.name} shaft, Cowper/Hutchinson - 1 per mode: {_fmt(diff)}"
          f"\n  0.75 m shaft 0.065/0.081/0.065 (not asserted): {_fmt(short)}")
    assert abs(diff[3]) < SHEAR_FORMULA_MODE4_MAX_DIFF
    assert np.all(diff < 0)  # Cowper's kappa is the smaller, so its beam is the softer


# ===================================================== 4. rigid disc with offset
@pytest.mark.parametrize("offset", [0.0, 0.037, -0.052])
def test_rigid_disc_kinetic_energy(offset):
    rng = np.random.default_rng(4)
    mass, inertia = 2.4, 0.0123
    m = RigidDisc(node=0, mass_kg=mass, diametral_inertia_kg_m2=inertia, offset_m=offset).mass_matrix()
    for _ in range(20):
        wdot, thetadot = rng.normal(size=2) * (1.0, 30.0)
        v = np.array([wdot, thetadot])
        expected = 0.5 * mass * (wdot + offset * thetadot) ** 2 + 0.5 * inertia * thetadot**2
        assert 0.5 * v @ m @ v == pytest.approx(expected, rel=ENERGY_RTOL)


# ===================================================== 5. elastic layer
def test_elastic_layer_energy_by_quadrature():
    rng = np.random.default_rng(5)
    length, k = 0.037, 3.1e11
    layer = ElasticLayer((0, 1), (2, 3), length, k)
    kmat = layer.stiffness_matrix()
    x, wq = np.polynomial.legendre.leggauss(6)
    x, wq = 0.5 * length * (x + 1.0), 0.5 * length * wq
    for _ in range(20):
        wa1, wa2, wb1, wb2 = rng.normal(size=4)
        d = np.array([wa1, wa2, wb1, wb2])  # the layer's DOF order
        rel = (wb1 - wa1) * (1 - x / length) + (wb2 - wa2) * (x / length)
        expected = 0.5 * np.sum(wq * k * rel**2)
        assert 0.5 * d @ kmat @ d == pytest.approx(expected, rel=ENERGY_RTOL)
    assert layer.dofs() == (0, 2, 4, 6)  # deflections only


# ===================================================== 6. mesh
def _mesh_rotor() -> Rotor:
    return Rotor(
        "mesh", STEEL,
        (ShaftSegment(0.11, 0.05), ShaftSegment(0.4, 0.081), ShaftSegment(0.23, 0.065), ShaftSegment(0.013, 0.04)),
        core=Core(start_m=0.1731, length_m=0.18, outer_diameter_m=0.209, mass_kg=35.0),
        rings=(Ring("left", 0.02, 0.2, 2.4, 0.01),),
        discs=(Disc(0.6123, 3.0, 0.01), Disc(0.753, 1.0)),
    )


@pytest.mark.parametrize("element_length", [None, 0.05, 0.0137])
def test_mesh_has_required_nodes_and_respects_element_length(element_length):
    rotor = _mesh_rotor()
    extra = (0.0421, 0.5)
    mesh = rotor_mesh(rotor, element_length, extra)
    x = mesh.x_m
    h = rotor.shaft_length_m / DEFAULT_ELEMENTS_ALONG_SHAFT if element_length is None else element_length
    h_core = min(h, rotor.core.length_m / DEFAULT_MIN_CORE_ELEMENTS) if element_length is None else h
    required = [*rotor.segment_edges_m, rotor.core.start_m, rotor.core.end_m, *(d.position_m for d in rotor.discs), *extra]
    for xr in required:
        assert np.min(np.abs(x - xr)) < 1e-12, f"no node at {xr}"
    assert x[0] == 0.0 and x[-1] == rotor.shaft_length_m
    steps = np.diff(x)
    mids = 0.5 * (x[:-1] + x[1:])
    in_core = (mids > rotor.core.start_m) & (mids < rotor.core.end_m)
    assert np.all(steps > 0) and steps.max() <= h * (1 + 1e-9)
    assert steps[in_core].max() <= h_core * (1 + 1e-9)
    # fewest elements: each gap between required positions gets ceil(gap / h) equal elements
    req = np.unique(np.round(required, 12))
    for a, b in zip(req[:-1], req[1:]):
        inside = (x > a + 1e-12) & (x < b - 1e-12)
        h_gap = h_core if rotor.core.start_m - 1e-12 <= a and b <= rotor.core.end_m + 1e-12 else h
        assert inside.sum() + 1 == math.ceil((b - a) / h_gap - 1e-9)
        np.testing.assert_allclose(np.diff(x[(x >= a - 1e-12) & (x <= b + 1e-12)]), (b - a) / (inside.sum() + 1))
    # build_model uses the same mesh, extra nodes included
    model = build_model(rotor, "unbranched", element_length_m=element_length, extra_nodes_m=extra)
    np.testing.assert_array_equal(model.mesh.x_m, x)
