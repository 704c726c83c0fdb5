"""Every FE model converges to the exact reference solver, at its measured order.

Per bundled rotor and model, the FE frequencies at the default mesh (h), at h/2
and at h/8 are compared with :func:`rotor_id.reference.solve_reference` for the
same physics (:func:`rotor_id.reference.from_rotor`). The reference shares no
code with the FE (it is checked against closed forms in test_reference_solver.py).

Orders measured (printed below, h -> h/2): 2 with shear deformation (the
Timoshenko element's constant shear strain), 4 for Euler-Bernoulli beams, 2
for the equivalent-diameter models (the core remainder lumped on the nodes)
and for the branched model (the linear elastic layer). The default-mesh
errors stated in DEFAULT_MESH_RTOL are the largest measured on these rotors,
rounded up; at h/8 every model lies within the issue's 0.02 %.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rotor_id.io import load_rotor
from rotor_id.modal import solve_modes
from rotor_id.models import build_model
from rotor_id.reference import from_rotor, solve_reference

ROTORS = Path(__file__).resolve().parents[1] / "measurements" / "rotors"
FINE_RTOL = 2e-4  # the 0.02 % at the 8x finer mesh
#: Largest |FE/reference - 1| at the default mesh over 225IIP, 400IIP, 560IIP, modes 1-4, rounded up
#: (measured: 1.29e-3 unbranched with the yoke section, 2.75e-3 branched, 4.0e-6 Euler-Bernoulli).
DEFAULT_MESH_RTOL = {"shear": 1.5e-3, "branched": 3.0e-3, "euler_bernoulli": 1.0e-5}
#: A stiff rotational layer (Kr = 1e10 N m/rad on 225IIP) bends the two beams' rotations together
#: over a boundary layer sqrt(EI_shaft L_CH / Kr) ~ 3 mm, far below the default element (16 mm):
#: preasymptotic, measured 4.4e-3 at h, 1.6e-4 at h/8.
STIFF_ROTATION_LAYER_RTOL = 5.0e-3
ORDER_BAND = {"shear": (1.85, 2.15), "euler_bernoulli": (3.7, 4.3)}

CASES = [
    ("shaft", None, {}, "shear"),
    ("shaft", None, {"shaft_shear": False}, "euler_bernoulli"),
    ("equivalent", 0.2, {}, "shear"),
    ("equivalent", 0.5, {"equivalent_formula": "eq2"}, "shear"),
    ("api684", None, {}, "shear"),
    ("unbranched", 2.0e10, {}, "shear"),
    ("unbranched", 2.0e10, {"shaft_shear": False, "core_shear": False}, "euler_bernoulli"),
    ("unbranched", 2.0e10, {"core_section": "yoke"}, "shear"),
    ("branched", 5.1e10, {}, "branched"),
    ("branched", 1.0e9, {"core_section": "yoke"}, "branched"),
]


def _fe_hz(rotor, model, value, options, refine):
    h = None
    if refine > 1:
        h = float(np.diff(build_model(rotor, model, **options).mesh.x_m).max()) / refine
    fe = build_model(rotor, model, element_length_m=h, **options)
    return solve_modes(fe, None if value is None else [value], n_modes=4).frequencies_hz


def _reference_kwargs(options):
    keys = ("shaft_shear", "core_shear", "core_section", "equivalent_formula")
    return {k: options[k] for k in keys if k in options}


@pytest.mark.parametrize("rotor_name", ["225IIP", "400IIP", "560IIP"])
@pytest.mark.parametrize("model,value,options,kind", CASES, ids=[f"{c[0]}-{'-'.join(map(str, c[2].values())) or 'default'}" for c in CASES])
def test_fe_converges_to_the_reference(rotor_name, model, value, options, kind):
    rotor = load_rotor(ROTORS / f"{rotor_name}.toml")
    ref = solve_reference(from_rotor(rotor, model, value, **_reference_kwargs(options)), 4).frequencies_hz
    err = {r: _fe_hz(rotor, model, value, options, r) / ref - 1 for r in (1, 2, 8)}
    order = np.log2(np.abs(err[1] / err[2]))
    print(f"\n{rotor_name} {model} {options}: FE/reference - 1 at h: {err[1]}, h/2: {err[2]}, h/8: {err[8]}; order {order}")
    assert np.all(np.abs(err[1]) < DEFAULT_MESH_RTOL[kind])
    assert np.all(np.abs(err[8]) < FINE_RTOL)
    lo, hi = ORDER_BAND["euler_bernoulli" if kind == "euler_bernoulli" else "shear"]
    assert np.all((order > lo) & (order < hi)), order


@pytest.mark.parametrize("kr", [1.0e7, 1.0e10])
def test_interface_rotation_extension_converges_to_the_reference_rotational_layer(kr):
    rotor = load_rotor(ROTORS / "225IIP.toml")
    ref = solve_reference(from_rotor(rotor, "branched", 5.1e10, interface_rotation_n_m_rad=kr), 4).frequencies_hz
    err = {}
    for r in (1, 8):
        h = None if r == 1 else float(np.diff(build_model(rotor, "branched").mesh.x_m).max()) / r
        fe = build_model(rotor, "branched", element_length_m=h, extensions=("interface_rotation",))
        err[r] = solve_modes(fe, [5.1e10, kr]).frequencies_hz / ref - 1
    print(f"\nbranched + interface_rotation Kr = {kr:g}: FE/reference - 1 at h {err[1]}, h/8 {err[8]}")
    assert np.all(np.abs(err[1]) < (DEFAULT_MESH_RTOL["branched"] if kr < 1e9 else STIFF_ROTATION_LAYER_RTOL))
    assert np.all(np.abs(err[8]) < FINE_RTOL)


@pytest.mark.parametrize("rotor_name", ["225IIP", "560IIP"])
def test_branched_with_a_rotation_link_tends_to_unbranched_within_the_kc_bound(rotor_name):
    """Kc and Kr at their upper bounds (1e15, 1e16): branched -> unbranched with E_core = E (the reference's).

    With Kr at its former bound (1e12) the FE at h/4 stays 0.03 % (225IIP) to 0.3 % (560IIP)
    away (the core's sections still rotate apart from the shaft's); with Kr's bound raised to
    1e16 it lies within the FE's own mesh error of the reference (measured: 225IIP 1.2e-5,
    560IIP 2.3e-5 at h/4, where the FE unbranched model itself is 2.8e-5 and 1.8e-5 off).
    Kc's bound stays 1e15: at 1e16 the FE's round-off (about 1e-9 in frequency) already
    breaks the paper reproduction's optimum check on a flat plateau (355IIP_B), and the
    gain, FE branched vs FE unbranched 3.4e-5 -> 3.7e-6 at h/4, is below the mesh error.
    """
    rotor = load_rotor(ROTORS / f"{rotor_name}.toml")
    ref = solve_reference(from_rotor(rotor, "unbranched", rotor.material.youngs_modulus_pa), 4).frequencies_hz
    h = float(np.diff(build_model(rotor, "branched").mesh.x_m).max()) / 4
    fe = build_model(rotor, "branched", element_length_m=h, extensions=("interface_rotation",))
    kc_max, kr_max = (p.upper for p in fe.parameters)
    assert kc_max >= 1e15 and kr_max >= 1e16
    at_bounds = solve_modes(fe, [kc_max, kr_max]).frequencies_hz / ref - 1
    old_bounds = solve_modes(fe, [kc_max, 1e12]).frequencies_hz / ref - 1
    print(f"\n{rotor_name}: branched+Kr at (1e15, 1e16) / unbranched reference - 1 = {at_bounds}; at (1e15, 1e12): {old_bounds}")
    assert np.all(np.abs(at_bounds) < 5e-5)
    assert np.max(np.abs(old_bounds)) > 5 * np.max(np.abs(at_bounds))
