"""Model deflection at measurement stations: the core's within its span, the shaft's elsewhere.

References: the nodal DOFs themselves (at nodes), the cubic Hermite
interpolation written out by hand (Euler-Bernoulli elements at mid-element),
and central finite differences for dS/dp.
"""

from __future__ import annotations

import numpy as np
import pytest

from rotor_id.errors import InputError
from rotor_id.fe.elements import node_dofs
from rotor_id.geometry import Core, Material, Ring, Rotor, ShaftSegment
from rotor_id.modal import solve_modes
from rotor_id.modal.stations import station_matrix, station_matrix_derivatives, surface_beams
from rotor_id.models import build_model

STEEL = Material(youngs_modulus_pa=2.05e11, poisson_ratio=0.29, density_kg_m3=7850.0)
ROTOR = Rotor(
    "core-rotor",
    STEEL,
    (ShaftSegment(0.25, 0.065), ShaftSegment(0.25, 0.081), ShaftSegment(0.25, 0.065)),
    core=Core(start_m=0.285, length_m=0.18, outer_diameter_m=0.209, mass_kg=35.0, yoke_diameter_m=0.126),
    rings=(
        Ring("left", length_m=0.02, outer_diameter_m=0.2, mass_kg=2.4, cg_offset_m=0.01),
        Ring("right", length_m=0.02, outer_diameter_m=0.2, mass_kg=2.4, cg_offset_m=0.01),
    ),
)
LOW_KC = 1e7  # N/m: the core rattles on its layer, its deflection far from the shaft's
FD_STEP = 1e-4  # relative; S is smooth in phi: truncation ~ step^2 ~ 1e-8; round-off ~ 1e-16 / (step dS/dp) ~ 1e-8 here
FD_RTOL = 1e-6  # measured: see the printed errors (pytest -s); 1e-6 leaves margin above them


def _core_node(model, x_m: float) -> int:
    core = np.asarray(model.node_groups["core"])
    return int(core[np.argmin(np.abs(model.node_x_m[core] - x_m))])


def test_inside_the_core_the_branched_model_measures_the_core_beam():
    model = build_model(ROTOR, "branched", shaft_shear=False, core_shear=False)
    modes = solve_modes(model, [LOW_KC], 4)
    core = ROTOR.core
    x = model.node_x_m[np.asarray(model.node_groups["core"])]
    # a station at every core node, and one at the middle of the second core element
    mid = 0.5 * (x[1] + x[2])
    surface = modes.surface_deflection_at(np.r_[x, mid])
    shaft = modes.deflection_at(np.r_[x, mid])
    nodes = [_core_node(model, xi) for xi in x]
    np.testing.assert_allclose(surface[:-1], modes.shapes[[2 * n for n in nodes], :], rtol=0, atol=1e-12)
    # hand computation: cubic Hermite at xi = 1/2, w = (w1 + w2)/2 + L/8 (t1 - t2), on the core beam's DOFs
    n1, n2, length = nodes[1], nodes[2], x[2] - x[1]
    phi = modes.shapes
    hand = 0.5 * (phi[2 * n1] + phi[2 * n2]) + length / 8.0 * (phi[2 * n1 + 1] - phi[2 * n2 + 1])
    np.testing.assert_allclose(surface[-1], hand, rtol=1e-12, atol=1e-14)
    # the core's and the shaft's deflections differ at low Kc (by a measured 10 % or more of the peak)
    diff = np.abs(surface - shaft).max(axis=0) / np.abs(shaft).max(axis=0)
    print(f"\nKc = {LOW_KC:g}: max |core - shaft| / max |shaft| per mode: {np.round(diff, 3)}")
    assert np.all(diff > 0.1)
    assert core.start_m == pytest.approx(x[0]) and core.end_m == pytest.approx(x[-1])


def test_outside_the_core_and_in_other_models_it_is_the_shaft_deflection():
    outside = [0.0, 0.1, 0.2501, 0.284, 0.466, 0.6, 0.75]
    for name, values in (("branched", [LOW_KC]), ("unbranched", None), ("equivalent", None)):
        modes = solve_modes(build_model(ROTOR, name), values, 4)
        np.testing.assert_array_equal(modes.surface_deflection_at(outside), modes.deflection_at(outside))
    inside = np.linspace(0.285, 0.465, 7)
    for name in ("unbranched", "equivalent", "shaft"):
        modes = solve_modes(build_model(ROTOR, name), None, 4)
        np.testing.assert_array_equal(modes.surface_deflection_at(inside), modes.deflection_at(inside))


