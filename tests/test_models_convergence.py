"""The core models on a rotor with a core and rings: convergence, sensitivities, limits, mass, modes.

References are independent of the code's output: observed convergence orders
against the theory of each discretisation, central finite differences for the
exact sensitivities, the branched -> unbranched limit, the rotor's mass and
mass moment computed here from its geometry, a full dense eigen-solve.

Run ``pytest -s`` to see the measured figures.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
import scipy.linalg

from rotor_id.errors import ModelError
from rotor_id.geometry import Core, Disc, Material, Ring, Rotor, ShaftSegment
from rotor_id.models import build_model
from rotor_id.modal import eigenvalue_sensitivities, frequency_function, frequency_sensitivities, solve_modes

# ------------------------------------------------------------------ tolerances
ORDER_ATOL = 0.5  # observed convergence order vs theory
# Frequency differences below this (relative) are not used for an order: the dense
# generalised eigen-solve (Cholesky of M) loses accuracy as the mesh is refined,
# ~5e-7 relative on the fundamental at h/8 for Euler-Bernoulli without rotary
# inertia (tiny rotational masses, condition ~ (L/h)^4), ~1e-5 at h/16.
ORDER_NOISE_FLOOR_REL = 1e-6
MIN_MODES_WITH_ORDER = 2  # modes converged below the floor already at h/2 have no measurable order
FD_RTOL = 1e-5  # exact sensitivities vs central finite differences
# FD step: relative (linear parameters) or in ln p (log-scale parameters), with the
# fourth-order central stencil (-f(2d) + 8 f(d) - 8 f(-d) + f(-2d)) / 12d. The
# eigen-solve repeats a frequency to ~4e-12 relative only, so a 2-point stencil at
# d = 1e-4 carries ~4e-8 / ((p/f) df/dp) of noise: up to 2e-5 on the weakly
# sensitive modes here ((p/f) df/dp ~ 0.003 at Kc = 1e13). d = 1e-3 with the
# 4-point stencil keeps noise below 2e-6 and truncation (~d^4) negligible.
FD_REL_STEP = 1e-3
CASADI_JACOBIAN_RTOL = 1e-10
MASS_RTOL = 1e-9
MASS_MOMENT_RTOL = 1e-9
ORTHONORMAL_ATOL = 1e-9
DEFLECTION_ATOL = 1e-12
FULL_EIGEN_RTOL = 1e-8
EB_LIMIT_GAP_MAX = 0.025  # branched (Kc = 1e15, EB core, EB shaft) vs unbranched, finest mesh
EB_LIMIT_COARSE_TO_FINE = 0.5  # the EB-core gap at least halves from h to h/4
TIMOSHENKO_OVER_EB_GAP_MIN = 3.0  # Timoshenko-core gap / EB-core gap at the finest mesh
KC_QUARTER_POWER_RTOL = 0.25  # gap(Kc) / gap(10 Kc) vs 10^(1/4) (boundary layer ~ Kc^(-1/4))

N_MODES = 4
# Coarsest mesh for the convergence study. Required nodes sit at 0, 0.25, 0.285,
# 0.465, 0.5, 0.75 m; with h = 0.036 m each gap gets 7, 1, 5, 1, 7 equal elements,
# and every halving of h halves every element exactly (nested meshes), so the
# observed order is not polluted by the irregular re-splitting of the gaps.
# (h ~ shaft/21: shaft/10 = 0.075 m does not nest on this geometry.)
H0 = 0.036
LEVELS = 4  # h, h/2, h/4, h/8

STEEL = Material(youngs_modulus_pa=2.05e11, poisson_ratio=0.29, density_kg_m3=7850.0)
E_SHAFT = STEEL.youngs_modulus_pa


def core_rotor(ring_offset_m: float = 0.01, discs: tuple[Disc, ...] = ()) -> Rotor:
    """Stepped shaft 0.065/0.081/0.065 m, the core on the middle segment, two rings."""
    return Rotor(
        "core-rotor",
        STEEL,
        (ShaftSegment(0.25, 0.065), ShaftSegment(0.25, 0.081), ShaftSegment(0.25, 0.065)),
        core=Core(start_m=0.285, length_m=0.18, outer_diameter_m=0.209, mass_kg=35.0, yoke_diameter_m=0.126),
        rings=(
            Ring("left", length_m=0.02, outer_diameter_m=0.2, mass_kg=2.4, cg_offset_m=ring_offset_m),
            Ring("right", length_m=0.02, outer_diameter_m=0.2, mass_kg=2.4, cg_offset_m=ring_offset_m),
        ),
        discs=discs,
    )


ROTOR = core_rotor()


def _fmt(values) -> str:
    return np.array2string(np.asarray(values), formatter={"float_kind": lambda v: f"{v:.3g}"})


def _frequencies(model, values=None) -> np.ndarray:
    return solve_modes(model, values, N_MODES).frequencies_hz


# ============================================================ 7. convergence
# Theory of the observed order p (frequency error ~ h^p):
# * Euler-Bernoulli consistent beams (shaft, unbranched with shear off): 4.
# * Timoshenko beams with shear (the default): 2, not 4. The interdependent-
#   interpolation element is exact in statics and its matrices are the exact-field
#   Ritz matrices (test_fe_references checks them by quadrature), but its shear
#   strain, hence shear force, is constant per element while the modal shear force
#   varies (V' = -rho A omega^2 w): the shear energy carries an O(h) field error,
#   so eigenvalues converge as h^2 (relative error ~ omega^2 rho h^2 / (12 kappa G)).
# * equivalent: the core's remaining mass is lumped, half of each element's to
#   either node (a trapezoid rule): 2.
# * api684: the thickening carries all of M_CH, only the remaining diametral inertia
#   is lumped; with rotary inertia off nothing is lumped, so EB gives 4. (EB with
#   rotary inertia on mixes a small h^2 with h^4 and gives no clean order; not asserted.)
# * branched: the elastic layer interpolates the relative deflection linearly: 2.
TIMOSHENKO = {}
EULER_BERNOULLI = {"shaft_shear": False, "core_shear": False}
CONVERGENCE_CASES = [
    pytest.param("shaft", TIMOSHENKO, 2, id="shaft-timoshenko"),
    pytest.param("equivalent", TIMOSHENKO, 2, id="equivalent-timoshenko"),
    pytest.param("api684", TIMOSHENKO, 2, id="api684-timoshenko"),
    pytest.param("unbranched", TIMOSHENKO, 2, id="unbranched-timoshenko"),
    pytest.param("branched", TIMOSHENKO, 2, id="branched-timoshenko"),
    pytest.param("shaft", EULER_BERNOULLI, 4, id="shaft-eb"),
    pytest.param("unbranched", EULER_BERNOULLI, 4, id="unbranched-eb"),
    pytest.param("unbranched", {**EULER_BERNOULLI, "core_section": "yoke"}, 4, id="unbranched-eb-yoke"),
    pytest.param("equivalent", EULER_BERNOULLI, 2, id="equivalent-eb"),
    pytest.param("api684", {**EULER_BERNOULLI, "rotary_inertia": False}, 4, id="api684-eb-no-rotary"),
    pytest.param("branched", EULER_BERNOULLI, 2, id="branched-eb"),
]


def _observed_orders(freqs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Orders from each triple (h/2^k, h/2^(k+1), h/2^(k+2)), shape (LEVELS-2, n_modes), and the finest usable one.

    A triple whose finer difference is below the round-off floor is skipped
    (the mode has converged to machine precision there).
    """
    diffs = np.abs(np.diff(freqs, axis=0))
    with np.errstate(divide="ignore", invalid="ignore"):
        orders = np.log2(diffs[:-1] / diffs[1:])
    usable = diffs[1:] > ORDER_NOISE_FLOOR_REL * freqs[-1]
    finest = np.full(freqs.shape[1], np.nan)
    for mode in range(freqs.shape[1]):
        rows = np.nonzero(usable[:, mode])[0]
        if rows.size:
            finest[mode] = orders[rows[-1], mode]
    return orders, finest


