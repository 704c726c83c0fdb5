"""``rotor-id fit --vary``: several parameters from the command line, and a warning where the data cannot separate them.

Data: the exact mesh-free reference solver (:func:`rotor_id.synthetic.synthesize`, no FE code) of 225IIP's
branched rotor at Kc = 3e10 N/m, four modes, 0.5 % noise (seed 0). Measured once on these data: Kc and
core_shear_factor correlate -0.979 (-0.982 before the budget's layer and ring
swaps; the data do not separate them), Kc and core_mass_factor 0.675.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from rotor_id.cli import main
from rotor_id.io import load_rotor
from rotor_id.synthetic import synthesize

ROTOR = Path(__file__).resolve().parent.parent / "measurements" / "rotors" / "225IIP.toml"


@pytest.fixture(scope="module")
def modes_csv(tmp_path_factory) -> Path:
    data = synthesize(load_rotor(ROTOR), "branched", {"Kc": 3e10}, seed=0)
    path = tmp_path_factory.mktemp("vary") / "modes.csv"
    path.write_text("mode,frequency_hz,std_hz\n" + "".join(
        f"{m},{float(f)!r},{float(s)!r}\n" for m, f, s in zip(data.modes.labels, data.modes.frequencies_hz, data.modes.std_hz)))
    return path


def test_two_parameters_from_the_command_line(modes_csv, capsys):
    assert main(["fit", str(ROTOR), str(modes_csv), "--model", "branched", "--vary", "Kc,core_mass", "--json"]) == 0
    out, err = capsys.readouterr()
    data = json.loads(out)
    assert [p["name"] for p in data["parameters"]] == ["Kc", "core_mass_factor"]
    assert abs(data["values"][0] / 3e10 - 1) < 0.1 and "cannot separate" not in err


def test_a_pair_the_data_cannot_separate_is_a_warning(modes_csv, capsys):
    assert main(["fit", str(ROTOR), str(modes_csv), "--model", "branched", "--vary", "Kc,core_shear_factor"]) == 0
    out, err = capsys.readouterr()
    assert re.search(r"C\(Kc, core_shear_factor\) = -0\.9[5-9]", out)  # as run -0.979 (the budget's sigma)
    assert "rotor-id: warning: the data cannot separate Kc and core_shear_factor" in err
    assert "the data cannot separate Kc and core_shear_factor" in out  # in the report's [[Correlations]] too


@pytest.mark.parametrize("names, fragment", [("Kc,stiffness", "stiffness"), ("Kc,Kc", "twice"), ("", "no parameter")])
def test_a_name_that_is_no_parameter_is_bad_input(modes_csv, capsys, names, fragment):
    assert main(["fit", str(ROTOR), str(modes_csv), "--model", "branched", "--vary", names]) == 3
    err = capsys.readouterr().err
    assert err.startswith("rotor-id: error: ") and fragment in err and "Traceback" not in err
