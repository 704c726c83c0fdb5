"""The pairing test of measured modes against a truth whose modes are known.

Truth: the exact mesh-free reference solver (no code shared with the FE surrogate tested) on the
bundled 355IIP(A) file, branched, Kc = 1e10 N/m, 0.5 % noise. Measured as modes 1-3 the test must
accept the pairing by order; measured as modes 1, 3 and 4 (the test missed mode 2) it must prefer
(1, 3, 4) and reject (1, 2, 3). With a frequency inserted between modes 2 and 3 (a mode the beam model
lacks), four measured modes: the pairing that sets the third aside must be accepted, by order rejected.
"""

from __future__ import annotations

import numpy as np
import pytest

from rotor_id.errors import InputError
from rotor_id.fleet.geometry import no_geometry
from rotor_id.fleet.mode_identity import pairing_tests
from rotor_id.fleet.product_line import reference_truth
from rotor_id.fleet.table import build_table
from rotor_id.io import load_rotor
from rotor_id.paper.tables import rotors_dir

pytestmark = pytest.mark.slow  # one surrogate table of five modes: ~5-20 s


@pytest.fixture(scope="module")
def truth_and_table():
    rotor = load_rotor(rotors_dir() / "355IIP_A.toml")
    f = reference_truth(rotor, "branched", 1e10, 4)
    noisy = f * (1.0 + 0.005 * np.random.default_rng(0).standard_normal(f.size))
    return noisy, build_table(no_geometry(rotor), "branched", 5, z_range=(8.0, 12.0))


def test_pairing_by_order_accepted(truth_and_table):
    f, table = truth_and_table
    tests = {t.pairing: t for t in pairing_tests(table, f[:3])}
    assert tests[(1, 2, 3)].p_value > 0.01
    assert min(t.d2 for t in tests.values()) == tests[(1, 2, 3)].d2
    assert abs(tests[(1, 2, 3)].z_best - 10.0) < 0.5  # the ratios alone place Kc within half a decade


def test_a_missed_mode_is_found(truth_and_table):
    f, table = truth_and_table
    tests = {t.pairing: t for t in pairing_tests(table, f[[0, 2, 3]])}
    assert tests[(1, 3, 4)].p_value > 0.01
    assert tests[(1, 2, 3)].p_value < 1e-3


def test_a_measured_mode_the_model_lacks_is_set_aside(truth_and_table):
    """A frequency inserted between the truth's modes 2 and 3 (as a suspension or other-plane mode would be):
    four measured modes, the pairing that sets the third aside is accepted, pairing by order rejected."""
    f, table = truth_and_table
    measured = np.array([f[0], f[1], np.sqrt(f[1] * f[2]), f[2]])
    tests = {t.pairing: t for t in pairing_tests(table, measured)}
    assert set(tests) == {(1, 2, 3, 4), (1, 2, 4, 5), (1, 2, 3, 5), (1, 2, 0, 3), (1, 2, 3, 0), (2, 3, 4, 5)}
    assert tests[(1, 2, 0, 3)].p_value > 0.01 and tests[(1, 2, 0, 3)].dof == 1
    assert tests[(1, 2, 3, 4)].p_value < 1e-3 and tests[(1, 2, 3, 4)].dof == 2


def test_pairings_that_cannot_be_tested_are_refused(truth_and_table):
    f, table = truth_and_table
    with pytest.raises(InputError, match="at least three"):
        pairing_tests(table, f[:3], pairings=[(1, 2, 0)])
    with pytest.raises(InputError, match="each pairing"):
        pairing_tests(table, f, pairings=[(1, 2, 3)])
