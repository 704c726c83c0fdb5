"""Hidden-effect mechanisms in the reference's own terms, and the exact-truth synthetic data.

Each mechanism is checked against physics that fixes its effect exactly (a
scaling law, an equivalent second route through the geometry, a neutral
setting), never against the FE code.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from rotor_id.errors import ModelError
from rotor_id.geometry import ShaftSegment
from rotor_id.io import load_rotor
from rotor_id.reference import Beam, ReferenceRotor, from_rotor, solve_reference
from rotor_id.reference.mechanisms import (
    split_spans,
    with_core_beam,
    with_end_body,
    with_layer_factor,
    with_shaft_flaw,
    with_shaft_modulus,
    with_sleeve,
)
from rotor_id.synthetic import reference_truth, synthesize

ROTORS = Path(__file__).resolve().parents[1] / "measurements" / "rotors"
R225 = load_rotor(ROTORS / "225IIP.toml")
SAME_RTOL = 1e-11  # two exact routes to the same physics: round-off only (measured <= 1e-13)


def _hz(ref: ReferenceRotor, n=4) -> np.ndarray:
    return solve_reference(ref, n).frequencies_hz


def test_cutting_spans_changes_nothing():
    base = from_rotor(R225, "branched")
    cut = split_spans(base, [0.1, 0.35, 0.4, 0.7])
    assert len(cut.spans) == len(base.spans) + 4
    np.testing.assert_allclose(_hz(cut), _hz(base), rtol=SAME_RTOL)


@pytest.mark.parametrize("factor", [0.8, 1.15])
def test_shaft_modulus_scales_a_bare_shaft_by_its_square_root(factor):
    """E and G scaled together, mass kept: every frequency scales by sqrt(factor), shear and all."""
    base = from_rotor(R225, "shaft")
    np.testing.assert_allclose(_hz(with_shaft_modulus(base, factor)), math.sqrt(factor) * _hz(base), rtol=SAME_RTOL)


def test_layer_factor_over_the_whole_stack_is_a_changed_kc():
    core = R225.core
    got = with_layer_factor(from_rotor(R225, "branched", 3e10), core.start_m, core.end_m, 2.0)
    np.testing.assert_allclose(_hz(got), _hz(from_rotor(R225, "branched", 6e10)), rtol=SAME_RTOL)


def test_contact_lost_over_part_of_the_stack_softens_the_rotor():
    core = R225.core
    base = from_rotor(R225, "branched")
    lost = with_layer_factor(base, core.start_m, core.start_m + 0.3 * core.length_m, 0.0)
    assert np.all(_hz(lost) < _hz(base))


def test_a_core_with_no_contact_anywhere_is_refused():
    core = R225.core
    with pytest.raises(ModelError, match="float free"):
        with_layer_factor(from_rotor(R225, "branched"), core.start_m, core.end_m, 0.0)


def test_core_mass_through_the_beam_equals_core_mass_through_the_geometry():
    heavy = replace(R225, core=replace(R225.core, mass_kg=1.2 * R225.core.mass_kg))
    np.testing.assert_allclose(_hz(with_core_beam(from_rotor(R225, "branched"), mass=1.2)),
                               _hz(from_rotor(heavy, "branched")), rtol=SAME_RTOL)


def test_core_modulus_and_shear_factors_soften():
    base = _hz(from_rotor(R225, "branched"))
    assert np.all(_hz(with_core_beam(from_rotor(R225, "branched"), bending=0.5)) < base)
    assert np.all(_hz(with_core_beam(from_rotor(R225, "branched"), shear=0.05)) < base)
    with pytest.raises(ModelError, match="no core beam"):
        with_core_beam(from_rotor(R225, "unbranched"), mass=1.1)


def test_sleeve_equals_a_thicker_shaft_step():
    """Euler-Bernoulli (no shear, where properties of concentric annuli add exactly): a sleeve d..D
    over [a, b] is the same as the shaft's outer diameter D there."""
    a, b, d_out = 0.05, 0.12, 0.095
    seg = R225.segments[0]
    mat = R225.material
    area = math.pi / 4 * (d_out**2 - seg.outer_diameter_m**2)
    inertia = math.pi / 64 * (d_out**4 - seg.outer_diameter_m**4)
    sleeve = Beam(mat.youngs_modulus_pa * inertia, math.inf, mat.density_kg_m3 * area, mat.density_kg_m3 * inertia)
    got = with_sleeve(from_rotor(R225, "branched", shaft_shear=False), x_start_m=a, x_end_m=b, sleeve=sleeve)
    segments = (ShaftSegment(a, seg.outer_diameter_m), ShaftSegment(b - a, d_out),
                ShaftSegment(seg.length_m - b, seg.outer_diameter_m)) + R225.segments[1:]
    stepped = replace(R225, segments=segments)
    np.testing.assert_allclose(_hz(got), _hz(from_rotor(stepped, "branched", shaft_shear=False)), rtol=SAME_RTOL)


