"""The mode-identity study on a truth whose modes are known: both tests find a measured mode the model lacks.

Truth: the exact mesh-free reference solver (no code shared with the FE model or its surrogate) on the
fleet's nominal 225IIP reconstruction, branched, Kc = 1e10 N/m, four modes with 0.5 % noise (seeded, stated
as ``std_hz``); a fifth frequency inserted between the truth's modes 2 and 3, as a suspension or
other-plane mode would appear. Measured: f1, f2, the inserted one, f3. The hypothesis that sets measured
mode 3 aside must pass both tests, pairing by order must fail both; the diagnosis's own spurious-mode
search must set aside measured mode 3.
"""

from __future__ import annotations

import numpy as np
import pytest

from rotor_id.fleet.geometry import paper_geometry
from rotor_id.fleet.mode_identity_study import identity_markdown, rotor_identity
from rotor_id.fleet.product_line import reference_truth
from rotor_id.measured import MeasuredModes

pytestmark = pytest.mark.slow  # one surrogate table with the prior's nuisances and seven fits: ~20-60 s


def test_an_inserted_mode_is_set_aside_by_both_tests():
    rotor = paper_geometry("225IIP").rotor
    f = reference_truth(rotor, "branched", 1e10, 4)
    noisy = f * (1.0 + 0.005 * np.random.default_rng(1).standard_normal(4))
    measured_hz = np.array([noisy[0], noisy[1], np.sqrt(noisy[1] * noisy[2]), noisy[2]])
    measured = MeasuredModes(rotor.name, (1, 2, 3, 4), measured_hz, 0.005 * measured_hz)
    got = rotor_identity("225IIP", "branched", sigma_model=0.0, measured=measured)
    h = {x.pairing: x for x in got.hypotheses}
    aside, order = h[(1, 2, 0, 3)], h[(1, 2, 3, 4)]
    assert aside.ratio_p > 0.01 and order.ratio_p < 0.01
    assert aside.diag_p > 0.01 and order.diag_p < 1e-3
    assert got.spurious_excluded == (3,) and got.spurious_causes != ("unexplained",)
    text = identity_markdown([got])
    assert "| by order | (1, 2, 3, 4) |" in text and "sets aside measured mode(s) 3" in text