@pytest.mark.parametrize("name, options, theory", CONVERGENCE_CASES)
def test_observed_mesh_convergence_order(name, options, theory):
    freqs = np.array(
        [_frequencies(build_model(ROTOR, name, element_length_m=H0 / 2**k, **options)) for k in range(LEVELS)]
    )
    orders, finest = _observed_orders(freqs)
    richardson = freqs[-1] + (freqs[-1] - freqs[-2]) / (2.0**theory - 1.0)
    errors = np.abs(freqs / richardson - 1.0).max(axis=1)
    print(f"\n{name} {options or 'defaults'}: orders per triple {[_fmt(o) for o in orders]}, "
          f"theory {theory}; max rel error vs Richardson at h..h/8: {_fmt(errors)}")
    measured = np.isfinite(finest)
    print(f"  order used per mode (finest triple above the round-off floor): {_fmt(finest)}")
    assert measured.sum() >= MIN_MODES_WITH_ORDER, "too few modes above the round-off floor"
    np.testing.assert_allclose(finest[measured], theory, atol=ORDER_ATOL)


# ============================================================ 8. sensitivities
SENSITIVITY_CASES = [
    pytest.param("equivalent", {}, 0.1, id="pt-eq1-0.1"),
    pytest.param("equivalent", {}, 0.3, id="pt-eq1-0.3"),
    pytest.param("equivalent", {"equivalent_formula": "eq2"}, 0.2, id="pt-eq2-0.2"),
    pytest.param("equivalent", {"equivalent_formula": "eq2"}, 0.6, id="pt-eq2-0.6"),
    pytest.param("unbranched", {}, 1e9, id="Ecore-1e9"),
    pytest.param("unbranched", {}, 5e10, id="Ecore-5e10"),
    pytest.param("unbranched", {"core_section": "yoke"}, 1e9, id="Ecore-yoke-1e9"),
    pytest.param("unbranched", {"core_section": "yoke"}, 2e11, id="Ecore-yoke-2e11"),
    pytest.param("branched", {}, 1e9, id="Kc-1e9"),
    pytest.param("branched", {}, 5.1e10, id="Kc-5.1e10"),
    pytest.param("branched", {}, 1e13, id="Kc-1e13"),
    pytest.param("branched", {"core_section": "yoke"}, 1e9, id="Kc-yoke-1e9"),
    pytest.param("branched", {"core_section": "yoke", "core_shear": False}, 5.1e10, id="Kc-yoke-eb-5.1e10"),
]


