"""Two hidden causes at once, named as a pair under the default noise model (issue 17 item 5).

The truth is the exact reference solver's (tests/diagnosis_cases.py: no FE code), both effects in its
own terms (a stiffer shaft steel, an end body on the right end), each at its "above" strength on 225IIP;
frequencies 0.3 % noise (given as std_hz), shapes at 9 stations 2 % (given as amplitude_std); the
diagnosis runs with its default noise model, the error budget. Under the budget the end mass is the
fourth single by AIC and the second by the screening's prediction, and a stiffer shaft the sixth by
either: the pair is tried only by the forward step from a best-predicted single
(rotor_id.discrepancy.pairs). Before that step the diagnosis named ``core_position + shaft_modulus``
on all three seeds of benchmarks/bench_pairs.py (measured); after, the true pair on all three.

A stiffer core in shear with a spurious peak between modes 2 and 3 (no shape rows for it) on 560IIP:
the peak set aside alone fitted to chi2 298, and with the core's shear factor added the refit stopped at
chi2 803 (its first start beat the base, chi2 17207, and ended there), so the pair was never the best and
the verdict was ``unexplained`` on all three seeds of bench_pairs under the budget. The set-aside fit is now
a start of each mechanism refitted with the mode set aside (rotor_id.discrepancy.search.Search.family).
"""

from __future__ import annotations

import pytest

import diagnosis_cases as dc
from rotor_id.discrepancy.refit import REFIT_TOLERANCE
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


@pytest.mark.slow  # one diagnosis with shapes, a spurious peak and its set-aside refits: about 10 s
def test_a_core_shear_with_a_spurious_peak_is_named_and_no_refit_with_the_mode_set_aside_fits_worse_than_it_alone():
    rot = dc.rotor("560IIP")
    seed = dc._case_seed(rot, "pair:test", "above", 1)
    measured, shapes = dc.truth_data(rot, dc.truth(rot, (("core_shear", dc.STRENGTHS["560IIP"]["core_shear"][2]),)),
                                     seed=seed, shapes=True)
    measured, label = dc.with_spurious(measured, 2, seed)
    shapes = dc.with_spurious_shapes(shapes, label)
    d = diagnose(rot, measured, "branched", shapes=shapes, heldout=False)
    assert set(d.causes) == {"core_shear", "spurious_mode"} and d.excluded_modes == (label,), (d.causes, d.closest)
    alone = {c.excluded_modes: c.chi2 for c in d.candidates if c.excluded_modes and not c.causes[1:]
             and c.causes == ("spurious_mode",)}
    with_mechanism = [c for c in d.candidates if c.excluded_modes in alone and len(c.causes) == 2]
    assert with_mechanism
    for c in with_mechanism:  # nested: the mechanism at its neutral value is the set-aside fit itself
        assert c.chi2 <= alone[c.excluded_modes] * (1 + 10 * REFIT_TOLERANCE), (c.key, c.chi2, alone)
