"""The core models' one record each (rotor_id.core_models): every layer reads it, every registered
model has its physics in both codes, bad records are refused."""

from __future__ import annotations

from pathlib import Path

import pytest

from rotor_id.core_models import CoreModel, core_model, core_model_names, core_model_of_parameter, register_core_model
from rotor_id.errors import ModelError

ROTORS = Path(__file__).resolve().parents[1] / "measurements" / "rotors"


def test_every_registered_model_has_an_fe_builder_and_reference_physics():
    from rotor_id.models import MODEL_BUILDERS
    from rotor_id.reference import REFERENCE_MODELS

    assert tuple(MODEL_BUILDERS) == core_model_names()
    assert tuple(REFERENCE_MODELS) == core_model_names()


@pytest.mark.parametrize("name", core_model_names())
def test_the_fe_model_takes_its_parameter_from_the_record(name):
    from rotor_id.io import load_rotor
    from rotor_id.models import build_model

    record = core_model(name)
    model = build_model(load_rotor(ROTORS / "225IIP.toml"), name)
    assert model.parameter_names == (() if record.parameter is None else (record.parameter,))
    if record.parameter is not None:
        spec = model.parameters[0]
        assert (spec.unit, spec.log_scale) == (record.unit, record.log_scale)


def test_the_fleet_transform_and_calibration_files_read_the_record():
    from rotor_id.fleet.transforms import core_transform

    assert [core_transform(p).kind for p in ("pt", "E_core", "Kc")] == ["logit", "log10", "log10"]
    with pytest.raises(ModelError, match="no core model has the parameter 'kc'; valid: pt, E_core, Kc"):
        core_transform("kc")


def test_bad_records_are_refused():
    with pytest.raises(ModelError, match="needs a unit, a default and a population transform"):
        CoreModel("toy", "a toy", parameter="k")
    with pytest.raises(ModelError, match="population_transform must be one of log10, logit"):
        CoreModel("toy", "a toy", parameter="k", unit="1", default=1.0, population_transform="probit")
    with pytest.raises(ModelError, match="give all of paper_label"):
        CoreModel("toy", "a toy", paper_label="Model 04")
    with pytest.raises(ModelError, match="registered twice"):
        register_core_model(CoreModel("branched", "again"))
    with pytest.raises(ModelError, match="already belongs"):
        register_core_model(CoreModel("toy", "a toy", parameter="Kc", unit="N/m", default=1.0, population_transform="log10"))
    assert "toy" not in core_model_names()
    assert core_model_of_parameter("pt").name == "equivalent"
