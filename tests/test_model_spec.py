"""What "model" means at the entry points (``rotor_id.models.spec``) and the fit's settings
(``rotor_id.fit.options``): hashing, equality, validation naming the field and the valid values,
the one model cache, and the old spellings gone."""

from __future__ import annotations

import inspect
import pickle
import subprocess
import sys

import numpy as np
import pytest

import rotor_id
from rotor_id.core_models import core_model_names
from rotor_id.errors import InputError
from rotor_id.fit import FitOptions
from rotor_id.fit.options import NOISE_MODELS, SOLVERS
from rotor_id.geometry import Material, Rotor, ShaftSegment
from rotor_id.models import ModelCache, ModelOptions, ModelSpec, PROCESS_MODELS, build_model
from rotor_id.models.spec import as_model_spec

STEEL = Material(2.1e11, 0.3, 7800.0)


def _bar(length_m: float = 1.0) -> Rotor:
    return Rotor(f"bar-{length_m}", STEEL, (ShaftSegment(length_m, 0.05),))


# ------------------------------------------------------------------ ModelSpec
def test_equal_specs_hash_alike_and_differ_by_name_or_options():
    a = ModelSpec("branched", ModelOptions(element_length_m=0.01))
    b = ModelSpec("branched", ModelOptions(element_length_m=0.01))
    assert a == b and hash(a) == hash(b) and len({a, b}) == 1
    assert ModelSpec("branched") == ModelSpec("branched", ModelOptions())
    assert a != ModelSpec("unbranched", ModelOptions(element_length_m=0.01))
    assert a != ModelSpec("branched", ModelOptions(element_length_m=0.02))
    assert ModelSpec("branched") != ModelSpec("branched", ModelOptions(extensions=("core_mass",)))
    with pytest.raises(AttributeError):  # frozen
        a.name = "equivalent"  # type: ignore[misc]
    assert pickle.loads(pickle.dumps(a)) == a


def test_a_bad_name_lists_the_valid_ones():
    with pytest.raises(InputError) as info:
        ModelSpec("branch")
    text = str(info.value)
    assert info.value.field == "model" and "'branch'" in text
    for name in core_model_names():
        assert name in text
    with pytest.raises(InputError, match="options must be ModelOptions"):
        ModelSpec("branched", {"element_length_m": 0.01})  # type: ignore[arg-type]
    with pytest.raises(InputError, match="takes no extensions") as info:
        ModelSpec("shaft", ModelOptions(extensions=("core_mass",)))
    assert info.value.field == "model.options.extensions"


def test_build_is_build_model_and_extensions_are_order_independent():
    rotor = _bar()
    spec = ModelSpec("shaft", ModelOptions(element_length_m=0.05))
    built, direct = spec.build(rotor), build_model(rotor, "shaft", element_length_m=0.05)
    assert built.n_dof == direct.n_dof == 2 * 21  # 1.0 m / 0.05 m: 20 elements, 21 nodes x (w, theta)
    for a, b in zip(built.matrices(), direct.matrices()):  # (K, M)
        assert np.array_equal(a, b)
    one = ModelSpec("branched").with_extensions(("core_mass", "shaft_modulus"))
    two = ModelSpec("branched").with_extensions(("shaft_modulus", "core_mass"))
    assert one == two and one.options.extensions == ("core_mass", "shaft_modulus")
    assert one.with_extensions(()) == ModelSpec("branched")


def test_a_name_is_shorthand_for_the_spec():
    assert as_model_spec("equivalent") == ModelSpec("equivalent")
    spec = ModelSpec("equivalent", ModelOptions(element_length_m=0.03))
    assert as_model_spec(spec) is spec
    with pytest.raises(InputError, match="ModelSpec or a core model's name") as info:
        as_model_spec(3, argument="models")  # type: ignore[arg-type]
    assert info.value.field == "models"


def test_exported_at_the_top_level():
    assert rotor_id.ModelSpec is ModelSpec and rotor_id.FitOptions is FitOptions and rotor_id.ModelCache is ModelCache


# ------------------------------------------------------------------ ModelCache
def test_the_cache_builds_once_and_evicts_the_least_recently_used():
    cache = ModelCache(2)
    spec, a, b, c = ModelSpec("shaft"), _bar(1.0), _bar(1.1), _bar(1.2)
    first = cache.get(spec, a)
    assert cache.get(spec, a) is first and (cache.hits, cache.misses) == (1, 1)
    cache.get(spec, b)
    cache.get(spec, a)  # a is now the most recently used
    cache.get(spec, c)  # evicts b
    assert len(cache) == 2
    assert cache.get(spec, a) is first
    misses = cache.misses
    cache.get(spec, b)
    assert cache.misses == misses + 1  # b was evicted: built again
    other = cache.get(ModelSpec("shaft", ModelOptions(element_length_m=0.05)), a)
    assert other is not first and other.n_dof != first.n_dof  # the options are part of the key
    with pytest.raises(InputError, match="maxsize"):
        ModelCache(0)