def test_a_ring_position_at_the_core_face_is_on_the_core_side():
    model = build_model(ROTOR, "branched")
    faces = [ROTOR.ring_plate_m(r) for r in ROTOR.rings]
    assert surface_beams(model, faces).tolist() == ["core", "core"]
    assert surface_beams(model, [faces[0] - 1e-6, faces[1] + 1e-6]).tolist() == ["shaft", "shaft"]
    s = station_matrix(model, faces, [LOW_KC])
    for row, x in zip(s, faces):
        expected = np.zeros(model.n_dof)
        expected[2 * _core_node(model, x)] = 1.0
        np.testing.assert_allclose(row, expected, atol=1e-15)


def test_station_off_the_shaft_is_refused():
    with pytest.raises(InputError, match="off the shaft"):
        station_matrix(build_model(ROTOR, "shaft"), [0.1, 0.76])


@pytest.mark.parametrize(
    "name, extensions, values",
    [("equivalent", (), [0.2]), ("branched", ("core_shear",), [1e9, 0.3]), ("unbranched", (), [3e10]),
     # core faces that move with a parameter: its row by central differences, the shear rows exact
     ("branched", ("core_length", "core_shear"), [1e9, 1.05, 0.3])],
)
def test_station_matrix_derivatives_match_central_differences(name, extensions, values):
    model = build_model(ROTOR, name, extensions=extensions)
    x = np.array([0.1 + 0.3e-3, 0.3 + 1.7e-3, 0.4 + 2.3e-3, 0.7])  # between nodes, and the shaft's right part
    exact = station_matrix_derivatives(model, x, values)
    assert exact.shape == (model.n_parameters, x.size, model.n_dof)
    for j, v in enumerate(values):
        h = FD_STEP * v
        up, down = np.array(values, float), np.array(values, float)
        up[j] += h
        down[j] -= h
        fd = (station_matrix(model, x, up) - station_matrix(model, x, down)) / (2 * h)
        scale = np.abs(fd).max()
        err = np.abs(exact[j] - fd).max() / scale if scale > 0 else np.abs(exact[j]).max()
        print(f"\n{model.name} d S / d {model.parameter_names[j]}: max |dS/dp| = {scale:.3g}, rel. FD error {err:.2g}")
        assert err < FD_RTOL
    nodes = station_matrix_derivatives(model, model.mesh.x_m[[3, 10]], values)
    assert np.abs(nodes).max() < 1e-12  # at nodes S is 0/1 whatever phi


def test_station_derivatives_of_some_parameters_only_are_those_rows_of_all():
    """``parameters=``: those parameters' rows of the full array, in that order, where nodes move too."""
    model = build_model(ROTOR, "branched", extensions=("core_length", "core_shear"))
    values = np.array([1e9, 1.05, 0.3])  # Kc, core_length_factor, core_shear_factor
    x = np.array([0.1 + 0.3e-3, 0.3 + 1.7e-3, 0.4 + 2.3e-3, 0.7])
    exact = station_matrix_derivatives(model, x, values)
    some = station_matrix_derivatives(model, x, values, parameters=[2, 1])
    assert some.shape == (2, x.size, model.n_dof)
    np.testing.assert_allclose(some, exact[[2, 1]], rtol=0, atol=1e-12 * np.abs(exact).max())


@pytest.mark.parametrize("extension, value", [("core_length", 1.1), ("core_position", 0.01)])
def test_stations_follow_the_nodes_a_moved_core_carries(extension, value):
    """A core whose faces move (core_length, core_position) carries its nodes: a station exactly at the
    moved left face's core node sees that node's deflection alone (S row = unit vector there), which
    the nominal node positions would not give."""
    model = build_model(ROTOR, "branched", extensions=(extension,))
    p = model.default_values()
    p[0], p[1] = 5e10, value
    moved = model.node_positions_m(p)
    face = _core_node(model, ROTOR.core.start_m)
    assert abs(moved[face] - model.node_x_m[face]) > 1e-3  # the face did move
    row = station_matrix(model, [moved[face]], p)[0]
    w_dof = node_dofs(face)[0]
    assert row[w_dof] == pytest.approx(1.0, abs=1e-12)
    assert np.abs(np.delete(row, w_dof)).max() < 1e-12
    # and its derivative (central differences where nodes move) is that of the value path
    d = station_matrix_derivatives(model, [moved[face] + 1e-3], p)
    h = 1e-4 * (model.parameters[1].upper - model.parameters[1].lower)
    up, down = p.copy(), p.copy()
    up[1] += h
    down[1] -= h
    fd = (station_matrix(model, [moved[face] + 1e-3], up) - station_matrix(model, [moved[face] + 1e-3], down)) / (2 * h)
    assert np.abs(d[1] - fd).max() < 1e-6 * max(np.abs(fd).max(), 1.0)
