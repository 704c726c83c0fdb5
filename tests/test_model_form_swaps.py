"""The two FE idealisations the model-form budget swaps besides the shear coefficient, each against
an independent reference, and the swaps themselves in the budget.

* ``layer_form``: the consistent (distributed) and the lumped (node-to-node) core-shaft layer.
  Closed form: the layer's stiffness against a rigid relative rotation of the core, exact for the
  consistent form and ``(1 + 2/n^2)`` times it for the lumped one (the trapezoidal rule on ``x^2``
  over ``n`` equal elements). Exact reference: both forms converge to its continuous layer as
  ``h^2``. The reference cannot state a lumped layer in its own terms (its layer is a span's
  property per metre; springs at points have no span), so it checks the limit only.
* ``ring_form``: a shorting ring as a rigid body or as a short beam cantilevered from its end
  plate. Closed forms: the beam ring's static tip compliance is a clamped Timoshenko cantilever's,
  ``L^3/(3 EI) + L/(kappa G A)``; its mass, CG and inertia are the rigid ring's; as its modulus
  grows it tends to the rigid ring as ``1/E``. Exact reference: in the branched model the ring as a
  beam *is* expressible in the reference's own terms (the core beam continued beyond the plate
  over the ring's length with the ring's section and no layer), and the FE swap matches its swap.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from rotor_id.budget import error_budget
from rotor_id.budget.model_form import applicable_swaps, model_form_parts, swapped_models
from rotor_id.budget.solves import paired_hz, variant
from rotor_id.errors import InputError
from rotor_id.geometry import Core, Material, Rotor, ShaftSegment
from rotor_id.io import load_rotor
from rotor_id.measured import MeasuredModes
from rotor_id.modal.eigen import solve_modes
from rotor_id.models import build_model
from rotor_id.paper.tables import rotors_dir
from rotor_id.reference import from_rotor, solve_reference
from rotor_id.reference.description import Beam, ReferenceRotor, Span
from rotor_id.reference.sections import shear_coefficient as reference_kappa

MODES = (0, 1, 2, 3)
KC = 6e10


def _rotor(name: str = "225IIP") -> Rotor:
    return load_rotor(rotors_dir() / f"{name}.toml")


def _hz(model, values=(KC,), n=4) -> np.ndarray:
    return solve_modes(model, np.asarray(values, float), n).frequencies_hz


# ------------------------------------------------------------------ the layer
@pytest.mark.parametrize("n_core", [2, 4, 8])
def test_layer_forms_against_the_closed_form_rigid_translation_and_rotation(n_core):
    """``v^T K v`` for the core moved rigidly against a still shaft (the beams store nothing then):
    translation ``Kc`` for both forms; rotation about the core's middle ``Kc L^2 / 12`` (consistent,
    exact for a linear relative deflection) and ``Kc L^2 / 12 (1 + 2/n^2)`` (lumped: trapezoidal rule)."""
    length = 0.2
    rotor = Rotor("bar", Material(2.1e11, 0.3, 7800.0), (ShaftSegment(0.3, 0.07), ShaftSegment(length, 0.07),
                  ShaftSegment(0.3, 0.07)), core=Core(start_m=0.3, length_m=length, outer_diameter_m=0.2, mass_kg=30.0))
    for form, factor in (("consistent", 1.0), ("lumped", 1.0 + 2.0 / n_core**2)):
        model = build_model(rotor, "branched", element_length_m=length / n_core, layer_form=form)
        k, _ = model.matrices([KC])
        core = np.asarray(model.node_groups["core"])
        assert core.size == n_core + 1
        x = model.node_x_m[core] - (0.3 + length / 2)
        shift, turn = np.zeros(model.n_dof), np.zeros(model.n_dof)
        shift[2 * core] = 1.0
        turn[2 * core], turn[2 * core + 1] = x, 1.0
        assert shift @ k @ shift == pytest.approx(KC, rel=1e-12)
        assert turn @ k @ turn == pytest.approx(KC * length**2 / 12.0 * factor, rel=1e-12)


def test_layer_forms_converge_to_the_exact_continuous_layer():
    """225IIP, Kc = 6e10: both forms' errors against the exact reference fall as h^2 and their
    difference (the layer_form swap) with them. As run (h = 16, 8, 4 mm): observed rates 1.82-1.88
    then 1.92-1.94; the lumped form's error 2.6-4.0x the consistent's."""
    rotor = _rotor()
    exact = solve_reference(from_rotor(rotor, "branched", KC), 4).frequencies_hz
    errors = {form: np.array([_hz(build_model(rotor, "branched", layer_form=form, element_length_m=h)) - exact
                              for h in (0.016, 0.008, 0.004)]) for form in ("consistent", "lumped")}
    for form, e in errors.items():
        assert np.all(e > 0), form  # both stiffer than the continuum (shear-locking-free elements, layer over-stiff)
        rates = np.log2(e[:-1] / e[1:])
        assert np.all((rates > 1.75) & (rates < 2.1)), (form, rates)
    swap = errors["lumped"] - errors["consistent"]
    assert np.all(swap > 0) and np.all(swap[2] < swap[0] / 12.0), swap


# ------------------------------------------------------------------ the ring as a short beam
def _ring_nodes(model, side: str) -> np.ndarray:
    return np.asarray(model.node_groups[f"ring_{side}"])


def test_ring_beam_is_a_clamped_timoshenko_cantilever():
    """The ring's branch with its holder clamped, a unit force at its far face: deflection
    ``L^3/(3EI) + L/(kappa G A)`` and rotation ``L^2/(2EI)`` (the element is exact in statics)."""
    rotor = _rotor()
    e_ring = 7.0e10
    model = build_model(rotor, "branched", ring_form="beam", ring_youngs_modulus_pa=e_ring)
    k, _ = model.matrices([KC])
    ring = next(r for r in rotor.rings if r.side == "right")
    free = np.ravel([[2 * n, 2 * n + 1] for n in _ring_nodes(model, "right")])
    load = np.zeros(free.size)
    load[-2] = 1.0  # the far face's deflection
    u = np.linalg.solve(k[np.ix_(free, free)], load)
    do, di, nu, length = ring.outer_diameter_m, rotor.ring_inner_diameter_m(ring), rotor.material.poisson_ratio, ring.length_m
    ei = e_ring * math.pi / 64.0 * (do**4 - di**4)
    kga = reference_kappa(do, di, nu, "hutchinson") * e_ring / (2 * (1 + nu)) * math.pi / 4.0 * (do**2 - di**2)
    assert u[-2] == pytest.approx(length**3 / (3 * ei) + length / kga, rel=1e-9)
    assert u[-1] == pytest.approx(length**2 / (2 * ei), rel=1e-9)


@pytest.mark.parametrize("gap_fraction", [0.0, 0.5])
def test_ring_beam_carries_the_rigid_rings_mass_cg_and_inertia(gap_fraction):
    """Translation and rotation about x = 0 of the whole rotor: the same mass, first and second
    moments with the rings as beams as with the rigid rings, and both the closed form's (hollow
    cylinders). ``gap_fraction`` moves each ring's CG a further fraction of its length from the
    plate (a rigid arm from plate to ring)."""
    base = _rotor()
    rings = tuple(dataclasses.replace(r, cg_offset_m=r.cg_offset_m + gap_fraction * r.length_m) for r in base.rings)
    rotor = dataclasses.replace(base, rings=rings)
    moments = []
    for form in ("rigid", "beam"):
        model = build_model(rotor, "branched", ring_form=form)
        _, m = model.matrices([KC])
        t, r = model.rigid_body_modes().T
        moments.append(np.array([t @ m @ t, t @ m @ r, r @ m @ r]))
    np.testing.assert_allclose(moments[1], moments[0], rtol=1e-12)
    bare = build_model(dataclasses.replace(rotor, rings=()), "branched")
    _, m0 = bare.matrices([KC])
    t0, r0 = bare.rigid_body_modes().T
    rings_only = moments[1] - np.array([t0 @ m0 @ t0, t0 @ m0 @ r0, r0 @ m0 @ r0])
    expected = np.zeros(3)
    for ring in rings:
        mass, do, di = ring.mass_kg, ring.outer_diameter_m, rotor.ring_inner_diameter_m(ring)
        cg = rotor.core.start_m - ring.cg_offset_m if ring.side == "left" else rotor.core.end_m + ring.cg_offset_m
        expected += [mass, mass * cg, mass * cg**2 + mass * ((do**2 + di**2) / 16 + ring.length_m**2 / 12)]
    np.testing.assert_allclose(rings_only, expected, rtol=1e-10)


def test_ring_mass_extension_scales_the_beam_ring_as_the_rigid_one():
    """The ``ring_mass`` factor (a CasADi symbol, through the rigid arm of a ring set off its plate):
    the same total mass and rotational inertia as with the rigid rings, both at 1.3x the rings."""
    base = _rotor()
    rotor = dataclasses.replace(base, rings=tuple(dataclasses.replace(r, cg_offset_m=r.cg_offset_m + 0.5 * r.length_m)
                                                  for r in base.rings))
    values = [KC, 1.3]
    out = []
    for form in ("rigid", "beam"):
        model = build_model(rotor, "branched", extensions=("ring_mass",), ring_form=form)
        _, m = model.matrices(values)
        t, r = model.rigid_body_modes().T
        out.append((t @ m @ t, r @ m @ r))
    np.testing.assert_allclose(out[1], out[0], rtol=1e-12)
    assert out[1][0] == pytest.approx(rotor.total_mass_kg + 0.3 * sum(r.mass_kg for r in rotor.rings), rel=1e-12)


@pytest.mark.parametrize("gap_fraction", [0.0, 0.5])
def test_ring_beam_tends_to_the_rigid_ring_as_its_modulus_grows(gap_fraction):
    """|f_beam - f_rigid| falls as 1/E_ring (as run: a factor 9.97-10.26 per decade from 2e10 to 2e12 Pa,
    both cases; beyond, the first mode's change, below 1e-6 Hz, meets the eigen-solver's precision)."""
    base = _rotor()
    rotor = dataclasses.replace(base, rings=tuple(
        dataclasses.replace(r, cg_offset_m=r.cg_offset_m + gap_fraction * r.length_m) for r in base.rings))
    rigid = _hz(build_model(rotor, "branched"))
    diffs = np.array([rigid - _hz(build_model(rotor, "branched", ring_form="beam", ring_youngs_modulus_pa=e))
                      for e in (2e10, 2e11, 2e12)])
    assert np.all(diffs > 0)  # a flexible ring lowers every frequency
    np.testing.assert_allclose(diffs[:-1] / diffs[1:], 10.0, rtol=0.05)


def test_ring_beam_overlapping_the_stack_is_refused():
    base = _rotor()
    rotor = dataclasses.replace(base, rings=tuple(dataclasses.replace(r, cg_offset_m=0.3 * r.length_m) for r in base.rings))
    with pytest.raises(InputError, match=r"rings\.1\.cg_offset_m"):
        build_model(rotor, "branched", ring_form="beam")
    build_model(rotor, "branched")  # the rigid ring does not care


def _reference_with_beam_rings(rotor: Rotor, kc: float) -> ReferenceRotor:
    """The exact reference of the branched ``rotor`` with each ring as a short beam, in the reference's
    own terms: the core beam continued beyond its end plate over the ring's length with the ring's
    annulus (shaft material, Hutchinson), its mass m/L per metre, no layer; no ring bodies."""
    ref = from_rotor(rotor, "branched", kc)
    nu, e = rotor.material.poisson_ratio, rotor.material.youngs_modulus_pa
    zones = []
    for ring in rotor.rings:
        near = rotor.ring_plate_m(ring)
        far = near - ring.length_m if ring.side == "left" else near + ring.length_m
        do, di = ring.outer_diameter_m, rotor.ring_inner_diameter_m(ring)
        mu = ring.mass_kg / ring.length_m
        beam = Beam(e * math.pi / 64 * (do**4 - di**4),
                    reference_kappa(do, di, nu, "hutchinson") * e / (2 * (1 + nu)) * math.pi / 4 * (do**2 - di**2),
                    mu, mu * (do**2 + di**2) / 16)
        zones.append((min(near, far), max(near, far), beam))
    cuts = sorted({x for s in ref.spans for x in (s.x_start_m, s.x_end_m)} | {x for a, b, _ in zones for x in (a, b)})
    spans = []
    for a, b in zip(cuts[:-1], cuts[1:]):
        span = next(s for s in ref.spans if s.x_start_m <= a + 1e-12 and s.x_end_m >= b - 1e-12)
        ring = next((z for z in zones if z[0] <= a + 1e-12 and b <= z[1] + 1e-12), None)
        spans.append(Span(a, b, shaft=span.shaft, core=ring[2]) if ring is not None and span.core is None
                     else dataclasses.replace(span, x_start_m=a, x_end_m=b))
    bodies = tuple(body for body in ref.bodies if body.beam != "core")  # the rings' rigid bodies go
    return ReferenceRotor(rotor.name, tuple(spans), bodies=bodies, core_region_m=(rotor.core.start_m, rotor.core.end_m))


def test_ring_swap_against_the_exact_references_own_short_beam_ring():
    """225IIP branched at Kc = 6e10: the budget's ring_form row (FE, model mesh) against the exact
    reference's beam-minus-rigid change, and the FE beam ring's error against the exact beam ring
    converging as h^2. As run: the swap within 6.5 % of the exact one at the default mesh (exact:
    -0.0002 to -0.088 Hz), 0.7 % at h = 4 mm; the beam ring's error rate 1.86-1.88."""
    rotor = _rotor()
    exact_rigid = solve_reference(from_rotor(rotor, "branched", KC), 4).frequencies_hz
    exact_beam = solve_reference(_reference_with_beam_rings(rotor, KC), 4).frequencies_hz
    exact_swap = np.abs(exact_beam - exact_rigid)
    model = build_model(rotor, "branched")
    f = paired_hz(model, [KC], MODES)
    measured = MeasuredModes(rotor=rotor.name, labels=(1, 2, 3, 4), frequencies_hz=f, std_hz=0.001 * f)
    budget = error_budget(model, measured, [KC], MODES)
    row = budget.model_form_by_swap[budget.model_form_swaps.index("ring_form")]
    np.testing.assert_allclose(row, exact_swap, rtol=0.1)
    errors = np.array([_hz(build_model(rotor, "branched", ring_form="beam", element_length_m=h)) - exact_beam
                       for h in (0.016, 0.008)])
    rates = np.log2(errors[0] / errors[1])
    assert np.all((rates > 1.75) & (rates < 2.1)), rates