def test_a_shipped_cache_arrives_as_the_process_cache():
    """Built models are never pickled: a cache sent with a task is the receiving process's one cache."""
    cache = ModelCache(4)
    cache.get(ModelSpec("shaft"), _bar())
    assert pickle.loads(pickle.dumps(cache)) is PROCESS_MODELS
    code = ("import pickle, sys; from rotor_id.models.spec import PROCESS_MODELS; "
            "print(pickle.loads(sys.stdin.buffer.read()) is PROCESS_MODELS, len(PROCESS_MODELS))")
    out = subprocess.run([sys.executable, "-c", code], input=pickle.dumps(cache), capture_output=True, check=True)
    assert out.stdout.split() == [b"True", b"0"]


def test_one_model_cache_left():
    import rotor_id.discrepancy.refit as refit
    import rotor_id.fit.batch as batch

    assert not hasattr(refit, "cached_model") and not hasattr(refit, "_MODELS")
    assert not hasattr(batch, "model_for")


# ------------------------------------------------------------------ FitOptions
@pytest.mark.parametrize("field, value, listed", [
    ("solver", "newton", SOLVERS),
    ("noise_model", "budgeted", NOISE_MODELS),
    ("per_mode", 1, ()),
    ("max_iterations", 0, ()),
    ("max_iterations", True, ()),
    ("tolerance", 1.5, ()),
    ("tolerance", 0.0, ()),
    ("repeatability_pct", -0.1, ()),
    ("repeatability_pct", float("nan"), ()),
])
def test_fit_options_name_the_bad_field(field, value, listed):
    with pytest.raises(InputError) as info:
        FitOptions(**{field: value})
    assert info.value.field == field
    assert repr(value) in str(info.value) or field == "repeatability_pct"
    for name in listed:
        assert repr(name) in str(info.value)


def test_fit_options_defaults_and_the_repeatability_rule():
    options = FitOptions()
    assert (options.solver, options.per_mode, options.max_iterations, options.tolerance, options.noise_model,
            options.repeatability_pct) == ("scipy", True, None, None, "budget", None)
    assert FitOptions(repeatability_pct=0.5).repeatability_pct == 0.5
    with pytest.raises(InputError, match="noise_model='budget' only") as info:
        FitOptions(noise_model="measured", repeatability_pct=0.5)
    assert info.value.field == "repeatability_pct"
    assert hash(FitOptions(solver="ipopt")) == hash(FitOptions(solver="ipopt"))


def test_fit_rotor_settings_are_checked_as_fit_options():
    from rotor_id.fit import fit_rotor
    from rotor_id.fit.budgeted import fit_with

    model = ModelSpec("shaft").build(_bar())
    with pytest.raises(InputError) as info:
        fit_rotor(model, None, solver="lapack")  # type: ignore[arg-type]
    assert info.value.field == "solver"
    with pytest.raises(InputError, match="options must be FitOptions"):
        fit_with(model, None, None, {"solver": "scipy"})  # type: ignore[arg-type]


def test_the_older_keywords_are_gone():
    from rotor_id.fit import budgeted, single

    for function in (single.fit_rotor, budgeted.fit_rotor):
        names = set(inspect.signature(function).parameters)
        assert not names & {"varied", "fixed_values", "initial"}


def test_a_diagnosis_takes_its_models_from_the_cache_it_is_given():
    """The refits' models come from the cache passed in (built there once); a second diagnosis of the
    same rotor builds none and decides the same, float for float. Data: the exact reference solver
    (no FE code) at Kc = 8e10 N/m, perturbed by +0.4, -0.5, +0.3, -0.2 %, the second mode then 5 %
    higher (a discrepancy, so candidates are refitted on their extended models), sigma 0.5 %."""
    from rotor_id.discrepancy.diagnose import diagnose
    from rotor_id.io import load_rotor
    from rotor_id.measured import MeasuredModes
    from rotor_id.paper.tables import rotors_dir

    rotor = load_rotor(rotors_dir() / "225IIP.toml")
    f_hz = np.array([510.8, 934.3 * 1.05, 2614.8, 2794.1])
    data = MeasuredModes(rotor=rotor.name, labels=(1, 2, 3, 4), frequencies_hz=f_hz, std_hz=0.005 * f_hz)
    cache = ModelCache(16)
    first = diagnose(rotor, data, ModelSpec("branched"), candidates=("core_shear", "core_mass"), heldout=False,
                     noise_model="measured", models=cache)
    built = cache.misses
    assert first.verdict == "discrepancy" and built > 1 and len(cache) == built  # the base and extended models
    second = diagnose(rotor, data, "branched", candidates=("core_shear", "core_mass"), heldout=False,
                      noise_model="measured", models=cache)
    assert cache.misses == built and cache.hits > 0
    assert (first.verdict, first.causes, first.base.chi2, first.estimates) == \
        (second.verdict, second.causes, second.base.chi2, second.estimates)
    with pytest.raises(InputError, match="models must be a ModelCache"):
        diagnose(rotor, data, "branched", heldout=False, noise_model="measured", models={})  # type: ignore[arg-type]
