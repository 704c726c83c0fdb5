"""The ceiling probability over a rotor file's ``[uncertainty]`` table, against a closed form.

The ceiling is the core bonded at the shaft steel's modulus: every stiffness scales with that one
modulus and no mass does, so every ceiling frequency is ``c0 sqrt(E / E0)``. With the steel modulus the
file's only uncertain value, ``E ~ N(E0, sd^2)``, a measured ``f`` lies above ceiling mode k exactly when
``E < E0 (f / c0_k)^2``: ``P = Phi(E0 ((f / c0_k)^2 - 1) / sd)``, no solver in it. Here the measured modes
pair with ceiling modes 1 and 3 (not by order), and the measurement uncertainty is negligible, so the
probability is a share of draws whose Monte Carlo standard error is ``sqrt(P (1 - P) / n)``: the bound the
module reports is then the actual standard error.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.stats import norm

from rotor_id.errors import InputError
from rotor_id.io import load_rotor
from rotor_id.modal.ceiling import ceiling_hz, core_limits
from rotor_id.geometry_prior import uncertainty_geometry
from rotor_id.modal.ceiling_prior import file_ceiling_probability
from rotor_id.paper.tables import rotors_dir

pytestmark = pytest.mark.slow  # 120 rebuilds and solves: ~5-20 s
PATH = "shaft.material.youngs_modulus_pa"


def test_over_the_file_table_matches_the_closed_form_with_its_standard_error():
    rotor = load_rotor(rotors_dir() / "225IIP.toml")
    e0 = rotor.material.youngs_modulus_pa
    sd = 0.05 * e0
    rotor = dataclasses.replace(rotor, uncertainty=((PATH, sd), ("core.mass_kg", 0.0)))
    c0 = ceiling_hz(rotor, 3)
    modes = (0, 2)
    f = c0[list(modes)] * np.sqrt(1.0 + sd / e0 * norm.ppf([0.3, 0.7]))
    n = 120
    got = file_ceiling_probability(rotor, f, 1e-6 * f, model_modes=modes, n_draws=n, seed=3)
    exact = norm.cdf(e0 * ((f / c0[list(modes)]) ** 2 - 1.0) / sd)
    binomial_se = np.sqrt(exact * (1 - exact) / n)
    # the reported standard error is the binomial one (the terms are 0/1 at this tiny sigma), within the scatter of p
    assert got.p_above_se == pytest.approx(binomial_se, rel=0.15)
    # within 4 standard errors of the closed form (a 6e-5 chance per mode of failing by bad luck)
    assert np.all(np.abs(got.p_above - exact) < 4 * binomial_se)
    assert got.source == "uncertainty" and got.n_valid == n and got.note == ""
    assert got.nominal_ceiling_hz == pytest.approx(c0[list(modes)], rel=1e-12)
    assert uncertainty_geometry(rotor).names == (PATH,)  # a zero uncertainty is a fixed value, not a nuisance
    d = got.to_dict()
    assert d["model_modes"] == [1, 3] and d["n_valid"] == n and len(d["p_above_se"]) == 2


def test_without_a_table_no_probability_and_a_note():
    rotor = load_rotor(rotors_dir() / "250IVP.toml")
    lim = core_limits(rotor, 2)
    f = lim.ceiling_hz * np.array([1.01, 0.9])
    got = file_ceiling_probability(rotor, f, 0.01 * f)
    assert np.isnan(got.p_above).all() and got.n_draws == 0 and "no [uncertainty] table" in got.note
    assert got.nominal_above.tolist() == [True, False]
    assert got.to_dict()["p_above"] == [None, None]


def test_invalid_draws_are_counted_and_left_out():
    """A 50 % sd on a shaft diameter: some draws are negative diameters the rotor refuses."""
    rotor = load_rotor(rotors_dir() / "250IVP.toml")
    path = "shaft.segments.1.outer_diameter_m"
    from rotor_id.value_paths import get_value

    rotor = dataclasses.replace(rotor, uncertainty=((path, 0.6 * get_value(rotor, path)),))
    f = ceiling_hz(rotor, 2)
    got = file_ceiling_probability(rotor, f, 0.01 * f, n_draws=30, seed=1)
    assert 0 < got.n_invalid < 30 and got.n_valid == 30 - got.n_invalid


def test_bad_arguments_name_the_field():
    rotor = load_rotor(rotors_dir() / "250IVP.toml")
    with pytest.raises(InputError, match="model_modes"):
        file_ceiling_probability(rotor, [600.0, 900.0], [6.0], model_modes=(0, 1))