# ------------------------------------------------------------------ the swaps in the budget
def test_swaps_apply_only_where_the_model_has_what_they_swap():
    rotor = _rotor()
    assert applicable_swaps(build_model(rotor, "branched")) == ("shear_formula", "layer_form", "ring_form")
    assert applicable_swaps(build_model(rotor, "unbranched")) == ("shear_formula", "ring_form")
    assert applicable_swaps(build_model(rotor, "shaft")) == ("shear_formula",)
    assert applicable_swaps(build_model(rotor, "branched", shaft_shear=False, core_shear=False)) == ("layer_form", "ring_form")
    swapped = dict(swapped_models(build_model(rotor, "branched", layer_form="lumped", ring_form="beam")))
    assert swapped["layer_form"].options.layer_form == "consistent" and swapped["ring_form"].options.ring_form == "rigid"


def test_a_rotor_without_rings_has_no_ring_swap_in_its_budget():
    """Absent, not a zero row: the JSON lists no ring_form and the note says why."""
    rotor = dataclasses.replace(_rotor(), rings=())
    model = build_model(rotor, "branched")
    f = paired_hz(model, [KC], MODES)
    budget = error_budget(model, MeasuredModes(rotor=rotor.name, labels=(1, 2, 3, 4), frequencies_hz=f, std_hz=0.001 * f),
                          [KC], MODES)
    assert budget.model_form_swaps == ("shear_formula", "layer_form")
    assert budget.model_form_by_swap.shape == (2, 4) and np.all(budget.model_form_by_swap > 0)
    assert list(budget.to_dict()["model_form_swaps"]) == ["shear_formula", "layer_form"]
    assert any("ring_form (no shorting rings in the model)" in n for n in budget.notes)


