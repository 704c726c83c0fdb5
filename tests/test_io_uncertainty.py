"""The optional ``[uncertainty]`` table of a rotor file (docs/formats.md section 4): one test per rule."""

from __future__ import annotations

import math

import pytest

from rotor_id.errors import InputError
from rotor_id.io import dumps_rotor, loads_rotor
from rotor_id.value_paths import get_value, replace_value

BASE = """
name = "u"
[shaft.material]
youngs_modulus_pa = 2.05e11
poisson_ratio = 0.29
density_kg_m3 = 7850.0
[[shaft.segments]]
length_m = 0.3
outer_diameter_m = 0.07
[[shaft.segments]]
length_m = 0.4
outer_diameter_m = 0.09
[[shaft.segments]]
length_m = 0.3
outer_diameter_m = 0.07
[core]
start_m = 0.35
length_m = 0.3
outer_diameter_m = 0.22
mass_kg = 40.0
[[rings]]
side = "left"
length_m = 0.02
outer_diameter_m = 0.2
mass_kg = 2.0
cg_offset_m = 0.01
[[discs]]
position_m = 0.05
mass_kg = 1.2
"""


def _load(table: str):
    return loads_rotor(BASE + "\n[uncertainty]\n" + table, source="r.toml")


def test_values_are_read_by_path():
    rotor = _load('"shaft.segments.1.outer_diameter_m" = 0.5e-3\n"core.start_m" = 2.0e-3\n'
                  '"core.mass_kg" = 0.7\n"rings.left.mass_kg" = 0.1\n"discs.1.mass_kg" = 0.05\n'
                  '"shaft.material.youngs_modulus_pa" = 2e9\n')
    assert rotor.uncertainty_map == {
        "shaft.segments.1.outer_diameter_m": 0.5e-3, "core.start_m": 2.0e-3, "core.mass_kg": 0.7,
        "rings.left.mass_kg": 0.1, "discs.1.mass_kg": 0.05, "shaft.material.youngs_modulus_pa": 2e9}
    assert get_value(rotor, "shaft.segments.1.outer_diameter_m") == 0.07
    assert get_value(rotor, "rings.left.mass_kg") == 2.0


def test_bare_dotted_keys_name_the_same_path():
    rotor = _load("core.start_m = 2.0e-3\n")
    assert rotor.uncertainty_map == {"core.start_m": 2.0e-3}


def test_zero_is_allowed():
    assert _load('"core.length_m" = 0.0\n').uncertainty_map == {"core.length_m": 0.0}


def test_absent_table_means_no_uncertainty():
    assert loads_rotor(BASE).uncertainty == ()


@pytest.mark.parametrize("key, why", [
    ('"core.colour_m"', "no numeric value of core"),
    ('"shaft.segments.4.length_m"', "index 4 names none"),
    ('"shaft.segments.0.length_m"', "counted from 1"),
    ('"rings.right.mass_kg"', "0 rings on the right side"),
    ('"rings.top.mass_kg"', "by its side"),
    ('"discs.2.mass_kg"', "index 2 names none"),
    ('"name"', "names no value"),
    ('"core.inner_diameter_m"', "does not set"),
    ('"shaft.segments.1.inner_diameter_m"', "not written in the file"),
    ('"rings.left.side"', "no numeric value"),
])
def test_a_key_naming_no_value_of_the_file_is_an_error_naming_the_key(key, why):
    with pytest.raises(InputError, match=why) as err:
        _load(f"{key} = 1e-3\n")
    assert err.value.file == "r.toml" and err.value.field == f"uncertainty.{key}"


@pytest.mark.parametrize("value", ["-1e-3", "inf", "nan", '"1e-3"', "true", "[1e-3]"])
def test_a_negative_nonfinite_or_non_number_uncertainty_is_an_error_naming_the_key(value):
    with pytest.raises(InputError) as err:
        _load(f'"core.start_m" = {value}\n')
    assert err.value.field == 'uncertainty."core.start_m"'


def test_two_rings_on_one_side_make_the_path_ambiguous():
    text = BASE.replace('[[discs]]', '[[rings]]\nside = "left"\nlength_m = 0.02\nouter_diameter_m = 0.2\n'
                        'mass_kg = 1.0\ncg_offset_m = 0.05\n[[discs]]')
    with pytest.raises(InputError, match="2 rings on the left side"):
        loads_rotor(text + '\n[uncertainty]\n"rings.left.mass_kg" = 0.1\n', source="r.toml")


def test_round_trip_through_the_writer():
    rotor = _load('"core.start_m" = 2.0e-3\n"discs.1.mass_kg" = 0.05\n')
    again = loads_rotor(dumps_rotor(rotor))
    assert again == rotor and again.uncertainty_map == rotor.uncertainty_map


def test_replace_value_gives_a_validated_rotor():
    rotor = _load('"core.start_m" = 2.0e-3\n')
    moved = replace_value(rotor, "core.start_m", 0.36)
    assert moved.core.start_m == 0.36 and rotor.core.start_m == 0.35
    assert math.isclose(moved.total_mass_kg, rotor.total_mass_kg)
    with pytest.raises(InputError, match="must lie wholly on the shaft"):
        replace_value(rotor, "core.start_m", 0.9)  # the core would leave the shaft


def test_the_paths_keys_are_the_geometrys_numeric_fields():
    """The one list of a rotor file's numeric keys (value_paths.PATH_KEYS) against the dataclasses."""
    import dataclasses

    from rotor_id.geometry import Core, Disc, Material, Ring, ShaftSegment
    from rotor_id.value_paths import PATH_KEYS

    kinds = {"material": Material, "segments": ShaftSegment, "core": Core, "rings": Ring, "discs": Disc}
    for kind, cls in kinds.items():
        numeric = {f.name for f in dataclasses.fields(cls) if str(f.type).startswith("float")}
        assert set(PATH_KEYS[kind]) == numeric, kind