@pytest.mark.parametrize("name, options, value", SENSITIVITY_CASES)
def test_sensitivities_match_central_finite_differences(name, options, value):
    model = build_model(ROTOR, name, **options)
    spec = model.parameters[0]
    modes = solve_modes(model, [value], N_MODES)
    exact_f = frequency_sensitivities(modes)[:, 0]
    exact_lam = eigenvalue_sensitivities(modes)[:, 0]
    if spec.log_scale:  # FD in ln p; compare p df/dp
        at = lambda j: value * math.exp(j * FD_REL_STEP)  # noqa: E731
        dx, scale = FD_REL_STEP, value
    else:
        at = lambda j: value * (1 + j * FD_REL_STEP)  # noqa: E731
        dx, scale = FD_REL_STEP * value, 1.0
    m2, m1, p1, p2 = (solve_modes(model, [at(j)], N_MODES) for j in (-2, -1, 1, 2))

    def stencil(attr):
        g = {k: getattr(mm, attr) for k, mm in (("m2", m2), ("m1", m1), ("p1", p1), ("p2", p2))}
        return (-g["p2"] + 8 * g["p1"] - 8 * g["m1"] + g["m2"]) / (12 * dx)

    fd_f, fd_lam = stencil("frequencies_hz"), stencil("eigenvalues")
    rel_f = np.abs(fd_f - scale * exact_f) / np.abs(scale * exact_f)
    rel_lam = np.abs(fd_lam - scale * exact_lam) / np.abs(scale * exact_lam)
    norm = value * exact_f / modes.frequencies_hz
    print(f"\n{name} {spec.name}={value:g} {options}: (p/f) df/dp = {_fmt(norm)}; "
          f"FD rel error df {_fmt(rel_f)}, dlambda {_fmt(rel_lam)}")
    assert np.all(rel_f < FD_RTOL) and np.all(rel_lam < FD_RTOL)