def test_local_flaw_neutral_and_softening():
    base = from_rotor(R225, "branched")
    np.testing.assert_allclose(_hz(with_shaft_flaw(base, x_start_m=0.2, x_end_m=0.21, stiffness_factor=1.0)), _hz(base),
                               rtol=SAME_RTOL)
    assert np.all(_hz(with_shaft_flaw(base, x_start_m=0.395, x_end_m=0.405, stiffness_factor=0.3)) <= _hz(base))


def test_end_body_zero_is_neutral_and_overhang_lowers():
    base = from_rotor(R225, "branched")
    np.testing.assert_allclose(_hz(with_end_body(base, side="right", mass_kg=0.0)), _hz(base), rtol=SAME_RTOL)
    plain = _hz(with_end_body(base, side="left", mass_kg=2.0, diametral_inertia_kg_m2=1e-3))
    overhung = _hz(with_end_body(base, side="left", mass_kg=2.0, diametral_inertia_kg_m2=1e-3, overhang_m=0.05))
    assert np.all(overhung < plain) and np.all(plain < _hz(base))
    # mirror image: the symmetric 225IIP gives the same frequencies for either end
    np.testing.assert_allclose(_hz(with_end_body(base, side="right", mass_kg=2.0, diametral_inertia_kg_m2=1e-3)), plain,
                               rtol=1e-9)


# ---------------------------------------------------------------- synthetic data
def test_synthesize_defaults_to_the_exact_truth_and_states_its_noise():
    data = synthesize(R225, "branched", {"Kc": 3e10}, relative_noise=0.004, seed=5, positions_m=[0.0, 0.4])
    assert data.method == "exact" and isinstance(data.truth, ReferenceRotor)
    np.testing.assert_allclose(data.exact_hz, _hz(from_rotor(R225, "branched", 3e10)), rtol=SAME_RTOL)
    np.testing.assert_allclose(data.modes.std_hz, 0.004 * data.exact_hz)
    assert "exact" in data.modes.source and "3e10" not in data.modes.source and "3e+10" not in data.modes.source
    again = synthesize(R225, "branched", {"Kc": 3e10}, relative_noise=0.004, seed=5, positions_m=[0.0, 0.4])
    np.testing.assert_array_equal(again.modes.frequencies_hz, data.modes.frequencies_hz)
    assert data.shapes is not None and len(data.shapes.amplitudes) == 4


def test_reference_truth_names_its_valid_parameters():
    with pytest.raises(ModelError, match="valid: Kc, Kr"):
        reference_truth(R225, "branched", {"end_mass_kg": 5.0})
    with pytest.raises(ModelError, match="valid: none"):
        reference_truth(R225, "api684", {"pt": 0.2})
    assert reference_truth(R225, "branched", {"Kc": 1e9, "Kr": 1e6}).spans[1].layer_rot_n == pytest.approx(1e6 / R225.core.length_m)
