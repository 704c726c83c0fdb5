"""``rotor-id modes --method exact``: the mesh-free reference solver from the command line.

The exact frequencies are checked against the FE's at a fine mesh (the FE's
convergence to the reference is established in test_reference_convergence.py;
here the wiring is tested: same physics, same keys plus ``"method"``).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from rotor_id.cli import main
from rotor_id.modal.table import modes_table
from rotor_id.io import load_rotor

ROTOR = Path(__file__).resolve().parents[1] / "measurements" / "rotors" / "225IIP.toml"
FE_FINE_RTOL = 1e-4  # FE at h/8 vs the reference: measured <= 4.4e-5 (branched), see test_reference_convergence


def _json(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    assert code == 0, err
    return json.loads(out)


@pytest.mark.parametrize("model,param", [("shaft", None), ("equivalent", "0.2"), ("api684", None), ("unbranched", "2e10"), ("branched", "1e9")])
def test_exact_json_has_the_fe_keys_plus_method(capsys, model, param):
    extra = [] if param is None else ["--param", param]
    exact = _json(capsys, "modes", str(ROTOR), "--model", model, *extra, "--method", "exact", "--json")
    fe = _json(capsys, "modes", str(ROTOR), "--model", model, *extra, "--json")
    assert exact["method"] == "exact" and fe["method"] == "fe"
    assert set(exact) == set(fe)
    assert exact["parameter"] == fe["parameter"]
    assert exact["n_dof"] == 0
    assert exact["total_mass_kg"] == pytest.approx(fe["total_mass_kg"], rel=1e-12)
    rotor = load_rotor(ROTOR)
    h = rotor.shaft_length_m / 400  # 8x the default shaft length / 50
    fine = modes_table(rotor, model, param=None if param is None else float(param), element_length_m=h)
    np.testing.assert_allclose(exact["frequencies_hz"], fine.frequencies_hz, rtol=FE_FINE_RTOL)


def test_exact_text_and_shapes(capsys):
    code = main(["modes", str(ROTOR), "--model", "branched", "--method", "exact", "--positions", "0", "0.4"])
    out, err = capsys.readouterr()
    assert code == 0 and err == ""
    assert "method exact" in out and "DOFs" not in out
    rows = [line.split() for line in out.splitlines() if line.strip()[:1].isdigit() and len(line.split()) == 4]
    assert len(rows) == 4
    assert all(max(abs(float(v)) for v in r[2:]) == pytest.approx(1.0) for r in rows)


def test_exact_refuses_a_mesh_and_bad_values(capsys):
    code = main(["modes", str(ROTOR), "--model", "branched", "--method", "exact", "--element-length", "0.01"])
    _, err = capsys.readouterr()
    assert code != 0 and "no mesh" in err and len(err.strip().splitlines()) == 1
    code = main(["modes", str(ROTOR), "--model", "branched", "--method", "exact", "--param", "1e20"])
    _, err = capsys.readouterr()
    assert code != 0 and "outside its bounds" in err
    code = main(["modes", str(ROTOR), "--model", "branched", "--method", "nonsense"])
    _, err = capsys.readouterr()
    assert code != 0 and "invalid choice" in err