@pytest.mark.parametrize(
    "name, options, value",
    [("equivalent", {}, 0.25), ("unbranched", {"core_section": "yoke"}, 3e10), ("branched", {}, 2e11)],
)
def test_casadi_frequency_function_jacobian_equals_sensitivities(name, options, value):
    model = build_model(ROTOR, name, **options)
    f = frequency_function(model, N_MODES)
    p = ca.MX.sym("p", model.n_parameters)
    jac = ca.Function("freq_jacobian", [p], [ca.jacobian(f(p), p)])
    got = np.array(jac(value)).reshape(N_MODES, model.n_parameters)
    values = np.array(ca.Function("freq", [p], [f(p)])(value)).ravel()
    modes = solve_modes(model, [value], N_MODES)
    np.testing.assert_allclose(values, modes.frequencies_hz, rtol=1e-12)
    np.testing.assert_allclose(got, frequency_sensitivities(modes), rtol=CASADI_JACOBIAN_RTOL)


# ============================================================ 9. branched -> unbranched
def _gap(branched_model, kc: float, unbranched_model) -> float:
    fb = _frequencies(branched_model, [kc])
    fu = _frequencies(unbranched_model, [E_SHAFT])
    return float(np.max(np.abs(fb / fu - 1.0)))


def test_kc_above_its_upper_bound_is_refused():
    model = build_model(ROTOR, "branched")
    assert model.parameters[0].upper == 1e15
    with pytest.raises(ModelError, match="outside its bounds"):
        model.check_values([1e16])


def test_branched_tends_to_unbranched_only_with_an_euler_bernoulli_core():
    """Large Kc: branched vs unbranched with E_core = E and the same (full) section.

    EB core and EB shaft: the gap shrinks with the mesh (4.4 % -> 1.7 % from h to
    h/4 at Kc = 1e15) and then stalls, because at the bounded Kc the core peels off
    over a boundary layer of length (EI_core L_core / Kc)^(1/4) ~ 8 mm at each core
    end (gap ~ Kc^(-1/4): checked below). Timoshenko core: the translational links
    leave the core's sections free to rotate apart from the shaft's, the limit is a
    different model and the gap stays near 9 %.
    With the default Timoshenko shaft, even an EB core does not converge: in the
    unbranched model the EB core element shares the shaft's nodal section rotations,
    which suppresses the shaft's shear deformation under the core (printed only).
    """
    kcs = (1e13, 1e14, 1e15)
    table: dict[str, np.ndarray] = {}
    for label, opts in (
        ("EB core, EB shaft", {"core_shear": False, "shaft_shear": False}),
        ("Timoshenko core, EB shaft", {"core_shear": True, "shaft_shear": False}),
        ("EB core, Timoshenko shaft", {"core_shear": False, "shaft_shear": True}),
    ):
        rows = []
        for k in range(LEVELS):
            h = H0 / 2**k
            mb = build_model(ROTOR, "branched", element_length_m=h, **opts)
            mu = build_model(ROTOR, "unbranched", element_length_m=h, **opts)
            rows.append([_gap(mb, kc, mu) for kc in kcs])
        table[label] = np.array(rows)
        print(f"\n{label}: max |f_branched/f_unbranched - 1| per mesh h..h/8 (rows) at Kc = {kcs} (cols):\n"
              f"{np.array2string(table[label], precision=5)}")
    eb, timo = table["EB core, EB shaft"], table["Timoshenko core, EB shaft"]
    assert eb[2, -1] < EB_LIMIT_COARSE_TO_FINE * eb[0, -1]
    assert eb[-1, -1] < EB_LIMIT_GAP_MAX
    assert eb[-1, 0] > eb[-1, 1] > eb[-1, 2]  # closer as Kc grows
    np.testing.assert_allclose(eb[-1, :-1] / eb[-1, 1:], 10**0.25, rtol=KC_QUARTER_POWER_RTOL)
    assert timo[-1, -1] > TIMOSHENKO_OVER_EB_GAP_MIN * eb[-1, -1]
    assert timo[-1, -1] > 0.8 * timo[0, -1]  # no convergence with the mesh


