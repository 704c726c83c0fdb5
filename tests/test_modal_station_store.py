"""The station matrices built once per parameter point (StationsAt, StationStore), and what shares them.

Each saving is held equal, to the last bit, to the full path (every matrix built afresh by
:func:`station_matrix` / :func:`station_matrix_derivatives`, as before the store), and its counters
fail the test if the saving goes away: one shape residual with its Jacobian over three modes at the
same stations builds two arrays (S and dS), and the MAC pairing at the same point builds none.
The model moves nodes (core_position), so the derivatives' central differences are covered too.
"""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
import pytest

from rotor_id.fit.blocks import ShapeBlock
from rotor_id.fit.evaluation import ModalEvaluator
from rotor_id.io import MeasuredModes, MeasuredShapes, load_rotor
from rotor_id.modal import solve_modes
from rotor_id.modal.shape_sensitivity import mode_shape_sensitivities
from rotor_id.modal.shapes.pairing import MacTracker, mac_pairing, mac_matrix
from rotor_id.modal.shapes.residual import mode_shape_residual, shape_residuals
from rotor_id.modal.stations import StationStore, StationsAt, station_matrix, station_matrix_derivatives
from rotor_id.models import build_model

ROTOR = load_rotor(Path(__file__).resolve().parents[1] / "measurements" / "rotors" / "250IVP.toml")
# off the nodes (so dS/dp counts), inside the core span and outside
STATIONS = np.array([0.0, 0.0731, 0.1537, 0.2513, 0.3577, 0.4113, 0.5243, 0.6011, 0.7459, 0.8503, ROTOR.shaft_length_m])
LABELS = (1, 2, 3)
MODEL = build_model(ROTOR, "branched", extensions=("core_position",))
VALUES = MODEL.default_values()
VALUES[MODEL.parameter_names.index("core_offset_m")] = 0.004  # m: a moved core (its nodes move)


def _data():
    """Amplitudes: another model's shapes (the equivalent model at another Kc) plus fixed noise; sigma 2 %."""
    other = build_model(ROTOR, "equivalent")
    modes = solve_modes(other, [0.3], 3)
    amps = station_matrix(other, STATIONS, [0.3]).dot(modes.shapes).T
    amps = amps + 0.01 * np.random.default_rng(3).normal(size=amps.shape) * np.abs(amps).max()
    shapes = MeasuredShapes(ROTOR.name, LABELS, tuple(STATIONS for _ in LABELS), tuple(amps))
    sigma = {lab: np.full(STATIONS.size, 0.02) for lab in LABELS}
    return shapes, sigma


def _full_path(modes, shapes, sigma, parameters):
    """The residual and Jacobian with every station matrix built afresh for every mode."""
    dphi = mode_shape_sensitivities(modes, only=[0, 1, 2], parameters=parameters)
    rows, jac = [], []
    for label, k in zip(LABELS, range(3)):
        x, a = shapes.for_mode(label)
        s = station_matrix(MODEL, x, modes.parameter_values)
        ds = station_matrix_derivatives(MODEL, x, modes.parameter_values, parameters=parameters)
        phi = s @ modes.shapes[:, k]
        dphi_st = s @ dphi[:, k, :] + np.einsum("jsd,d->sj", ds, modes.shapes[:, k])
        one = mode_shape_residual(a, sigma[label], phi, dphi_st)
        rows.append(one.residual)
        jac.append(one.jacobian)
    return np.concatenate(rows), np.vstack(jac)


