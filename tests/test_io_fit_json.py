"""Reading ``rotor-id fit --json`` output back (io.fit_json): status notes by flag, not by truthiness."""

from __future__ import annotations

import json

import pytest

from rotor_id.io import load_rotor
from rotor_id.io.fit_json import fit_values
from rotor_id.models import build_model
from rotor_id.paper.tables import rotors_dir


@pytest.fixture(scope="module")
def model():
    return build_model(load_rotor(rotors_dir() / "400IIP.toml"), "branched")


def _text(**overrides):
    data = {"rotor": "400IIP", "model": "branched", "parameters": [{"name": "Kc", "unit": "N/m"}],
            "values": [2.0e10], "converged": True, "at_bound": [None]}
    data.update(overrides)
    return json.dumps(data)


def test_no_bound_note_when_no_parameter_sits_on_a_bound(model):
    """``at_bound`` holds one entry per parameter, null where the value is inside its bounds."""
    assert fit_values(_text(), model=model, source="fit.json").warnings == ()


def test_a_parameter_on_a_bound_is_noted_by_its_side(model):
    notes = fit_values(_text(at_bound=["upper"]), model=model, source="fit.json").warnings
    assert len(notes) == 1 and notes[0].endswith("upper")
