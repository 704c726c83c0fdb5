"""A lost contact zone at an end plate is found from frequencies alone (issue 17 item 7).

Truth: the exact reference solver (tests/diagnosis_cases.py, 400IIP, branched, Kc = 3e10 N/m) with
contact lost from the left end plate over 11.2 % of the stack (``loose_left_end`` at twice its 50 %
power limit under the budget with four frequencies, docs/error_budget.md), four frequencies with a
0.3 % scatter stated nowhere (``std_hz`` 1e-5 f, about what ``rotor-id modal`` states), the
diagnosis's default sigma (the error budget).
"""

from __future__ import annotations

import numpy as np
import pytest

import diagnosis_cases as dc
from rotor_id.discrepancy import diagnose
from rotor_id.measured import MeasuredModes
from rotor_id.reference import solve_reference

S50_LOOSE_LEFT_END = 0.0558  # benchmarks/bench_end_to_end.py --limit-multiples (docs/error_budget.md)


@pytest.mark.slow
def test_contact_lost_at_an_end_plate_is_named_not_an_end_mass():
    """Before the lost zone was restarted at the end plates its refit stopped mid-stack (chi2 74 against the
    base's 78), and an end mass was named; from an end plate the zone reaches chi2 0.03 and is named."""
    rot = dc.rotor("400IIP")
    f = solve_reference(dc.truth(rot, (("loose_left_end", 2 * S50_LOOSE_LEFT_END),)), 8).frequencies_hz[:4]
    f = f * (1.0 + 0.003 * np.random.default_rng(2).standard_normal(4))
    modes = MeasuredModes(rotor=rot.name, labels=(1, 2, 3, 4), frequencies_hz=f, std_hz=1e-5 * f)
    d = diagnose(rot, modes, "branched", heldout=False)
    assert d.verdict == "discrepancy" and d.causes == ("contact_profile",), d.causes
    zone = next(c for c in d.candidates if c.key == "contact_profile[lost_zone]")
    lost, centre = zone.estimates["contact_lost_fraction"], zone.estimates["contact_lost_centre"]
    assert 0.05 < lost < 0.3  # the truth: 0.112 (the zone's fitted length trades against Kc)
    assert min(centre, 1.0 - centre) < lost  # at an end plate (400IIP is mirror-symmetric: either end)
