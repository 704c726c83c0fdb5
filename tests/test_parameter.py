"""The parameter's one definition (rotor_id.parameter): its transform against closed forms and
finite differences, the fit's vector, and the result that keeps its set."""

from __future__ import annotations

import math

import numpy as np
import pytest

from rotor_id.errors import InputError, ModelError
from rotor_id.parameter import Parameters, ParameterSpec, prepare_fit

KC = ParameterSpec("Kc", "N/m", 5.1e10, 1e6, 1e15, log_scale=True)
FACTOR = ParameterSpec("core_mass_factor", "1", 1.0, 0.6, 1.4)


@pytest.mark.parametrize("spec, value", [(KC, 3.7e10), (KC, 1e6), (FACTOR, 0.83)])
def test_the_transform_round_trips_and_its_gradient_is_the_derivative(spec, value):
    u = spec.to_internal(value)
    assert u == (math.log10(value) if spec.log_scale else value)  # closed form
    assert spec.from_internal(u) == pytest.approx(value, rel=4 * np.finfo(float).eps)
    h = 1e-6
    fd = (spec.from_internal(u + h) - spec.from_internal(u - h)) / (2 * h)
    # central difference: truncation O(h^2 f''') ~ 1e-12 relative for 10**u, rounding ~ eps/h ~ 1e-10
    assert spec.scale_gradient(u) == pytest.approx(fd, rel=1e-8)
    assert spec.value_gradient(value) == pytest.approx(spec.scale_gradient(u), rel=4 * np.finfo(float).eps)


def test_past_the_float_range_is_infinity_not_an_overflow():
    assert KC.from_internal(400.0) == math.inf
    assert FACTOR.from_internal(400.0) == 400.0


def test_internal_bounds_and_a_bad_spec():
    assert KC.internal_bounds == (6.0, 15.0)
    with pytest.raises(ModelError, match="log-scale parameter needs a positive lower bound"):
        ParameterSpec("x", "1", 1.0, 0.0, 2.0, log_scale=True)


def test_prepare_fit_takes_the_varied_parameters_their_start_and_the_users_bounds():
    params = Parameters.from_specs([KC, FACTOR])
    params["Kc"].set(min=1e8, max=1e12, value=2e10)
    params["core_mass_factor"].set(vary=False)
    vector = prepare_fit(params)
    assert vector.names == ("Kc",)
    np.testing.assert_allclose(vector.u0, [math.log10(2e10)])
    np.testing.assert_allclose([vector.lower[0], vector.upper[0]], [8.0, 12.0])
    np.testing.assert_allclose(vector.values(vector.u0), [2e10])
    both = prepare_fit(params, ["core_mass_factor", "Kc"])  # the order asked for
    assert both.names == ("core_mass_factor", "Kc")
    with pytest.raises(InputError, match="no parameter 'kc'; valid names: Kc, core_mass_factor"):
        prepare_fit(params, ["kc"])


def test_one_class_of_each_kind():
    import rotor_id.fit as fit
    import rotor_id.models as models

    assert fit.Parameter is __import__("rotor_id.parameter", fromlist=["Parameter"]).Parameter
    assert models.ParameterSpec is ParameterSpec
    assert not hasattr(models, "Parameter")
