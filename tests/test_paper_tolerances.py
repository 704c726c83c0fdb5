"""The paper rotors' tolerance table from the reconstruction's free choices (rotor_id.fleet.paper_tolerances)."""

from __future__ import annotations

import dataclasses

import pytest

from rotor_id.errors import InputError
from rotor_id.fleet.geometry import PAPER_PRIORS
from rotor_id.fleet.paper_tolerances import (STEPPED_ONLY, free_choices, paper_tolerance_table, uncertainty_toml,
                                             with_tolerances)
from rotor_id.io import load_rotor, loads_rotor
from rotor_id.paper.tables import rotor_file_stem, rotors_dir
from rotor_id.value_paths import get_value, replace_value


def _bundled(name):
    return load_rotor(rotors_dir() / f"{rotor_file_stem(name)}.toml")


@pytest.mark.parametrize("name", ["225IIP", "315IIP"])
def test_table_reads_back_as_the_rotor_files_uncertainty(name):
    """Appended to the bundled file, the table is read by the rotor reader (formats.md section 4) unchanged."""
    table = paper_tolerance_table(name)
    path = rotors_dir() / f"{rotor_file_stem(name)}.toml"
    rotor = loads_rotor(path.read_text() + "\n" + uncertainty_toml(table), source=str(path))
    assert rotor.uncertainty_map == pytest.approx(table.as_dict(), rel=1e-5)  # printed to 6 digits
    assert with_tolerances(_bundled(name), table).uncertainty_map == table.as_dict()


def test_choices_and_known_entries():
    """The steel modulus is a free choice of its own: its entry is its prior sd, 4 GPa; the stepped-only
    choices are not used on the two_step files; 315IIP adds its missing L_CH and its axial channels."""
    table = paper_tolerance_table("225IIP")
    sd = dict((f, s) for f, s, _ in PAPER_PRIORS)
    assert table.as_dict()["shaft.material.youngs_modulus_pa"] == pytest.approx(sd["steel_youngs_modulus_pa"], rel=1e-12)
    assert not set(STEPPED_ONLY) & {f for f, _ in free_choices("225IIP")}
    assert {"l_ch_over_phi_ch_315iip", "axial_channel_yoke_fraction"} <= {f for f, _ in free_choices("315IIP")}


def test_every_kept_path_moves_alone_and_tied_ones_do_not():
    rotor = _bundled("225IIP")
    table = paper_tolerance_table("225IIP")
    for path, s in table.as_dict().items():
        for sign in (1.0, -1.0):
            replace_value(rotor, path, get_value(rotor, path) + sign * s)
    assert "core.inner_diameter_m" in table.tied  # the core's bore is the seat's diameter
    for path in table.tied:  # the entry it would have had is refused as a move of that path alone
        s = dict(zip(table.tied, table.tied_std))[path]
        with pytest.raises(InputError):
            for sign in (1.0, -1.0):
                replace_value(rotor, path, get_value(rotor, path) + sign * s)


def test_overlay_refuses_a_rotor_with_its_own_table():
    rotor = _bundled("225IIP")
    table = paper_tolerance_table("225IIP")
    with pytest.raises(InputError, match="already has an \\[uncertainty\\]"):
        with_tolerances(dataclasses.replace(rotor, uncertainty=(("core.mass_kg", 0.1),)), table)
