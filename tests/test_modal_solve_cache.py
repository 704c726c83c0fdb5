"""The explicit solve cache (rotor_id.modal.solve_cache) and the state a built model declares.

Data for the fits come from the exact reference solver (rotor_id.synthetic, no FE code) with
stated noise; the cache's sensitivities are checked against central finite differences of
fresh eigen-solves.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rotor_id.errors import InputError
from rotor_id.fit import calibrate, single
from rotor_id.fit.evaluation import ModalEvaluator
from rotor_id.io import load_rotor
from rotor_id.modal.eigen import solve_modes
from rotor_id.modal.solve_cache import SolveCache
from rotor_id.models import build_model
from rotor_id.paper.tables import rotors_dir
from rotor_id.synthetic import synthesize


@pytest.fixture(scope="module")
def rotor():
    return load_rotor(rotors_dir() / "225IIP.toml")


@pytest.fixture(scope="module")
def model(rotor):
    return build_model(rotor, "unbranched")


def _at(model, e_core: float) -> np.ndarray:
    p = model.default_values()
    p[model.parameter_names.index("E_core")] = e_core
    return p


def test_hit_returns_the_stored_object_and_counts(model):
    cache = SolveCache(8)
    p = _at(model, 3e10)
    first = cache.modes(model, p, 4)
    again = cache.modes(model, p.copy(), 4)
    assert again is first
    assert (cache.hits, cache.misses, len(cache)) == (1, 1, 1)
    np.testing.assert_array_equal(first.frequencies_hz, solve_modes(model, p, 4).frequencies_hz)
    s1 = cache.sensitivities(model, p, 4)
    assert cache.sensitivities(model, p, 4) is s1 and not s1.flags.writeable
    assert cache.modes(model, p, 4) is first  # computing the sensitivities kept the same modes
    assert len(cache) == 1 and cache.misses == 2  # the sensitivities' first request computed them


def test_sensitivities_match_finite_differences(model):
    """The stored d f / d E_core against central differences of fresh solves (relative step 1e-5)."""
    cache = SolveCache()
    e = 3e10
    j = model.parameter_names.index("E_core")
    dfdp = cache.sensitivities(model, _at(model, e), 4)[:, j]
    h = 1e-5 * e
    fd = (solve_modes(model, _at(model, e + h), 4).frequencies_hz
          - solve_modes(model, _at(model, e - h), 4).frequencies_hz) / (2 * h)
    # truncation O(h^2) and rounding 1e-16 f / h: about 1e-7 relative seen; 1e-5 leaves room
    np.testing.assert_allclose(dfdp, fd, rtol=1e-5)


def test_least_recently_used_entry_goes_first_beyond_maxsize(model):
    cache = SolveCache(2)
    a, b, c = (_at(model, v) for v in (2e10, 3e10, 4e10))
    ma = cache.modes(model, a, 3)
    cache.modes(model, b, 3)
    assert cache.modes(model, a, 3) is ma  # a is now the most recently used
    cache.modes(model, c, 3)
    assert len(cache) == 2
    assert SolveCache.key(model, 3, b) not in cache
    assert SolveCache.key(model, 3, a) in cache and SolveCache.key(model, 3, c) in cache
    misses = cache.misses
    cache.modes(model, b, 3)  # evicted: solved again
    assert cache.misses == misses + 1
    cache.clear()
    assert (len(cache), cache.hits, cache.misses) == (0, 0, 0)


def test_two_models_never_share_an_entry(rotor, model):
    twin = build_model(rotor, "unbranched")  # built alike, another object
    cache = SolveCache()
    p = _at(model, 3e10)
    mine, theirs = cache.modes(model, p, 4), cache.modes(twin, p, 4)
    assert mine is not theirs and mine.model is model and theirs.model is twin
    assert (cache.misses, len(cache)) == (2, 2)
    assert cache.modes(model, p, 5) is not mine  # another mode count: another entry


def test_bad_arguments_are_named():
    for bad in (0, -3, 2.5, True, "8"):
        with pytest.raises(InputError, match="maxsize"):
            SolveCache(bad)


def test_evaluator_refuses_what_is_not_a_solve_cache(model):
    with pytest.raises(InputError, match="solve_cache"):
        ModalEvaluator(model, 3, solve_cache={})


def test_fit_with_a_filled_cache_gives_the_same_floats_without_solving(rotor, model):
    """Every solve from scratch with a cache: a second fit served wholly from it is the first, to the bit."""
    data = synthesize(rotor, "unbranched", {"E_core": 2e10}, relative_noise=0.005, seed=3).modes
    cache = SolveCache()
    first = single.fit_rotor(model, data, per_mode=False, solve_cache=cache)
    misses = cache.misses
    second = single.fit_rotor(model, data, per_mode=False, solve_cache=cache)
    assert cache.misses == misses  # every solve and sensitivity of the second fit was stored
    assert second.values.tolist() == first.values.tolist()
    assert second.stderr.tolist() == first.stderr.tolist()
    assert second.chi2 == first.chi2 and second.evaluations == first.evaluations
    assert second.flags == first.flags


def test_calibration_with_and_without_the_shared_cache_gives_identical_floats():
    """The joint fit solves from scratch either way: the cache changes the work done, never a float."""
    rotors = [load_rotor(rotors_dir() / f"{name}.toml") for name in ("225IIP", "560IIP")]
    data = [synthesize(r, "unbranched", {"E_core": 2e10}, relative_noise=0.005, seed=i).modes
            for i, r in enumerate(rotors)]
    models = [build_model(r, "unbranched") for r in rotors]
    cache = SolveCache()
    alone = calibrate(models, data, leave_one_out=False)
    shared = calibrate(models, data, leave_one_out=False, solve_cache=cache)
    assert cache.misses > 0 and len(cache) > 0
    again = calibrate(models, data, leave_one_out=False, solve_cache=cache)
    assert cache.hits > 0
    for res in (shared, again):
        assert res.value == alone.value
        assert res.params["E_core"].stderr == alone.params["E_core"].stderr
        assert res.chi2 == alone.chi2 and res.flags == alone.flags


def test_a_built_model_declares_all_it_holds(model):
    """Every attribute the frozen model holds is a declared field (the compiled ones kept out of repr and ==)."""
    names = {f.name for f in dataclasses.fields(model)}
    assert set(vars(model)) <= names
    compiled = [f for f in dataclasses.fields(model) if f.name.startswith("_")]
    assert compiled and all(not f.init and not f.repr and not f.compare for f in compiled)
    assert "_k_csc" in names and "_values_fn" in names
