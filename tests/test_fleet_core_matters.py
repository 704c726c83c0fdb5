"""Where the truth has a core, the baselines' scores must separate from the hierarchical model's.

The nine bundled reconstructions as a synthetic product line's files, each with the family's [uncertainty]
table (shaft-end diameters 1.5 %, core mass 3 %, steel modulus 2 %), built with hidden draws from it and a
hidden Kc from log10 Kc ~ N(10.0, 0.3^2) (seed 3: 9.80-10.42), "measured" by the exact mesh-free reference
solver (shares no code with the fitted FE model) with 0.5 % noise. The calibration sees files and
frequencies only. On the paper's measured frequencies the same comparison cannot separate the hierarchical
model from a bare shaft (the bootstrap interval of the paired difference reaches past zero); here it must.
"""

from __future__ import annotations

import pytest

from rotor_id.fleet.calibration import calibrate_fleet
from rotor_id.fleet.geometry import uncertainty_geometry
from rotor_id.fleet.product_line import product_line_from_rotors
from rotor_id.io import load_rotor
from rotor_id.paper.tables import paper_rotor_names, rotor_file_stem, rotors_dir

pytestmark = pytest.mark.slow  # nine reference truths and a nine-rotor calibration: 6.6-9.4 s measured under load 3.4-4


@pytest.fixture(scope="module")
def calibration():
    rotors = [load_rotor(rotors_dir() / f"{rotor_file_stem(n)}.toml") for n in paper_rotor_names()]
    line = product_line_from_rotors(rotors, z_mean=10.0, z_sd=0.3, noise_rel=0.005, seed=3)
    return calibrate_fleet([uncertainty_geometry(r) for r in line.files], line.measured, "branched", z_range=(8.0, 12.0))


def test_hierarchical_beats_the_bare_shaft_beyond_the_bootstrap_spread(calibration):
    b = calibration.baselines
    bare = b["paired_vs_hierarchical"]["bare_shaft_mode_bias"]
    # measured (z range 7-13): IS95 difference +41.7, bootstrap 95 % [+26.6, +70.3]; |error| +4.2 [+2.3, +6.4]
    assert bare["interval_score_95_pct"]["bootstrap_95"][0] > 0.0
    assert bare["abs_error_pct"]["bootstrap_95"][0] > 0.0
    assert b["paired_vs_hierarchical"]["fixed_value_mode_bias"]["interval_score_95_pct"]["bootstrap_95"][0] > 0.0


def test_hierarchical_bands_cover(calibration):
    h = calibration.baselines["methods"]["hierarchical"]
    assert h["n_frequencies"] == 36
    assert h["coverage_95"] >= 0.85
