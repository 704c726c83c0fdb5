"""rotor_id.fleet: geometry priors, surrogate, likelihood, profile intervals, CAL.json reader.

Independent references: the paper's Table 1/2 (rebuilt rotors), exact FE solves
of rebuilt rotors (surrogate), brute-force Monte Carlo over the geometry prior
(likelihood), the general Cholesky path (fast path).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from rotor_id.errors import InputError, ModelError
from rotor_id.fleet.calibration_json import read_calibration
from rotor_id.fleet.covariates import covariate_values, rotor_ratios
from rotor_id.fleet.geometry import paper_geometry, uncertainty_geometry
from rotor_id.fleet.likelihood import log_likelihood_grid, rotor_data
from rotor_id.fleet.profile import profile_interval
from rotor_id.fleet.table import build_table, exact_log_frequencies, interpolation_check, linearisation_check
from rotor_id.fleet.transforms import core_transform
from rotor_id.io import load_rotor
from rotor_id.models import build_model
from rotor_id.paper.tables import paper_rotor_names, rotors_dir, table1, table2

TABLE2_ROUNDING = 0.005 + 1e-9


@pytest.mark.parametrize("name", paper_rotor_names())
def test_paper_nuisances_keep_tables_1_and_2(name):
    """Every rebuilt rotor at +-2 sd (all nuisances at once, both signs) holds Table 1's mass and Table 2's ratios."""
    g = paper_geometry(name)
    t2 = table2()[name]
    for sign in (1.0, -1.0):
        delta = sign * 2.0 * np.where(np.arange(g.n) % 2 == 0, 1.0, -1.0)
        rotor = g.rebuild(delta)
        assert rotor.total_mass_kg == pytest.approx(table1()[name].mass_kg, rel=1e-9)
        r = rotor_ratios(rotor)
        assert abs(r["phi_ch_over_phi_e"] - t2.phi_ch_over_phi_e) <= TABLE2_ROUNDING
        assert abs(r["phi_co_over_phi_e"] - t2.phi_co_over_phi_e) <= TABLE2_ROUNDING
        assert abs(r["l_ch_over_l_shaft"] - t2.l_ch_over_l_shaft) <= TABLE2_ROUNDING
        assert abs(r["m_t_over_m_shaft"] - t2.m_t_over_m_shaft) <= TABLE2_ROUNDING
        if t2.l_ch_over_phi_ch:
            assert abs(r["l_ch_over_phi_ch"] - t2.l_ch_over_phi_ch) <= TABLE2_ROUNDING
        assert max(s.outer_diameter_m for s in rotor.segments) == pytest.approx(rotor.core_bore_m)  # no journal above phi_E


def test_uncertainty_geometry_from_the_file_table(tmp_path):
    rotor = load_rotor(rotors_dir() / "225IIP.toml")
    import dataclasses

    rotor = dataclasses.replace(rotor, uncertainty=(("core.mass_kg", 0.7), ("shaft.segments.1.outer_diameter_m", 0.0)))
    g = uncertainty_geometry(rotor)
    assert g.names == ("core.mass_kg",)  # a zero uncertainty is a fixed value
    assert g.priors[0].mean == rotor.core.mass_kg and g.priors[0].sd == 0.7
    assert g.rebuild([2.0]).core.mass_kg == pytest.approx(rotor.core.mass_kg + 1.4)
    with pytest.raises(ModelError):
        g.rebuild([1.0, 2.0])


def test_covariates_unknown_name_lists_valid():
    rotor = load_rotor(rotors_dir() / "225IIP.toml")
    with pytest.raises(InputError, match="valid: phi_ch_over_phi_e"):
        covariate_values(rotor, ["mass"])


@pytest.fixture(scope="module")
def small_table():
    """225IIP with three file tolerances, branched, Kc in 1e8..1e12 (the sensitive decades)."""
    import dataclasses

    rotor = load_rotor(rotors_dir() / "225IIP.toml")
    rotor = dataclasses.replace(
        rotor, uncertainty=(("core.mass_kg", 0.03 * rotor.core.mass_kg), ("shaft.segments.1.outer_diameter_m", 1e-3), ("rings.left.mass_kg", 0.1))
    )
    g = uncertainty_geometry(rotor)
    return g, build_table(g, "branched", 4, z_range=(8.0, 12.0))


def test_surrogate_against_exact_rebuilds(small_table):
    """Hermite between the nodes and the geometry linearisation, against exact FE solves of rebuilt rotors."""
    g, table = small_table
    assert interpolation_check(table, g) < 1e-3  # measured 2.0e-4 here (REFINE_TOLERANCE 2e-4 per cell), 6e-4 to 9e-4 on paper rotors
    chk = linearisation_check(table, g, [8.5, 9.5, 10.5, 11.5], k_sigma=2.0, n_joint=3)
    # measured: +-2 sd moves f by up to 2.3 % (core mass); the linear surrogate is within 0.07 %
    # one at a time and 0.02 % at joint draws of exact rebuilds: bound 0.5 %
    assert chk.max_error < 5e-3
    assert max(chk.per_nuisance_max_shift.values()) > 5 * max(chk.per_nuisance_max_error.values())


def test_jacobian_against_small_step_differences(small_table):
    g, table = small_table
    model_p = build_model(g.rebuild([1e-3, 0, 0]), "branched")
    model_m = build_model(g.rebuild([-1e-3, 0, 0]), "branched")
    z = [9.0, 10.0]
    t = core_transform("Kc")
    d = (exact_log_frequencies(model_p, t, z, 4)[0] - exact_log_frequencies(model_m, t, z, 4)[0]) / 2e-3
    # central difference over +-1 sd vs +-0.001 sd: equal to the second-order term (measured < 2 %)
    np.testing.assert_allclose(table.jacobian(z)[:, :, 0], d, rtol=0.05, atol=1e-5)


def test_marginal_likelihood_against_monte_carlo(small_table):
    """The analytic integral over the geometry prior vs brute force over delta ~ N(0, I) of the
    diagonal-quadratic surrogate (the analytic one matches its mean and covariance; its curvature is
    small for these tolerances, so the two agree to Monte Carlo precision)."""
    _, table = small_table
    f = np.exp(table.log_frequencies([10.0])[0]) * np.array([1.01, 0.99, 1.02, 1.0])
    data = rotor_data(table, f, np.full(4, 0.01))
    k = int(np.argmin(np.abs(data.zq - 10.0)))
    sigma = 0.005
    rng = np.random.default_rng(3)
    delta = rng.standard_normal((200_000, table.jac.shape[2]))
    jac, curv = table.jacobian([data.zq[k]])[0], table.curvature_at([data.zq[k]])[0]
    mean = table.log_frequencies([data.zq[k]])[0][None, :] + delta @ jac.T + 0.5 * delta**2 @ curv.T
    var = 0.01**2 + sigma**2
    logp = -0.5 * np.sum((data.y - mean) ** 2 / var + np.log(2 * np.pi * var), axis=1)
    brute = np.log(np.mean(np.exp(logp - logp.max()))) + logp.max()
    assert log_likelihood_grid(data, [sigma])[0, k] == pytest.approx(brute, abs=0.02)


@pytest.mark.parametrize("relative_std", [np.full(4, 0.01), np.array([0.004, 0.01, 0.007, 0.02])],
                         ids=["uniform_std", "per_mode_std"])
def test_elementwise_likelihood_equals_the_multivariate_normal_density(small_table, relative_std):
    """The likelihood in the eigenbasis of J J^T + C C^T / 2 + diag(s^2) vs scipy's multivariate normal
    density of y under the mean mu and covariance jjt + diag(s^2 + sigma_model^2), with and without a
    mode bias, at every grid point."""
    from scipy.stats import multivariate_normal

    _, table = small_table
    f = np.exp(table.log_frequencies([9.7])[0]) * np.array([1.01, 0.99, 1.02, 1.0])
    data = rotor_data(table, f, relative_std)
    sigmas, bias = np.array([0.001, 0.05]), np.array([[0.01, -0.02, 0.0, 0.005], [0.0, 0.0, 0.0, 0.0]])
    got = log_likelihood_grid(data, sigmas)
    got_bias = log_likelihood_grid(data, sigmas, bias)
    for w, sm in enumerate(sigmas):
        for q in range(data.zq.size):
            cov = data.jjt[q] + np.diag(relative_std**2 + sm**2)
            assert got[w, q] == pytest.approx(multivariate_normal.logpdf(data.y, data.mu[q], cov), rel=1e-10, abs=1e-8)
            assert got_bias[w, q] == pytest.approx(
                multivariate_normal.logpdf(data.y, data.mu[q] + bias[w], cov), rel=1e-10, abs=1e-8)


def test_profile_interval_closed_where_identified_open_where_saturated(small_table):
    _, table = small_table
    f = np.exp(table.log_frequencies([9.5])[0])
    p = profile_interval(rotor_data(table, f, np.full(4, 0.005)), 0.005)
    assert not p.open_lower and not p.open_upper and p.lower < 10**9.5 < p.upper
    stiff = np.exp(table.log_frequencies([12.0])[0]) * 1.05  # beyond what any Kc reaches
    q = profile_interval(rotor_data(table, stiff, np.full(4, 0.01)), 0.01)
    assert q.open_upper and q.upper == pytest.approx(1e12)


def _cal_obj() -> dict:
    return {
        "kind": "rotor_id.fleet_calibration", "schema": 1, "model": "branched", "parameter": "Kc", "unit": "N/m",
        "method": "laplace", "geometry_source": "uncertainty", "covariates": {"names": [], "centre": [], "scale": []},
        "element_length_m": None, "n_modes": 4, "n_mode_bias": 0, "posterior": {"draws": [[10.0, -1.0, -3.0]] * 3},
    }  # fmt: skip


@pytest.mark.parametrize(
    ("change", "field"),
    [
        (lambda o: o.pop("model"), "model"),
        (lambda o: o.update(kind="x"), "kind"),
        (lambda o: o.update(model="unbranched"), "model"),
        (lambda o: o.update(parameter="K"), "parameter"),
        (lambda o: o["posterior"].update(draws=[[1.0, 2.0]]), "posterior.draws[0]"),
        (lambda o: o["posterior"].update(draws=[[1.0, float("nan"), 0.0]]), "posterior.draws[0]"),
        (lambda o: o.update(n_modes="4"), "n_modes"),
        (lambda o: o["covariates"].update(names=["a", "b", "c"]), "covariates.names"),
        (lambda o: o.update(geometry_source="cad"), "geometry_source"),
    ],
)
def test_calibration_reader_names_the_field(change, field):
    obj = _cal_obj()
    read_calibration(json.loads(json.dumps(obj)), "cal.json")  # valid as is
    change(obj)
    with pytest.raises(InputError) as err:
        read_calibration(obj, "cal.json")
    assert err.value.field == field and err.value.file == "cal.json"


def test_single_rotor_profile_saturates_on_225iip():
    """225IIP's measured first frequency lies above the bonded-core ceiling of its reconstruction:
    Kc runs to its bound and the profile interval is open above (no geometry nuisances here)."""
    from rotor_id.fleet.geometry import no_geometry
    from rotor_id.fleet.profile import single_rotor_profile
    from rotor_id.io import load_modes
    from rotor_id.modal.ceiling import core_limits
    from rotor_id.paper.tables import modes_table3_path

    rotor = load_rotor(rotors_dir() / "225IIP.toml")
    measured = load_modes(modes_table3_path(), rotor="225IIP")["225IIP"]
    assert measured.frequencies_hz[0] > core_limits(rotor).ceiling_hz[0]  # the independent reason
    p = single_rotor_profile(no_geometry(rotor), measured, "branched")
    assert p.open_upper and p.upper == pytest.approx(1e15)