def test_a_swap_that_changes_nothing_shows_zero():
    """The same model rebuilt is an exact zero (the rebuild adds no noise); a swap of the layer's
    form on a model with a layer is not."""
    model = build_model(_rotor(), "branched")
    f = paired_hz(model, [KC], MODES)
    names, rows = model_form_parts((("same", variant(model)), ("layer_form", variant(model, options=dataclasses.replace(
        model.options, layer_form="lumped")))), [KC], MODES, model_hz=f)
    assert names == ("same", "layer_form")
    assert np.all(rows[0] == 0.0) and np.all(rows[1] > 0.1)


def test_layer_swap_vanishes_under_mesh_refinement():
    """The layer_form row falls as h^2 (as run: by 3.46-3.54x from h = 16 to 8 mm, pre-asymptotic)."""
    rotor = _rotor()
    rows = []
    for h in (0.016, 0.008):
        model = build_model(rotor, "branched", element_length_m=h)
        f = paired_hz(model, [KC], MODES)
        swapped = tuple(s for s in swapped_models(model) if s[0] == "layer_form")
        rows.append(model_form_parts(swapped, [KC], MODES, model_hz=f)[1][0])
    ratio = rows[0] / rows[1]
    assert np.all((ratio > 3.3) & (ratio < 4.4)), ratio
