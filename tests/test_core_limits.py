"""The physical ceiling: no core model in its admissible range is stiffer than a bonded steel core."""

from __future__ import annotations

import numpy as np
import pytest

from rotor_id.io import load_modes, load_rotor
from rotor_id.modal import solve_modes
from rotor_id.models import build_model
from rotor_id.modal.ceiling import beyond_ceiling, core_limits
from rotor_id.paper.tables import modes_table3_path, rotors_dir

ROTORS = ("225IIP", "400IIP", "560IIP")


@pytest.mark.parametrize("name", ROTORS)
def test_branched_lies_below_the_ceiling_for_every_kc(name):
    """Courant-Fischer: the branched core is the bonded one with the rotation constraint released."""
    rotor = load_rotor(rotors_dir() / f"{name}.toml")
    lim = core_limits(rotor)
    model = build_model(rotor, "branched")
    for kc in np.logspace(6, 15, 7):
        f = solve_modes(model, [kc], n_modes=4).frequencies_hz
        assert np.all(f <= lim.ceiling_hz * (1 + 1e-9)), (kc, f, lim.ceiling_hz)


@pytest.mark.parametrize("name", ROTORS)
def test_unbranched_below_steel_lies_between_floor_and_ceiling(name):
    rotor = load_rotor(rotors_dir() / f"{name}.toml")
    lim = core_limits(rotor)
    model = build_model(rotor, "unbranched")
    for e in np.logspace(7.5, np.log10(rotor.material.youngs_modulus_pa), 5):
        f = solve_modes(model, [e], n_modes=4).frequencies_hz
        assert np.all(f <= lim.ceiling_hz * (1 + 1e-9)) and np.all(f >= lim.floor_hz * (1 - 1e-9))


def test_measured_frequencies_beyond_the_ceiling_are_found_on_the_reconstructions():
    """The reconstructed 225IIP is too soft or too heavy: its first measured mode (688 Hz) is above the ceiling."""
    rotor = load_rotor(rotors_dir() / "225IIP.toml")
    measured = load_modes(modes_table3_path())["225IIP"]
    lim = core_limits(rotor)
    assert lim.ceiling_hz[0] < 688.0
    assert 0 in beyond_ceiling(lim, measured.frequencies_hz, range(len(measured.frequencies_hz)))
