"""A core model is three registrations and nothing else: a toy one added to the record registry, the FE
builders and the reference's physics, fitted and solved from the command line, then taken away.

The toy, ``toy_sleeve``, is the core as a hollow beam of the shaft's own material at a fraction
``f_sleeve`` of its modulus, sharing the shaft's deflection and rotation: in each code it is written
from that code's own pieces (the FE's ``models.common.core_beam_for``, the reference's
``reference.core_spans.core_beam``), never from the ``unbranched`` model's builders. Its closed-form
tie to a bundled model is the check of its physics: at ``f_sleeve = f`` it is the ``unbranched`` model at
``E_core = f E_shaft``, in both codes. The fit's data are the exact reference's frequencies of the toy
(no FE code), noise-free, with a stated 0.5 % standard deviation as weights.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from rotor_id.core_models import CoreModel, core_model_names, register_core_model, unregister_core_model
from rotor_id.errors import ModelError
from rotor_id.io import load_rotor

ROTOR_FILE = Path(__file__).resolve().parents[1] / "measurements" / "rotors" / "225IIP.toml"
TOY = "toy_sleeve"
F_TRUE = 0.04  # the toy's truth; its default (0.06) is where the fit starts


def _toy_fe(rotor, options):
    """The toy's FE builder, as a new model's author writes one (compare models/unbranched.py)."""
    from rotor_id.fe.mesh import rotor_mesh
    from rotor_id.models.base import ModelAssembly
    from rotor_id.models.common import add_discs, add_rings, add_shaft, core_beam_for, core_element_indices, core_parameter
    from rotor_id.models.common import element_lengths, require_core
    from rotor_id.models.extensions import apply_extensions

    require_core(rotor, TOY)
    asm = ModelAssembly(rotor, options, rotor_mesh(rotor, options.element_length_m, options.extra_nodes_m))
    f = asm.add_parameter(core_parameter(TOY, 1.0e-4, 1.0, "the sleeve's modulus / the shaft's"))
    applied = apply_extensions(asm, TOY)
    mods = applied.modifiers
    add_shaft(asm, mods)
    lengths = element_lengths(asm, mods)
    for e in core_element_indices(asm):
        asm.elements.append(core_beam_for(asm, mods, (e, e + 1), lengths[e], f * rotor.material.youngs_modulus_pa))
    add_rings(asm, mods, asm.mesh.node_at)
    add_discs(asm)
    return asm.finish(TOY, rotor.total_mass_kg, extensions=applied)


def _toy_reference(rotor, value, options):
    """The toy's reference physics, in the reference's own terms."""
    from rotor_id.reference import CoreSpans, Span
    from rotor_id.reference.core_spans import core_beam

    if not 0.0 < value <= 1.0:
        raise ModelError(f"f_sleeve = {value!r} outside (0, 1]")
    sleeve = core_beam(rotor, value * rotor.material.youngs_modulus_pa, options)
    return CoreSpans(lambda a, b, seg, shaft: Span(a, b, shaft=shaft.plus(sleeve)), ring_holder="shaft")


@pytest.fixture
def toy_model():
    """Register the toy in the three registries; afterwards take it out of all three."""
    from rotor_id.models import MODEL_BUILDERS, register_model_builder, unregister_model_builder
    from rotor_id.reference import REFERENCE_MODELS, ReferenceCore, register_reference_core, unregister_reference_core

    register_core_model(CoreModel(TOY, "a sleeve of the shaft's material at a fraction of its modulus (test toy)",
                                  parameter="f_sleeve", unit="1", default=0.06, population_transform="logit"))
    try:
        register_model_builder(TOY, _toy_fe)
        register_reference_core(ReferenceCore(TOY, _toy_reference))
        yield TOY
    finally:
        for unregister, registry in ((unregister_reference_core, REFERENCE_MODELS), (unregister_model_builder, MODEL_BUILDERS),
                                     (unregister_core_model, None)):
            if registry is None or TOY in registry:
                unregister(TOY)
    assert TOY not in core_model_names() and TOY not in MODEL_BUILDERS and TOY not in REFERENCE_MODELS


def _exact_hz(model: str, value: float, n_modes: int = 4) -> np.ndarray:
    from rotor_id.reference import from_rotor, solve_reference

    return np.asarray(solve_reference(from_rotor(load_rotor(ROTOR_FILE), model, value), n_modes).frequencies_hz, float)


def test_the_toy_is_in_every_registry_and_the_cli_choices(toy_model):
    from rotor_id.cli import _common
    from rotor_id.models import MODEL_BUILDERS, MODEL_NAMES
    from rotor_id.reference import REFERENCE_MODELS

    assert tuple(MODEL_BUILDERS) == tuple(REFERENCE_MODELS) == core_model_names() and core_model_names()[-1] == TOY
    assert TOY in MODEL_NAMES and TOY in _common.MODEL_CHOICES and TOY in _common.FIT_MODEL_CHOICES


def test_the_toy_is_the_unbranched_model_at_the_shaft_modulus_times_its_parameter(toy_model):
    """Its closed-form tie, in both codes: toy(f) = unbranched(E_core = f E_shaft)."""
    from rotor_id.modal.eigen import solve_modes
    from rotor_id.models import build_model

    rotor = load_rotor(ROTOR_FILE)
    e_core = F_TRUE * rotor.material.youngs_modulus_pa
    np.testing.assert_allclose(_exact_hz(TOY, F_TRUE), _exact_hz("unbranched", e_core), rtol=1e-12)
    toy, unbranched = (solve_modes(build_model(rotor, name), np.array([v]), n_modes=4).frequencies_hz
                       for name, v in ((TOY, F_TRUE), ("unbranched", e_core)))
    # the same matrices up to rounding; the eigen-solves' round-off, seen at 3e-12, is all that differs
    np.testing.assert_allclose(toy, unbranched, rtol=1e-9)


def test_fit_rotor_recovers_the_toys_parameter_from_exact_reference_frequencies(toy_model):
    from rotor_id.fit import fit_rotor
    from rotor_id.measured import MeasuredModes
    from rotor_id.models import build_model

    f_hz = _exact_hz(TOY, F_TRUE)
    rotor = load_rotor(ROTOR_FILE)
    result = fit_rotor(build_model(rotor, TOY), MeasuredModes(rotor.name, (1, 2, 3, 4), f_hz, 0.005 * f_hz))
    assert result.converged and not result.flags
    # the FE mesh's discretisation error is the only difference from the truth: the recovered value was
    # 0.03984 (-0.4 %) when this was written; 1 % leaves room for the mesh, not for a wrong model
    assert result.params["f_sleeve"].value == pytest.approx(F_TRUE, rel=0.01)


def test_modes_exact_on_the_command_line(toy_model, capsys):
    from rotor_id.cli import main

    code = main(["modes", str(ROTOR_FILE), "--model", TOY, "--method", "exact", "--param", str(F_TRUE), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["model"] == TOY and out["method"] == "exact"
    unbranched = _exact_hz("unbranched", F_TRUE * load_rotor(ROTOR_FILE).material.youngs_modulus_pa)
    np.testing.assert_allclose(out["frequencies_hz"], unbranched, rtol=1e-9)
    assert main(["modes", str(ROTOR_FILE), "--model", TOY, "--method", "exact", "--param", "2.0"]) == 4
    assert "outside" in capsys.readouterr().err


def test_unregistered_the_toy_is_no_choice(capsys):
    from rotor_id.cli import main

    assert main(["modes", str(ROTOR_FILE), "--model", TOY, "--method", "exact"]) == 2
    assert f"invalid choice: '{TOY}'" in capsys.readouterr().err


def test_every_registration_needs_the_record_and_comes_once(toy_model):
    from rotor_id.models import register_model_builder, unregister_model_builder
    from rotor_id.models.shaft import build_shaft
    from rotor_id.reference import ReferenceCore, register_reference_core, unregister_reference_core

    with pytest.raises(ModelError, match="unknown model 'no_such_model'"):
        register_model_builder("no_such_model", build_shaft)
    with pytest.raises(ModelError, match="unknown model 'no_such_model'"):
        register_reference_core(ReferenceCore("no_such_model", None))
    with pytest.raises(ModelError, match="registered twice"):
        register_model_builder(TOY, _toy_fe)
    with pytest.raises(ModelError, match="registered twice"):
        register_reference_core(ReferenceCore(TOY, _toy_reference))
    for unregister in (unregister_model_builder, unregister_reference_core, unregister_core_model):
        with pytest.raises(ModelError, match="unknown model 'no_such_model'"):
            unregister("no_such_model")
