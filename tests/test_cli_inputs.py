"""The recorded input hash is of the bytes that were parsed: no file is read a second time.

Each test lets the hashing read happen, then rewrites the file on disk (and makes any
further read fail): what is parsed must still be the content of the bytes that were hashed.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest

import rotor_id.io._csv as csv_module
from rotor_id.cli import _common
from rotor_id.paper import reproduce as repro
from rotor_id.paper.tables import modes_table3_path

ROOT = Path(__file__).resolve().parent.parent
R225 = ROOT / "measurements" / "rotors" / "225IIP.toml"

MODES_HASHED = "mode,frequency_hz,std_hz\n1,688.0,5\n2,1203.0,\n"
MODES_LATER = "mode,frequency_hz,std_hz\n1,700.0,5\n2,1300.0,\n3,2600.0,\n"
SHAPES_HASHED = "mode,position_m,amplitude\n1,0.0,1.0\n1,0.2,-0.5\n2,0.0,1.0\n2,0.2,0.25\n"
SHAPES_LATER = "mode,position_m,amplitude\n1,0.0,9.0\n1,0.1,-9.0\n"


def _rewrite_after_hashing(monkeypatch, later: dict[Path, str]) -> list[str]:
    """``read_input`` as the CLI's, but after reading a file in ``later`` it rewrites it and forbids re-reading."""
    real = _common.read_input
    hashed: list[str] = []

    def read_then_change(path):
        got = real(path)
        if Path(path) in later:
            Path(path).write_text(later[Path(path)])
            hashed.append(got.sha256)
        return got

    def no_second_read(path):
        raise AssertionError(f"{path} was read again after it was hashed")

    monkeypatch.setattr(_common, "read_input", read_then_change)
    monkeypatch.setattr(csv_module, "read_text", no_second_read)
    return hashed


def test_fit_and_diagnose_inputs_parse_the_hashed_bytes(tmp_path, monkeypatch):
    modes, shapes = tmp_path / "modes.csv", tmp_path / "shapes.csv"
    modes.write_text(MODES_HASHED)
    shapes.write_text(SHAPES_HASHED)
    hashed = _rewrite_after_hashing(monkeypatch, {modes: MODES_LATER, shapes: SHAPES_LATER})
    case = _common.read_one_rotor(str(R225), str(modes), str(shapes))
    assert case.measured.labels == (1, 2)
    assert case.measured.frequencies_hz.tolist() == [688.0, 1203.0]  # not the 700/1300/2600 written later
    assert case.shapes.labels == (1, 2)
    assert case.shapes.positions_m[0].tolist() == [0.0, 0.2]
    assert case.shapes.amplitudes[1].tolist() == [1.0, 0.25]
    assert case.inputs["modes"]["sha256"] == hashlib.sha256(MODES_HASHED.encode()).hexdigest() == hashed[0]
    assert case.inputs["shapes"]["sha256"] == hashlib.sha256(SHAPES_HASHED.encode()).hexdigest() == hashed[1]
    assert case.measured.source == str(modes)  # messages and records still name the file


def test_calibrate_modes_parse_the_hashed_bytes(tmp_path, monkeypatch):
    modes = tmp_path / "modes.csv"
    modes.write_text("rotor,mode,frequency_hz\nA,1,100.0\nB,1,200.0\n")
    _rewrite_after_hashing(monkeypatch, {modes: "rotor,mode,frequency_hz\nA,1,111.0\nB,1,222.0\n"})
    modes_in = _common.read_input(str(modes))

    class Named:
        def __init__(self, name):
            self.name = name

    sets = _common.measured_sets(modes_in, [Named("B"), Named("A")], ["b.toml", "a.toml"])
    assert [s.frequencies_hz.tolist() for s in sets] == [[200.0], [100.0]]


def test_a_parse_error_still_names_the_file_and_row(tmp_path, monkeypatch):
    modes = tmp_path / "modes.csv"
    modes.write_text("mode,frequency_hz\n1,abc\n")
    modes_in = _common.read_input(str(modes))
    monkeypatch.setattr(csv_module, "read_text", lambda path: pytest.fail("read again"))
    with pytest.raises(_common.InputError) as err:
        _common.measured_sets(modes_in, [type("R", (), {"name": "R1"})()], ["r.toml"])
    assert err.value.file == str(modes) and err.value.field == "row 2"


class _Stop(Exception):
    pass


def test_reproduce_parses_the_bytes_it_hashed(tmp_path, monkeypatch):
    """The study gets the modes of the bytes whose hash is recorded, not of a second read of the file."""
    real = repro._read_hashed
    changed = b"rotor,mode,frequency_hz\n225IIP,1,700.0\n225IIP,2,1300.0\n"

    def hashed_then_changed(path):
        data, sha = real(path)
        if path == modes_table3_path():  # pretend the file held other bytes when it was hashed
            return changed, hashlib.sha256(changed).hexdigest()
        return data, sha

    seen = {}

    def capture_studies(specs, modes, **kwargs):
        seen["rotors"], seen["modes"] = specs[0].rotors, modes
        raise _Stop

    monkeypatch.setattr(repro, "_read_hashed", hashed_then_changed)
    monkeypatch.setattr(repro, "run_studies", capture_studies)
    monkeypatch.setattr(csv_module, "read_text", lambda path: pytest.fail(f"{path} read again"))
    with pytest.raises(_Stop):
        repro.reproduce(tmp_path / "out", band=False, rotors=["225IIP"])
    assert seen["modes"]["225IIP"].frequencies_hz.tolist() == [700.0, 1300.0]
    assert [r.name for r in seen["rotors"]] == ["225IIP"]
    assert not (tmp_path / "out").exists()  # nothing written on a failed run
