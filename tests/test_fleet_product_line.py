"""Validation where the truth is known: a synthetic product line from the exact reference solver.

Eight scaled variants of the bundled 355IIP(A) reconstruction (lengths x 0.7..1.26), each built with hidden
deviations from its file's [uncertainty] table (two shaft-end diameters 1.5 %, core mass 3 %, steel
modulus 2 %) and a hidden Kc drawn from log10 Kc ~ N(10.0, 0.3^2); "measured" = the mesh-free reference
solver's first four frequencies x (1 + 0.5 % noise). The calibration sees the files and the measured
frequencies only; it fits the FE branched model (no shared code with the truth).

CI cost: Kc tabulated over 1e7..1e13 N/m (the data's decades; wider changes nothing here but time), the
Laplace path for the population and its leave-one-rotor-out, and one short emcee run (32 walkers x 1000
steps, a third burnt) for the Laplace-vs-sampler check on the three-parameter population (mode biases left
out of that check: with them, seven parameters, 32 x 1500 steps gave R-hat up to 1.12, too long for CI;
without, 32 x 1000 gave R-hat 1.08 and bulk ESS 317-401, measured with a finer-mesh FE stand-in truth).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rotor_id.fleet.calibration import calibrate_fleet
from rotor_id.fleet.geometry import uncertainty_geometry
from rotor_id.fleet.population import laplace, sample
from rotor_id.fleet.product_line import product_line_from_rotors, scaled_family
from rotor_id.io import load_rotor
from rotor_id.paper.tables import rotors_dir

Z_MEAN, Z_SD = 10.0, 0.3
pytestmark = pytest.mark.slow  # 17-20 s measured under load 3.4-4 (fixture 7-10 s, the sampler check 6-9 s)


@pytest.fixture(scope="module")
def line_and_calibration():
    line = product_line_from_rotors(scaled_family(load_rotor(rotors_dir() / "355IIP_A.toml")), z_mean=Z_MEAN, z_sd=Z_SD,
                                    noise_rel=0.005, seed=1)
    cal = calibrate_fleet([uncertainty_geometry(r) for r in line.files], line.measured, "branched", z_range=(7.0, 13.0))
    return line, cal


def test_population_recovered(line_and_calibration):
    line, cal = line_and_calibration
    pop = cal.population
    # tolerances: about 2 posterior sds of each (posterior sd of the mean ~0.11 decade, of tau ~0.09, measured)
    assert abs(pop["z_mean"]["mean"] - Z_MEAN) < 0.25
    assert 0.15 < pop["z_sd"]["mean"] < 0.6
    # the model error is the FE-vs-exact and surrogate error plus noise: well under 1 %
    assert pop["sigma_model"]["mean"] < 0.01


def test_each_rotor_core_value_recovered(line_and_calibration):
    line, cal = line_and_calibration
    for rotor, true_value in zip(line.files, line.hidden_values):
        lo, hi = cal.per_rotor[rotor.name]["value_ci95"]
        assert lo <= true_value <= hi, rotor.name
        assert abs(np.log10(cal.per_rotor[rotor.name]["value_median"]) - np.log10(true_value)) < 0.15


def test_leave_one_rotor_out_coverage(line_and_calibration):
    _, cal = line_and_calibration
    s = cal.leave_one_out_summary
    assert s["n_frequencies"] == 32
    assert s["coverage_95"] >= 0.9


def test_sampler_agrees_with_laplace(line_and_calibration):
    _, cal = line_and_calibration
    fleet = dataclasses.replace(cal.fleet, n_bias=0)
    lap = laplace(fleet)
    mc = sample(fleet, n_walkers=32, n_steps=1000, n_burn=333, seed=2, start=lap)
    d = mc.diagnostics
    assert max(d.r_hat.values()) < 1.1 and min(d.ess_bulk.values()) > 100
    # population mean: Laplace mode vs sampler mean; measured 0.005 decade apart, posterior sd ~0.11-0.15
    assert abs(mc.draws[:, 0].mean() - lap.mode[0]) < 0.1
    # the population sd: the sampler's mean of tau above the Laplace mode (a skewed posterior), same scale
    assert 0.5 < np.exp(mc.draws[:, 1]).mean() / np.exp(lap.mode[1]) < 2.0