# ============================================================ 10. mass
DISC = Disc(position_m=0.05, mass_kg=3.0, diametral_inertia_kg_m2=0.01)
MASS_ROTOR = core_rotor(discs=(DISC,))


def _mass_cases():
    from rotor_id.models import pt_upper_bound

    cases = [("shaft", {}, None), ("api684", {}, None)]
    for formula in ("eq1", "eq2"):
        upper = pt_upper_bound(MASS_ROTOR, formula)
        cases += [("equivalent", {"equivalent_formula": formula}, v) for v in (0.0, 0.5 * upper, upper)]
    for section in ("full", "yoke"):
        cases += [("unbranched", {"core_section": section}, v) for v in (1e7, 1.2e10, 5 * E_SHAFT)]
        cases += [("branched", {"core_section": section}, v) for v in (1e6, 5.1e10, 1e15)]
    return [pytest.param(n, o, v, id=f"{n}-{o.get('equivalent_formula', o.get('core_section', ''))}-{v}") for n, o, v in cases]


def _expected_mass(name: str) -> float:
    rho = STEEL.density_kg_m3
    shaft = sum(rho * math.pi / 4 * (s.outer_diameter_m**2 - s.inner_diameter_m**2) * s.length_m for s in MASS_ROTOR.segments)
    if name == "shaft":
        return shaft + DISC.mass_kg
    return shaft + MASS_ROTOR.core.mass_kg + sum(r.mass_kg for r in MASS_ROTOR.rings) + DISC.mass_kg


def _expected_moment_about_origin(name: str) -> float:
    """sum m x^2 + diametral inertia about x = 0, from the geometry (rotary inertia on)."""
    rho = STEEL.density_kg_m3
    total, x0 = 0.0, 0.0
    for s in MASS_ROTOR.segments:
        a, i = math.pi / 4 * (s.outer_diameter_m**2 - s.inner_diameter_m**2), math.pi / 64 * (s.outer_diameter_m**4 - s.inner_diameter_m**4)
        x1 = x0 + s.length_m
        total += rho * a * (x1**3 - x0**3) / 3 + rho * i * s.length_m
        x0 = x1
    total += DISC.mass_kg * DISC.position_m**2 + DISC.diametral_inertia_kg_m2
    if name == "shaft":
        return total
    core = MASS_ROTOR.core
    mu = core.mass_kg / core.length_m
    bore = 0.081
    total += mu * (core.end_m**3 - core.start_m**3) / 3 + mu * (core.outer_diameter_m**2 + bore**2) / 16 * core.length_m
    for ring in MASS_ROTOR.rings:
        x = core.start_m - ring.cg_offset_m if ring.side == "left" else core.end_m + ring.cg_offset_m
        inner = core.yoke_diameter_m
        total += ring.mass_kg * (x**2 + (ring.outer_diameter_m**2 + inner**2) / 16 + ring.length_m**2 / 12)
    return total


