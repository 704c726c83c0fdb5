"""Two hidden causes at once, named as a pair under the default noise model (issue 17 item 5).

The truth is the exact reference solver's (tests/diagnosis_cases.py: no FE code), both effects in its
own terms (a stiffer shaft steel, an end body on the right end), each at its "above" strength on 225IIP;
frequencies 0.3 % noise (given as std_hz), shapes at 9 stations 2 % (given as amplitude_std); the
diagnosis runs with its default noise model, the error budget. Under the budget the end mass is the
fourth single by AIC and the second by the screening's prediction, and a stiffer shaft the sixth by
either: the pair is tried only by the forward step from a best-predicted single
(rotor_id.discrepancy.pairs). Before that step the diagnosis named ``core_position + shaft_modulus``
on all three seeds of benchmarks/bench_pairs.py (measured); after, the true pair on all three.
"""

from __future__ import annotations

import pytest

import diagnosis_cases as dc
from rotor_id.discrepancy.diagnose import diagnose

ROTOR = "225IIP"


@pytest.mark.slow  # one diagnosis with shapes and its pair search: about 5-9 s
def test_a_stiffer_shaft_with_an_end_mass_is_named_as_the_pair_under_the_budget():
    rot = dc.rotor(ROTOR)
    effects = tuple((f, dc.STRENGTHS[ROTOR][f][2]) for f in ("shaft_modulus", "end_body_right"))
    measured, shapes = dc.truth_data(rot, dc.truth(rot, effects), seed=dc._case_seed(rot, "pair:test", "above", 1),
                                     shapes=True)
    d = diagnose(rot, measured, "branched", shapes=shapes, heldout=False)
    assert d.verdict == "discrepancy"
    assert set(d.causes) == {"shaft_modulus", "end_mass_right"}, (d.causes, d.alternatives)
    # the stiffer shaft is measured on the right side of 1 (the truth's factor is above it)
    assert d.estimates["shaft_modulus_factor"] > 1.0
