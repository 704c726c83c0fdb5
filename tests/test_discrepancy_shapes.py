"""The diagnosis with measured mode shapes in every fit: false alarms on clean data, the fields.

Clean data: the exact reference (branched, Kc = KC_TRUE, no hidden mechanism; no FE code), 4
frequencies with NOISE x f (std_hz given) and shapes at 9 stations with SHAPE_NOISE x the largest
amplitude (stated). With the amplitude sigma estimated at the base fit the shape chi-square there
equals its dof by construction, so the noise test's shape part cannot alarm on its own; with the
stated sigma given as amplitude_std it is a real chi-square test. Rates are printed (``-s``).

Measured (benchmarks/bench_shapes_false_alarm.py and this file, under load): estimated sigma
0/40 (seeds 100-139) and 0/80 (140-219) alarms; amplitude_std given 4/40 (100-139) and 4/80
(140-219), 8/120 = 6.7 % together. The estimated-sigma test is conservative: its shape part sits
at its dof and dilutes the frequency part.

The data state their noise exactly (std_hz), so the diagnoses are told it (``noise_model="measured"``);
the error budget, the default sigma, is tested in tests/test_diagnosis_rules.py.
"""

from __future__ import annotations

import dataclasses
import functools
import os

import numpy as np
import pytest

from rotor_id.discrepancy.diagnose import diagnose
from rotor_id.io import load_rotor
from rotor_id.paper.tables import rotors_dir
from rotor_id.synthetic import synthesize

ROTOR = "225IIP"
KC_TRUE = 3.0e10
N_MODES = 4
NOISE = 0.003
SHAPE_NOISE = 0.02
STATIONS = tuple(np.linspace(0.02, 0.98, 9))
#: As tests/test_discrepancy.py: Binomial(40, 0.05), P(X >= 5) = 4.8 %: at most 4 of 40 alarms.
FALSE_ALARM_SEEDS = tuple(range(100, 140))
FALSE_ALARM_MAX = 4
#: Hidden mechanisms as in tests/test_discrepancy.py: a 20 % heavier core, an 8 % stiffer shaft.
CORE_MASS_FACTOR, SHAFT_E_FACTOR = 1.2, 1.08


@functools.lru_cache(maxsize=None)
def _rotor():
    return load_rotor(rotors_dir() / f"{ROTOR}.toml")


@functools.lru_cache(maxsize=None)  # the two false-alarm tests diagnose the same 40 data sets (0.2 s each to make)
def _clean(seed: int):
    rot = _rotor()
    return synthesize(rot, "branched", {"Kc": KC_TRUE}, n_modes=N_MODES, relative_noise=NOISE, seed=seed,
                      positions_m=[s * rot.shaft_length_m for s in STATIONS], shape_noise=SHAPE_NOISE)


def _hidden(mechanism: str):
    """The exact reference with ``mechanism`` hidden, in the reference's own terms (no FE code)."""
    from rotor_id.reference.mechanisms import map_spans, scaled_beam
    from rotor_id.synthetic import reference_truth

    rot = _rotor()
    if mechanism == "core_mass":
        heavy = dataclasses.replace(rot, core=dataclasses.replace(rot.core, mass_kg=CORE_MASS_FACTOR * rot.core.mass_kg))
        return reference_truth(heavy, "branched", {"Kc": KC_TRUE})
    base = reference_truth(rot, "branched", {"Kc": KC_TRUE})
    return map_spans(base, base.x_start_m, base.x_end_m,
                     lambda s: dataclasses.replace(s, shaft=scaled_beam(s.shaft, bending=SHAFT_E_FACTOR)))


def _with_std(shapes):
    return dataclasses.replace(shapes, amplitude_std=tuple(np.full(a.size, SHAPE_NOISE) for a in shapes.amplitudes))


def test_diagnosis_with_shapes_reports_them():
    data = _clean(1)
    d = diagnose(_rotor(), data.modes, shapes=data.shapes, heldout=False, noise_model="measured")
    assert d.uses_shapes and d.shape_sigma_basis == "estimated_at_frequency_fit"
    n_rows = sum(a.size for a in data.shapes.amplitudes)
    assert d.base.dof == N_MODES + n_rows - 1 - N_MODES  # both parts counted, one scale per mode off
    # compare_shapes (modal/shapes/comparison.py) pairs by order; seen: MAC 0.999, 0.996, 0.973, 0.925 here
    assert d.shape_comparison is not None and np.all(d.shape_comparison.mac > 0.9)
    out = d.to_dict()
    assert out["uses_shapes"] is True and out["shape_sigma_basis"] == "estimated_at_frequency_fit"
    plain = diagnose(_rotor(), data.modes, heldout=False, noise_model="measured")
    assert not plain.uses_shapes and plain.shape_comparison is None and plain.base.dof == N_MODES - 1


@pytest.mark.slow
@pytest.mark.parametrize("given_std", [False, True], ids=["estimated_sigma", "amplitude_std"])
def test_false_alarm_rate_with_shapes_on_clean_data(given_std):
    alarms = []
    for seed in FALSE_ALARM_SEEDS:
        data = _clean(seed)
        shapes = _with_std(data.shapes) if given_std else data.shapes
        if diagnose(_rotor(), data.modes, shapes=shapes, heldout=False, noise_model="measured").verdict != "consistent":
            alarms.append(seed)
    print(f"\nfalse alarms with shapes ({'amplitude_std given' if given_std else 'estimated sigma'}): "
          f"{len(alarms)}/{len(FALSE_ALARM_SEEDS)} = {len(alarms) / len(FALSE_ALARM_SEEDS):.1%} "
          f"(seeds {FALSE_ALARM_SEEDS[0]}-{FALSE_ALARM_SEEDS[-1]}; alarms {alarms}; load {os.getloadavg()[0]:.1f})")
    assert len(alarms) <= FALSE_ALARM_MAX, alarms


@pytest.mark.slow
@pytest.mark.parametrize("mechanism, rival", [("core_mass", "ring_mass"), ("shaft_modulus", "core_shear")])
def test_shapes_tell_apart_candidates_the_frequencies_cannot(mechanism, rival):
    """Hidden mechanisms in the exact reference (built as tests/test_discrepancy.py's, Kc 3e10):
    from 4 frequencies alone the rival is an alternative the data cannot tell apart (seen, seed 1);
    with the shapes in every fit it is not, and the truth stays named."""
    rot = _rotor()
    data = synthesize(rot, "branched", n_modes=N_MODES, relative_noise=NOISE, seed=1, truth=_hidden(mechanism),
                      positions_m=[s * rot.shaft_length_m for s in STATIONS], shape_noise=SHAPE_NOISE)
    plain = diagnose(rot, data.modes, heldout=False, noise_model="measured")
    both = diagnose(rot, data.modes, shapes=data.shapes, heldout=False, noise_model="measured")
    print(f"\n{mechanism}: frequencies only {plain.causes} alt {plain.alternatives}; "
          f"with shapes {both.causes} alt {both.alternatives}")
    assert plain.causes == (mechanism,) and rival in plain.alternatives
    assert both.causes == (mechanism,) and rival not in both.alternatives