@pytest.mark.parametrize("name, options, value", _mass_cases())
def test_total_mass_and_mass_moment_are_conserved(name, options, value):
    model = build_model(MASS_ROTOR, name, **options)
    values = None if value is None else [value]
    mass = model.total_mass_kg(values)
    expected = _expected_mass(name)
    assert expected == pytest.approx(MASS_ROTOR.total_mass_kg if name != "shaft" else MASS_ROTOR.shaft_mass_kg + DISC.mass_kg)
    assert mass == pytest.approx(expected, rel=MASS_RTOL)
    # rigid rotation about x = 0: exact for consistent masses; the equivalent model's
    # trapezoid lumping of the remaining core mass adds mu_rem h^3 / 6 per element
    _, m = model.matrices(values)
    rot = model.rigid_body_modes()[:, 1]
    moment = float(rot @ m @ rot)
    expected_moment = _expected_moment_about_origin(name)
    if name == "equivalent":
        core = MASS_ROTOR.core
        d_eq = 0.081 * (1 + value) if options["equivalent_formula"] == "eq1" else 0.081 + (core.outer_diameter_m - 0.081) * value
        mu_rem = core.mass_kg / core.length_m - STEEL.density_kg_m3 * math.pi / 4 * (d_eq**2 - 0.081**2)
        x = model.mesh.x_m
        h = np.diff(x)[(0.5 * (x[:-1] + x[1:]) > core.start_m) & (0.5 * (x[:-1] + x[1:]) < core.end_m)]
        expected_moment += mu_rem * np.sum(h**3) / 6
    print(f"\n{name} {options} {value}: mass {mass:.9g} kg (expected {expected:.9g}), "
          f"moment about 0 {moment:.9g} kg m^2 (expected {expected_moment:.9g})")
    assert moment == pytest.approx(expected_moment, rel=MASS_MOMENT_RTOL)


# ============================================================ 11. modes
OFFSET_ROTOR = core_rotor(ring_offset_m=0.05, discs=(Disc(0.02, 4.0, 0.02), Disc(0.7, 1.5, 0.004)))


@pytest.mark.parametrize("name", ["shaft", "equivalent", "api684", "unbranched", "branched"])
def test_solve_modes_returns_elastic_mass_normalised_modes(name):
    model = build_model(OFFSET_ROTOR, name, element_length_m=0.03)
    modes = solve_modes(model, None, N_MODES)
    k, m = model.matrices()
    rigid = model.rigid_body_modes()
    # rigid motions are strain-free (rings at an offset included) and carry no elastic eigenvalue
    assert np.abs(k @ rigid).max() < 1e-9 * np.abs(k).max()
    # independent dense solve of the whole pencil: two ~zero eigenvalues, then the elastic ones
    lam_all = scipy.linalg.eigh(k, m, eigvals_only=True)
    assert np.all(np.abs(lam_all[:2]) < 1e-6 * lam_all[2])
    np.testing.assert_allclose(modes.eigenvalues, lam_all[2 : 2 + N_MODES], rtol=FULL_EIGEN_RTOL)
    assert np.all(modes.frequencies_hz > 0)
    phi = modes.shapes
    # mass-orthogonal to the rigid motions, mass-normalised, K-orthogonal
    rigid_mass = np.sqrt(np.einsum("ij,ij->j", rigid, m @ rigid))
    assert np.abs((rigid / rigid_mass).T @ m @ phi).max() < ORTHONORMAL_ATOL
    np.testing.assert_allclose(phi.T @ m @ phi, np.eye(N_MODES), atol=ORTHONORMAL_ATOL)
    np.testing.assert_allclose(phi.T @ k @ phi, np.diag(modes.eigenvalues), atol=ORTHONORMAL_ATOL * modes.eigenvalues.max())
    # deflection at the shaft's nodes is the nodal deflection
    nodal = phi[model.shaft_dofs(), :]
    got = modes.deflection_at(model.mesh.x_m)
    np.testing.assert_allclose(got, nodal, atol=DEFLECTION_ATOL * np.abs(nodal).max())
    print(f"\n{name}: {_fmt(modes.frequencies_hz)} Hz; rigid eigenvalues {_fmt(modes.rigid_eigenvalues)}")