def test_one_residual_builds_each_station_matrix_once_and_equals_the_full_path():
    shapes, sigma = _data()
    modes = solve_modes(MODEL, VALUES, 4)
    parameters = list(range(MODEL.n_parameters))
    store = StationStore()
    got = shape_residuals(modes, shapes, {1: 0, 2: 1, 3: 2}, sigma, parameters=parameters, stations=store)
    r, j = _full_path(modes, shapes, sigma, parameters)
    assert np.array_equal(got.residual, r) and np.array_equal(got.jacobian, j)
    point = store.at(MODEL, VALUES)
    assert store.points == 1
    assert (point.built, point.requests) == (2, 6)  # S and dS once; three modes asked for each
    # the MAC pairing at the same point takes the same matrices: nothing more built
    measured = MeasuredModes(ROTOR.name, LABELS, modes.frequencies_hz[:3])
    pairing = mac_pairing(modes, measured, shapes, store)
    assert (store.points, point.built, point.requests) == (1, 2, 9)
    expected = np.vstack([mac_matrix(a[:, None], modes.surface_deflection_at(STATIONS)) for a in shapes.amplitudes])
    fresh = mac_pairing(modes, measured, shapes)
    assert np.array_equal(pairing.mac, expected) and np.array_equal(fresh.mac, expected)
    assert (pairing.model_modes, pairing.warnings) == (fresh.model_modes, fresh.warnings) == ((0, 1, 2), pairing.warnings)
    # without a store the modes still share one build per call
    alone = shape_residuals(modes, shapes, {1: 0, 2: 1, 3: 2}, sigma, parameters=parameters)
    assert np.array_equal(alone.residual, r) and np.array_equal(alone.jacobian, j)


def test_a_fit_point_builds_its_station_matrices_once_for_the_pairing_the_residual_and_the_jacobian():
    """The evaluator's store, shared by the MAC tracker and the shape block: at one fit point the pairing,
    the residual and the Jacobian cost S and dS once; a second point makes a second entry."""
    shapes, sigma = _data()
    ev = ModalEvaluator(MODEL, 5, varied=["Kc", "core_offset_m"])
    measured = MeasuredModes(ROTOR.name, LABELS, np.array([1.0, 2.0, 3.0]))
    tracker = MacTracker(ev, measured, shapes, stations=ev.stations)
    block = ShapeBlock("shapes", ev, shapes, {1: 0, 2: 1, 3: 2}, sigma, tracker)
    u = np.array([ev.specs[0].to_internal(VALUES[0]), 0.004])
    r, j = block.residual(u), block.jacobian(u)
    assert ev.stations.points == 1
    point = ev.stations.at(MODEL, ev.values(u))
    assert point.built == 2
    modes = ev.modes(u)
    want_r, want_j = _full_path(modes, shapes, sigma, list(ev.indices))
    assert np.array_equal(r, want_r) and np.array_equal(j, want_j * ev.chain(u)[None, :])
    block.residual(u + np.array([0.01, 0.0]))
    assert ev.stations.points == 2


def test_a_point_refuses_other_modes_and_the_store_pickles_empty():
    shapes, sigma = _data()
    modes = solve_modes(MODEL, VALUES, 4)
    with pytest.raises(ValueError, match="another model or parameter point"):
        from rotor_id.modal.shapes.residual import station_shapes
        station_shapes(modes, STATIONS, 0, stations=StationsAt(MODEL, MODEL.default_values()))
    store = StationStore(2)
    store.at(MODEL, VALUES)
    again = pickle.loads(pickle.dumps(store))
    assert (again.size, again.points) == (2, 0)
    for k in (1.0, 2.0):  # the oldest point goes first
        store.at(MODEL, VALUES + k)
    assert store.points == 3
    store.at(MODEL, VALUES + 2.0)
    assert store.points == 3  # still kept
    store.at(MODEL, VALUES)
    assert store.points == 4  # made again


def test_shear_parameters_and_node_positions_equal_the_casadi_call():
    """One evaluation of the shear parameters for both beams, through the buffers: the CasADi call's numbers."""
    phi, dphi = (np.array(a) for a in MODEL._phi_fn(VALUES))
    got_phi, got_dphi = MODEL.all_shear_parameters(VALUES)
    assert np.array_equal(got_phi, phi.ravel()) and np.array_equal(got_dphi, dphi)
    n = len(MODEL.shaft_beams)
    assert np.array_equal(MODEL.shear_parameters(VALUES, "core")[0], phi.ravel()[n:])
    assert np.array_equal(MODEL.node_positions_m(VALUES), np.array(MODEL._positions_fn(VALUES)).ravel())
